"""Approach phase of a tour flyby: acquisition SNR and reachable-deviation sets (study 03 §4).

Acquisition (§4.1). The spacecraft closes on the asteroid at the flyby
relative speed on a straight line, so the distance n days before the flyby
is v_rel * n. The apparent magnitude is the IAU H-G magnitude (G = 0.15) at
the configured phase angle (the study's 90 degree correction). Flux: the
magnitude is applied in each of U, B, V, R, I (colour indices taken as 0)
and the band photon fluxes are summed, N = 1.51e7 * F0[Jy] * (dlambda /
lambda) photons s^-1 m^-2 per band with the Bessell (1979) zero points.
Signal per pixel: N * aperture * transmission * QE / n_psf (PSF spread
uniformly over ``psf_px`` pixels). Noise per pixel: read noise, dark rate
and a quasi-uniform background of faint stars. Star counts: the whole-sky
cumulative count N(<m) = 10^(a + b m); the defaults (a = 1.477,
b = 0.370) pass through about 5,000 stars to m = 6 and 1.8e9 to m = 21
(Gaia DR3 source count) - the study's HNSKY/Tycho-2/UCAC4 table is not
available offline. A one-magnitude band joins the uniform background when
its mean star separation is below half the PSF width (§4.1); those bands up
to ``star_mag_max`` are summed into a per-pixel photon rate. SNR =
N_ph / sqrt(N_noise) with N_noise the noise counts of a background pixel
(the study's definition); the exposure reaching a given SNR solves
S^2 t^2 - k^2 B t - k^2 r^2 = 0.

Reachable sets (§4.2). High thrust: one impulse up to ``dv_high_ms`` at n
days before the flyby, directions over a Fibonacci sphere, propagated
(Sun-only DOP853) to the flyby time; low thrust: the primary engine at full
thrust (3 mN at 1 au, scaling with 1/r^2) in a fixed inertial direction from
n days before until the flyby. The deviation at the flyby time is fitted
by a linear map of the direction (least squares over the sample), whose
singular values are the semi-axes of the reachable ellipsoid. A 3-sigma
position ellipsoid of the asteroid (the ingest stage's modelled covariance
propagated to the flyby) is covered when it lies inside the reachable
ellipsoid: lambda_max(L^T (A A^T)^-1 L) <= 1 with 9 C = L L^T.

Frame heliocentric ecliptic J2000, km, km/s, s; TDB.
"""

from __future__ import annotations

import numpy as np

from ..dynamics import nbody, thrust
from ..navigation.photometry import hg_magnitude
from ..constants import AU_KM

BANDS = {  # Bessell (1979): zero-magnitude flux (Jy) and fractional bandwidth
    "U": (1810.0, 0.15), "B": (4260.0, 0.22), "V": (3640.0, 0.16), "R": (3080.0, 0.23), "I": (2550.0, 0.19)}
SKY_DEG2 = 41252.96


def photon_flux_m2_s(mag: np.ndarray) -> np.ndarray:
    """Summed U-I photon flux (photons s^-1 m^-2) of a source of magnitude ``mag`` in every band."""
    zero = sum(1.51e7 * f0 * bw for f0, bw in BANDS.values())
    return zero * 10.0 ** (-0.4 * np.asarray(mag, dtype=float))


def star_background_hz_px(pixel_arcsec: float, psf_px: float, aperture_m2: float, throughput: float,
                          a: float, b: float, mag_max: float):
    """Photon rate per pixel from faint stars blended into a uniform background; and the brightest band used."""
    psf_width_deg = psf_px * pixel_arcsec / 3600.0
    rate_per_deg2 = 0.0
    m_first = None
    for m in np.arange(0.0, mag_max, 1.0):
        n_band = 10.0 ** (a + b * (m + 1)) - 10.0 ** (a + b * m)
        dens = n_band / SKY_DEG2
        sep_deg = 1.0 / np.sqrt(dens)
        if sep_deg < 0.5 * psf_width_deg:
            m_first = m if m_first is None else m_first
            rate_per_deg2 += dens * float(photon_flux_m2_s(m + 0.5))
    px_deg2 = (pixel_arcsec / 3600.0) ** 2
    return rate_per_deg2 * px_deg2 * aperture_m2 * throughput, m_first


def exposure_for_snr(signal_hz: float, bg_hz: float, read_e: float, k: float) -> float:
    S, B = signal_hz, bg_hz
    return float((k * k * B + np.sqrt(k**4 * B * B + 4 * S * S * k * k * read_e**2)) / (2 * S * S))


