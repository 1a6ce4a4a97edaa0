"""Keplerian elements <-> Cartesian states (two-body).

Angles in degrees at the API, radians inside. Distances km, velocities km/s,
frame whatever the elements refer to (ECLIPJ2000 for MPC elements).
Elliptic orbits only (e < 1): the MPC NEA catalogue has no others and a
hyperbolic element set there would be a data error, reported as such.
"""

from __future__ import annotations

import numpy as np


def solve_kepler(M, e, tol: float = 1e-14, max_iter: int = 50):
    """Eccentric anomaly E (rad) from mean anomaly M (rad), vectorised Newton."""
    M = np.asarray(M, dtype=float)
    e = np.asarray(e, dtype=float)
    Mw = np.remainder(M + np.pi, 2 * np.pi) - np.pi
    E = np.where(e < 0.8, Mw, np.pi * np.sign(Mw) + 0.0 * Mw)
    E = np.where((e >= 0.8) & (Mw == 0), 0.0, E)
    for _ in range(max_iter):
        f = E - e * np.sin(E) - Mw
        fp = 1.0 - e * np.cos(E)
        dE = -f / fp
        E = E + dE
        if np.all(np.abs(dE) < tol):
            break
    return E + (M - Mw)


def kepler_to_cartesian(a_km, e, i_deg, node_deg, peri_deg, M_deg, mu):
    """Elements -> (n, 6) Cartesian states. Broadcasts over arrays."""
    a = np.atleast_1d(np.asarray(a_km, dtype=float))
    e = np.atleast_1d(np.asarray(e, dtype=float))
    if np.any(e >= 1.0) or np.any(e < 0.0):
        raise ValueError("kepler_to_cartesian: eccentricity must be in [0, 1)")
    inc, om, w, M = (np.deg2rad(np.atleast_1d(np.asarray(x, dtype=float))) for x in (i_deg, node_deg, peri_deg, M_deg))
    E = solve_kepler(M, e)
    cE, sE = np.cos(E), np.sin(E)
    b = np.sqrt(1.0 - e * e)
    xp = a * (cE - e)
    yp = a * b * sE
    n = np.sqrt(mu / a**3)
    rdot = n * a / (1.0 - e * cE)
    vxp = -rdot * sE
    vyp = rdot * b * cE
    cO, sO, cw, sw, ci, si = np.cos(om), np.sin(om), np.cos(w), np.sin(w), np.cos(inc), np.sin(inc)
    P = np.stack([cO * cw - sO * sw * ci, sO * cw + cO * sw * ci, sw * si], axis=-1)
    Q = np.stack([-cO * sw - sO * cw * ci, -sO * sw + cO * cw * ci, cw * si], axis=-1)
    r = xp[:, None] * P + yp[:, None] * Q
    v = vxp[:, None] * P + vyp[:, None] * Q
    return np.concatenate([r, v], axis=-1)


def cartesian_to_kepler(state, mu):
    """(n, 6) or (6,) states -> dict of arrays a_km, e, i_deg, node_deg, peri_deg, M_deg."""
    s = np.atleast_2d(np.asarray(state, dtype=float))
    r = s[:, :3]
    v = s[:, 3:]
    rn = np.linalg.norm(r, axis=1)
    h = np.cross(r, v)
    hn = np.linalg.norm(h, axis=1)
    ecc_vec = np.cross(v, h) / mu - r / rn[:, None]
    e = np.linalg.norm(ecc_vec, axis=1)
    energy = 0.5 * np.einsum("ij,ij->i", v, v) - mu / rn
    a = -mu / (2.0 * energy)
    inc = np.arccos(np.clip(h[:, 2] / hn, -1, 1))
    nvec = np.stack([-h[:, 1], h[:, 0], np.zeros_like(hn)], axis=1)
    nn = np.linalg.norm(nvec, axis=1)
    node = np.where(nn > 0, np.arctan2(nvec[:, 1], nvec[:, 0]), 0.0)
    # argument of perihelion
    with np.errstate(invalid="ignore", divide="ignore"):
        cosw = np.einsum("ij,ij->i", nvec, ecc_vec) / (nn * e)
    w = np.arccos(np.clip(np.nan_to_num(cosw, nan=1.0), -1, 1))
    w = np.where(ecc_vec[:, 2] < 0, 2 * np.pi - w, w)
    with np.errstate(invalid="ignore", divide="ignore"):
        cosnu = np.einsum("ij,ij->i", ecc_vec, r) / (e * rn)
    nu = np.arccos(np.clip(np.nan_to_num(cosnu, nan=1.0), -1, 1))
    rv = np.einsum("ij,ij->i", r, v)
    nu = np.where(rv < 0, 2 * np.pi - nu, nu)
    E = 2 * np.arctan2(np.sqrt(1 - e) * np.sin(nu / 2), np.sqrt(1 + e) * np.cos(nu / 2))
    M = np.remainder(E - e * np.sin(E), 2 * np.pi)
    return {
        "a_km": a, "e": e, "i_deg": np.rad2deg(inc), "node_deg": np.rad2deg(np.remainder(node, 2 * np.pi)),
        "peri_deg": np.rad2deg(w), "M_deg": np.rad2deg(M),
    }
