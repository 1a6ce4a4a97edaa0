"""Reference frames: J2000 equatorial, ECLIPJ2000, and the Sun-EMB synodic frame.

* ``J2000`` equatorial (ICRF axes) - DE421's native frame.
* ``ECLIPJ2000`` - mean ecliptic and equinox of J2000; related to J2000 by a
  fixed rotation about x by the IAU 1976 obliquity 84381.448 arcsec (the same
  constant SPICE uses for its built-in ECLIPJ2000 frame; a test checks
  against ``spiceypy.pxform``).
* Sun-EMB synodic frame (DESIGN.md section 3): origin at the Sun-EMB
  barycentre, x from the Sun to the EMB, z along the instantaneous orbital
  angular momentum of the EMB about the Sun, y completing the triad.
  Non-dimensional: length unit = instantaneous Sun-EMB distance, time unit =
  1 / (instantaneous angular rate), so that the conversion is the standard
  pulsating-rotating one used for CR3BP-to-ephemeris transition.
  Inertial side: heliocentric ECLIPJ2000, km and km/s, TDB.
"""

from __future__ import annotations

import numpy as np

OBLIQUITY_J2000_RAD = np.deg2rad(84381.448 / 3600.0)
_c, _s = np.cos(OBLIQUITY_J2000_RAD), np.sin(OBLIQUITY_J2000_RAD)
#: rotation taking J2000-equatorial vectors to ECLIPJ2000
ECL_FROM_EQ = np.array([[1.0, 0.0, 0.0], [0.0, _c, _s], [0.0, -_s, _c]])
EQ_FROM_ECL = ECL_FROM_EQ.T.copy()


def eq_to_ecl(state: np.ndarray) -> np.ndarray:
    """Rotate (..., 6) or (..., 3) J2000-equatorial vectors to ECLIPJ2000."""
    state = np.asarray(state, dtype=float)
    if state.shape[-1] == 3:
        return state @ ECL_FROM_EQ.T
    out = np.empty_like(state)
    out[..., :3] = state[..., :3] @ ECL_FROM_EQ.T
    out[..., 3:] = state[..., 3:] @ ECL_FROM_EQ.T
    return out


def ecl_to_eq(state: np.ndarray) -> np.ndarray:
    """Rotate (..., 6) or (..., 3) ECLIPJ2000 vectors to J2000 equatorial."""
    state = np.asarray(state, dtype=float)
    if state.shape[-1] == 3:
        return state @ EQ_FROM_ECL.T
    out = np.empty_like(state)
    out[..., :3] = state[..., :3] @ EQ_FROM_ECL.T
    out[..., 3:] = state[..., 3:] @ EQ_FROM_ECL.T
    return out


def synodic_basis(emb_helio: np.ndarray, gm_sun: float, gm_emb: float):
    """Instantaneous Sun-EMB synodic geometry from the heliocentric EMB state.

    emb_helio: (6,) heliocentric ECLIPJ2000 EMB state, km, km/s.
    Returns (C, Cdot, dist_km, omega_rad_s, bary_helio) where C's rows are the
    synodic unit vectors x, y, z in ECLIPJ2000, Cdot its time derivative,
    ``bary_helio`` the (6,) heliocentric state of the Sun-EMB barycentre.
    """
    r = emb_helio[:3]
    v = emb_helio[3:]
    d = np.linalg.norm(r)
    h = np.cross(r, v)
    hn = np.linalg.norm(h)
    ex = r / d
    ez = h / hn
    ey = np.cross(ez, ex)
    omega = hn / d**2
    # time derivatives of the unit vectors (rotation about ez at rate omega,
    # plus the small out-of-plane tilt rate from the perturbed orbit plane)
    ddot = np.dot(r, v) / d
    exdot = (v - ddot * ex) / d
    # ez changes only through h-dot; with Keplerian h-dot = 0 this is exact
    # for the two-body part. Perturbations make h-dot small (~1e-7 relative per
    # day) and are neglected here: documented approximation.
    ezdot = np.zeros(3)
    eydot = np.cross(ez, exdot)
    C = np.vstack([ex, ey, ez])
    Cdot = np.vstack([exdot, eydot, ezdot])
    k = gm_emb / (gm_sun + gm_emb)
    bary = k * emb_helio
    return C, Cdot, d, omega, bary


