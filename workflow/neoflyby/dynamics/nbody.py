"""Heliocentric n-body dynamics of massless bodies with DE421 perturbers.

Frame and units: heliocentric ECLIPJ2000, km, km/s; time in seconds past
J2000 TDB. The perturbing bodies' positions are evaluated from the DE421
Chebyshev tables inside the compiled right-hand side (exact DE421, no
interpolation of samples).

Equations of motion of a massless particle at heliocentric r:

    a = -mu_c r/|r|^3
        + sum_j GM_j [ (r_j - r)/|r_j - r|^3 - r_j/|r_j|^3 ]      (direct + indirect)
        + a_GR

with mu_c = GM_Sun by default (the Mars test uses GM_Sun + GM_Mars, the
exact heliocentric two-body term for a massive body), and the optional 1PN
solar term (Schwarzschild, PPN beta = gamma = 1)

    a_GR = GM_Sun / (c^2 |r|^3) [ (4 GM_Sun/|r| - |v|^2) r + 4 (r.v) v ].

Perturbers are NAIF codes: planet-system barycentres 1..9, Earth 399 and
Moon 301 separately or the EMB 3. The variational right-hand side appends
the 6x6 state-transition matrix (row-major) with analytic partials of all
terms above, GR included.

Context tuple ``ctx`` = (meta, coef, seg_of, rot, codes, gms, params) with
params = [mu_c, gr_flag, gm_sun]; build it with :func:`make_context`. The
compiled kernels live in :mod:`.nbody_kernels`; this module holds the thin
Python wrappers.
"""

from __future__ import annotations

import numpy as np

from ..constants import BODY_CODES, GM_KM3_S2, GM_SUN
from . import models
from .nbody_kernels import body_state, earth_range_rate, perturber_positions, rhs, rhs_stm  # noqa: F401
from . import dop853

DEFAULT_PERTURBERS = ("mercury", "venus", "earth", "moon", "mars", "jupiter", "saturn", "uranus", "neptune")


def resolve_bodies(bodies) -> np.ndarray:
    """Perturber names or NAIF codes -> int64 codes; unknown names raise."""
    out = []
    for b in bodies:
        if isinstance(b, (int, np.integer)):
            out.append(int(b))
            continue
        key = str(b).lower()
        if key not in BODY_CODES or key == "sun":
            raise ValueError(f"unknown perturbing body {b!r}; expected one of "
                             f"{sorted(k for k in BODY_CODES if k != 'sun')}")
        out.append(BODY_CODES[key])
    return np.array(out, dtype=np.int64)


def make_context(bodies=DEFAULT_PERTURBERS, gr: bool = True, mu_central: float | None = None):
    """Build the numba context tuple for :func:`rhs` / :func:`rhs_stm`."""
    codes = resolve_bodies(bodies)
    gms = np.array([GM_KM3_S2[int(c)] for c in codes], dtype=np.float64)
    params = np.array([GM_SUN if mu_central is None else mu_central, 1.0 if gr else 0.0, GM_SUN])
    return models.make_ctx(codes, gms, params)


DEFAULT_RTOL = 1e-12
# absolute tolerance: 1 mm in position, 1e-9 km/s in velocity (km units)
def default_atol(n: int = 6) -> np.ndarray:
    atol = np.empty(n)
    atol[:3] = 1e-6
    atol[3:6] = 1e-12
    if n > 6:
        atol[6:] = 1e-12
    return atol


HMAX_S = 30 * 86400.0          # the integrator's largest step (s)
MAX_STEPS = 10_000_000


def propagate_state(ctx, t0_s: float, state0, t1_s: float, rtol: float = DEFAULT_RTOL, atol=None,
                    stm: bool = False):
    """Propagate one heliocentric ECLIPJ2000 state (km, km/s) from t0 to t1 (s past J2000 TDB), steps at most
    :data:`HMAX_S`, at most :data:`MAX_STEPS` of them.

    Returns the final state (6,), or (state, Phi[6, 6]) when ``stm``.
    Raises RuntimeError when the integrator fails.
    """
    y0 = np.asarray(state0, dtype=np.float64)
    if stm:
        y0 = np.concatenate([y0, np.eye(6).ravel()])
        f = models.NBODY_STM
    else:
        f = models.NBODY
    if atol is None:
        atol = default_atol(y0.size)
    y1, nsteps, status = dop853.propagate(f, ctx, float(t0_s), y0, float(t1_s), float(rtol),
                                          np.asarray(atol, dtype=np.float64), HMAX_S, MAX_STEPS)
    if status != dop853.OK:
        raise RuntimeError(f"n-body propagation failed (status {status}) after {nsteps} steps")
    if stm:
        return y1[:6], y1[6:].reshape(6, 6)
    return y1


def sample_orbit(ctx, et0_s: float, state0, times_s, rtol: float = 1e-12, stm: bool = False):
    """States at ``times_s`` (any order) from (et0, state0). Returns (m, 6) or (m, 42) with STM."""
    times = np.asarray(times_s, dtype=np.float64)
    y0 = np.asarray(state0, dtype=np.float64)
    if stm:
        y0 = np.concatenate([y0[:6], np.eye(6).ravel()])
    f = models.NBODY_STM if stm else models.NBODY
    atol = default_atol(y0.size)
    out = np.empty((times.size, y0.size))
    order = np.argsort(times)
    ts_sorted = times[order]
    back = ts_sorted < et0_s
    res = np.empty((times.size, y0.size))
    if back.any():
        tb = ts_sorted[back][::-1].copy()
        Y, _, st = dop853.propagate_grid(f, ctx, float(et0_s), y0, tb, rtol, atol, 20 * 86400.0, 5_000_000)
        if st != 0:
            raise RuntimeError(f"ephemeris propagation failed (status {st})")
        res[np.nonzero(back)[0]] = Y[::-1]
    if (~back).any():
        tf = ts_sorted[~back].copy()
        Y, _, st = dop853.propagate_grid(f, ctx, float(et0_s), y0, tf, rtol, atol, 20 * 86400.0, 5_000_000)
        if st != 0:
            raise RuntimeError(f"ephemeris propagation failed (status {st})")
        res[np.nonzero(~back)[0]] = Y
    out[order] = res
    return out
