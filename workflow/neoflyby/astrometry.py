"""Astrometric measurements shared by the ingest covariance model and the navigation ground campaign
(study 02 section 3.4): the arcsecond, the partials of the angles (RA cos dec, dec) with respect to the
geocentric ECLIPJ2000 position, and the size of a position covariance. Angles in rad, positions in km.
"""

from __future__ import annotations

import numpy as np

from .frames import ECL_FROM_EQ

ARCSEC = np.pi / (180.0 * 3600.0)


def angle_partials(rho_ecl: np.ndarray) -> np.ndarray:
    """(k, 2, 3) partials of (cos(dec) RA, dec) (rad) w.r.t. the ECLIPJ2000 geocentric vector ``rho_ecl``
    ((k, 3), km): the astrometric measurement of an a-priori covariance (study 02 section 3.4) and of the
    ground campaign."""
    rho = rho_ecl @ ECL_FROM_EQ  # ecl -> eq: v_eq = R^T v_ecl ; row form v @ R
    x, y, z = rho[:, 0], rho[:, 1], rho[:, 2]
    rxy2 = x * x + y * y
    rxy = np.sqrt(rxy2)
    r2 = rxy2 + z * z
    cosd = rxy / np.sqrt(r2)
    dra = np.stack([-y / rxy2, x / rxy2, np.zeros_like(x)], axis=1) * cosd[:, None]
    ddec = np.stack([-x * z / (r2 * rxy), -y * z / (r2 * rxy), rxy / r2], axis=1)
    D_eq = np.stack([dra, ddec], axis=1)  # (k, 2, 3) w.r.t. equatorial
    return D_eq @ ECL_FROM_EQ.T  # chain rule: d/d ecl = d/d eq * R^T ... (R maps ecl<-eq)


def sigma3_position_km(P: np.ndarray) -> float:
    """Largest 3-sigma semi-axis of the position block."""
    ev = np.linalg.eigvalsh(P[:3, :3])
    return float(3.0 * np.sqrt(max(ev.max(), 0.0)))