def synodic_to_inertial(x_nd: np.ndarray, emb_helio: np.ndarray, gm_sun: float, gm_emb: float) -> np.ndarray:
    """Non-dimensional synodic state(s) (..., 6) -> heliocentric ECLIPJ2000 km, km/s.

    Pulsating, rotating frame: r = b + d * C^T x, v = b' + d' C^T x + d Cdot^T x
    + d * omega * C^T x' (x' the derivative with respect to the non-dimensional
    time tau = omega t).
    """
    C, Cdot, d, omega, bary = synodic_basis(emb_helio, gm_sun, gm_emb)
    ddot = np.dot(emb_helio[:3], emb_helio[3:]) / d
    x = np.asarray(x_nd, dtype=float)
    pos = x[..., :3]
    vel = x[..., 3:]
    r = bary[:3] + d * pos @ C
    v = bary[3:] + ddot * pos @ C + d * pos @ Cdot + d * omega * vel @ C
    return np.concatenate([r, v], axis=-1)


def inertial_to_synodic(s_km: np.ndarray, emb_helio: np.ndarray, gm_sun: float, gm_emb: float) -> np.ndarray:
    """Inverse of :func:`synodic_to_inertial` (same units and conventions): (..., 6) states, one epoch."""
    s = np.asarray(s_km, dtype=float)
    flat = s.reshape(-1, 6)
    emb = np.broadcast_to(np.asarray(emb_helio, dtype=float), flat.shape)
    return inertial_to_synodic_many(flat, emb, gm_sun, gm_emb).reshape(s.shape)


def inertial_to_synodic_many(states_km: np.ndarray, emb_helio: np.ndarray, gm_sun: float, gm_emb: float) -> np.ndarray:
    """Vectorised :func:`inertial_to_synodic`: row k of ``states_km`` with row k of ``emb_helio``.

    states_km, emb_helio: (m, 6) heliocentric ECLIPJ2000 km, km/s at the same epochs.
    Returns (m, 6) non-dimensional pulsating synodic states (velocity per
    non-dimensional time, i.e. divided by the instantaneous angular rate).
    """
    r = emb_helio[:, :3]
    v = emb_helio[:, 3:]
    d = np.linalg.norm(r, axis=1)
    h = np.cross(r, v)
    hn = np.linalg.norm(h, axis=1)
    ex = r / d[:, None]
    ez = h / hn[:, None]
    ey = np.cross(ez, ex)
    omega = hn / d**2
    ddot = np.einsum("ij,ij->i", r, v) / d
    exdot = (v - ddot[:, None] * ex) / d[:, None]
    eydot = np.cross(ez, exdot)
    k = gm_emb / (gm_sun + gm_emb)
    rr = states_km[:, :3] - k * r
    vv = states_km[:, 3:] - k * v
    C = np.stack([ex, ey, ez], axis=1)  # (m, 3, 3) rows = unit vectors
    Cdot = np.stack([exdot, eydot, np.zeros_like(ez)], axis=1)
    pos = np.einsum("mij,mj->mi", C, rr) / d[:, None]
    # vv = ddot C^T pos + d Cdot^T pos + d omega C^T vel
    rest = vv - ddot[:, None] * np.einsum("mji,mj->mi", C, pos) - d[:, None] * np.einsum("mji,mj->mi", Cdot, pos)
    vel = np.einsum("mij,mj->mi", C, rest) / (d * omega)[:, None]
    return np.concatenate([pos, vel], axis=1)