def acquisition(H: float, G: float, r_au: float, v_rel_kms: float, days_before: np.ndarray, cam: dict):
    """Rows of (days_before, distance_km, mag, signal_hz_px, t_snr_low_s, t_snr_high_s, ...)."""
    area = np.pi * (0.5 * cam["aperture_m"]) ** 2
    thr = cam["transmission"] * cam["qe"]
    star_hz, m_first = star_background_hz_px(cam["pixel_arcsec"], cam["psf_px"], area, thr, cam["star_count_a"],
                                             cam["star_count_b"], cam["star_mag_max"])
    bg = cam["dark_hz"] + star_hz
    rows = []
    for n in days_before:
        d_km = v_rel_kms * n * 86400.0
        mag = float(hg_magnitude(H, G, r_au, d_km / AU_KM, np.deg2rad(cam["phase_angle_deg"])))
        s = float(photon_flux_m2_s(mag)) * area * thr / cam["psf_px"]
        rows.append({"days_before": float(n), "distance_km": d_km, "mag": mag, "signal_hz_px": s,
                     "background_hz_px": bg, "star_background_hz_px": star_hz, "star_uniform_from_mag": m_first,
                     **{f"t_snr_{str(k).replace('.', 'p')}_s": exposure_for_snr(s, bg, cam["read_e"], k)
                        for k in cam["snr_levels"]}})
    return rows


def fibonacci_sphere(n: int) -> np.ndarray:
    k = np.arange(n) + 0.5
    z = 1 - 2 * k / n
    phi = np.pi * (1 + 5**0.5) * k
    r = np.sqrt(1 - z * z)
    return np.column_stack([r * np.cos(phi), r * np.sin(phi), z])


def _fit_map(dirs: np.ndarray, dev: np.ndarray) -> np.ndarray:
    """A (3x3) with dev ~ dirs @ A.T in the least-squares sense."""
    X, *_ = np.linalg.lstsq(dirs, dev, rcond=None)
    return X.T


def reachable_high(ctx, et_f: float, state_f, n_days: float, dv_kms: float, dirs: np.ndarray):
    """Reachable deviation map A (km per unit direction) at et_f of an impulse dv_kms at n days before."""
    et0 = et_f - n_days * 86400.0
    s0 = nbody.propagate_state(ctx, et_f, state_f, et0)
    dev = np.empty((len(dirs), 3))
    for k, u in enumerate(dirs):
        y = s0.copy()
        y[3:] += dv_kms * u
        dev[k] = nbody.propagate_state(ctx, et0, y, et_f)[:3] - state_f[:3]
    return _fit_map(dirs, dev), dev


def reachable_low(tctx, ctx, et_f: float, state_f, n_days: float, thrust_1au_n: float, mass_kg: float,
                  dirs: np.ndarray):
    """Same for full low thrust in a fixed direction from n days before to et_f.

    tctx: the thrust context of :func:`neoflyby.dynamics.thrust.nbody_ctx` (Sun only, the engine's Isp).
    The 1/r^2 scaling is applied per 1-day piece from the piece's starting distance.
    """
    et0 = et_f - n_days * 86400.0
    s0 = nbody.propagate_state(ctx, et_f, state_f, et0)
    n_piece = max(1, int(np.ceil(n_days)))
    h = (et_f - et0) / n_piece
    dev = np.empty((len(dirs), 3))
    for k, u in enumerate(dirs):
        y, m, t = s0.copy(), mass_kg, et0
        for _ in range(n_piece):
            r_au = np.linalg.norm(y[:3]) / AU_KM
            y, m = thrust.arc(False, tctx, t, y, m, thrust_1au_n / r_au**2 * u, t + h)
            t += h
        dev[k] = y[:3] - state_f[:3]
    return _fit_map(dirs, dev), dev


def covered(A: np.ndarray, C_pos: np.ndarray, scale: float = 1.0) -> float:
    """Coverage margin: 1/sqrt(lambda_max); >= 1 when the 3-sigma ellipsoid lies inside the reachable one."""
    M = np.linalg.inv(A @ A.T) / scale**2
    # square root of 9 C from its eigen-decomposition: a well-observed asteroid's covariance is so thin that
    # round-off makes it indefinite for a Cholesky factorisation; negative round-off eigenvalues are zero
    w, V = np.linalg.eigh(0.5 * (C_pos + C_pos.T))
    L = V * (3.0 * np.sqrt(np.clip(w, 0.0, None)))
    lam = float(np.linalg.eigvalsh(L.T @ M @ L).max())
    return 1.0 / np.sqrt(lam)
