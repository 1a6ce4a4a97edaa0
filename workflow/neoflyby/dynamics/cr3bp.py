"""Circular restricted three-body problem (Sun-EMB), non-dimensional synodic frame.

Frame (DESIGN.md section 3): origin at the Sun-EMB barycentre, x from the
Sun to the EMB, z along the orbital angular momentum. The Sun sits at
(-mu, 0, 0), the EMB at (1 - mu, 0, 0). Units: length = Sun-EMB distance,
time = 1 / mean motion (so one synodic revolution is 2 pi), velocity =
length / time. Equations of motion: 01 Eq. (1).

The compiled right-hand sides live in :mod:`.cr3bp_kernels` and are reached
through the model ids of :mod:`.models` (``CR3BP``, ``CR3BP_STM``) with
params = [mu]; they are compiled once and cached on disk (no per-call
rebuild). This module holds the thin Python wrappers.
"""

from __future__ import annotations

import numpy as np

from ..constants import DAY_S, GM_EMB, GM_SUN
from . import models
from .cr3bp_kernels import jacobian, rhs, rhs_stm  # noqa: F401
from . import dop853


ND = ["x", "y", "z", "vx", "vy", "vz"]    # the non-dimensional synodic state columns of every table


def units(length_unit_km: float) -> dict:
    """Length (km), time (s, days) and velocity (km/s) units of the Sun-EMB CR3BP: the length unit is the
    Sun-EMB distance ``cr3bp.length_unit_km``, the time unit 1/n with n the mean motion of the two masses
    (GM_Sun + GM_EMB), the velocity unit L n."""
    n = np.sqrt((GM_SUN + GM_EMB) / length_unit_km**3)
    return {"L_km": length_unit_km, "T_s": 1.0 / n, "T_days": 1.0 / n / DAY_S, "V_kms": length_unit_km * n}


def jacobi_constant(state, mu):
    """C = 2 Omega - v^2 with Omega = (x^2 + y^2)/2 + (1-mu)/d + mu/r (+ mu(1-mu)/2 omitted)."""
    s = np.atleast_2d(state)
    x, y, z = s[:, 0], s[:, 1], s[:, 2]
    d = np.sqrt((x + mu) ** 2 + y**2 + z**2)
    r = np.sqrt((x - 1 + mu) ** 2 + y**2 + z**2)
    om = 0.5 * (x**2 + y**2) + (1 - mu) / d + mu / r
    C = 2 * om - np.sum(s[:, 3:6] ** 2, axis=1)
    return C if np.ndim(state) > 1 else float(C[0])


def collinear_point(lpoint: str, mu: float) -> tuple[float, float]:
    """(x_L, gamma): synodic x of L1/L2 and its distance gamma from the EMB (non-dimensional)."""
    from scipy.optimize import brentq

    if lpoint == "L1":
        f = lambda g: g**5 - (3 - mu) * g**4 + (3 - 2 * mu) * g**3 - mu * g**2 + 2 * mu * g - mu  # noqa: E731
        g = brentq(f, 1e-6, 0.5, xtol=1e-16, rtol=1e-15)
        return 1 - mu - g, g
    if lpoint == "L2":
        f = lambda g: g**5 + (3 - mu) * g**4 + (3 - 2 * mu) * g**3 - mu * g**2 - 2 * mu * g - mu  # noqa: E731
        g = brentq(f, 1e-6, 0.5, xtol=1e-16, rtol=1e-15)
        return 1 - mu + g, g
    raise ValueError(f"lpoint must be 'L1' or 'L2', not {lpoint!r}")


RTOL = 1e-13
ATOL = np.full(42, 1e-14)


def _ctx(mu):
    return models.make_ctx(params=[mu])


def _initial(state, stm):
    """(initial vector, model id): the 6-state, with the identity STM appended when ``stm``."""
    y0 = np.asarray(state, dtype=np.float64)[:6]
    if stm:
        return np.concatenate([y0, np.eye(6).ravel()]), models.CR3BP_STM
    return y0.copy(), models.CR3BP


def propagate(state, t, mu, stm=False, rtol=RTOL):
    """Propagate a synodic state by non-dimensional time t. Returns state or (state, Phi)."""
    ctx = _ctx(mu)
    y0, f = _initial(state, stm)
    y1, n, st = dop853.propagate(f, ctx, 0.0, y0, float(t), rtol, ATOL[: y0.size], 1.0, 10_000_000)
    if st != 0:
        raise RuntimeError(f"CR3BP propagation failed (status {st})")
    return (y1[:6], y1[6:].reshape(6, 6)) if stm else y1


def sample(state, times, mu, stm=False, rtol=RTOL):
    """States at monotone non-dimensional times (all >= 0 or all <= 0). (m, 6) or (m, 42)."""
    ctx = _ctx(mu)
    y0, f = _initial(state, stm)
    Y, n, st = dop853.propagate_grid(f, ctx, 0.0, y0, np.asarray(times, dtype=np.float64), rtol,
                                     ATOL[: y0.size], 1.0, 10_000_000)
    if st != 0:
        raise RuntimeError(f"CR3BP propagation failed (status {st})")
    return Y


def next_crossing(state, mu, t_min=0.1, t_max=10.0, stm=False, rtol=RTOL):
    """First y = 0 crossing after t_min: returns (t, state[, Phi]) at the crossing."""
    ctx = _ctx(mu)
    y0, f = _initial(state, stm)
    atol = ATOL[: y0.size]
    # step past the start (which may sit on y = 0) before looking for the crossing
    y_a, _, st = dop853.propagate(f, ctx, 0.0, y0, t_min, rtol, atol, 1.0, 10_000_000)
    te, ye, yf, tf, n, st = dop853.propagate_events(f, ctx, models.EV_Y_ZERO, t_min, y_a, t_max, rtol, atol, 1.0,
                                                    10_000_000, 0, 1, True, 1e-14)
    if te.size == 0:
        raise RuntimeError("no x-z plane crossing found")
    if stm:
        return te[0], ye[0, :6], ye[0, 6:].reshape(6, 6)
    return te[0], ye[0, :6]
