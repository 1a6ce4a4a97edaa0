"""Earth close approaches of catalogue orbits, computed by n-body propagation.

The project's own CNEOS-style computation: each orbit is propagated from its
catalogue epoch backward to the window start and forward to the window end
in the heliocentric n-body model of :mod:`neoflyby.dynamics.nbody` (DE421
perturbers, optional 1PN solar term). Every minimum of the geocentric
distance is located as an increasing zero of the range-rate
(r - r_E).(v - v_E), refined by the Illinois method where each trial state
is an exact DOP853 step from the bracketing step's start (so the minimum is
as accurate as the integration). Minima below the distance threshold are
kept.

Inputs: epochs and window as seconds past J2000 TDB; states heliocentric
ECLIPJ2000 km, km/s. Outputs: encounter epoch (s past J2000 TDB),
geocentric distance (km), relative speed (km/s), and the asteroid state.

The batch loop runs in compiled code, in parallel over asteroids (numba
``prange``); the number of threads follows ``NUMBA_NUM_THREADS`` or
:func:`numba.set_num_threads`.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from ..dynamics import dop853, models, nbody_kernels

MAX_EVENTS_PER_ORBIT = 64


@njit(cache=True, parallel=True)
def _encounter_batch(model, ev, ctx, et0, states, et_start, et_end, dist_max_km, rtol, atol, hmax, max_steps, t_tol):
    m = et0.size
    K = MAX_EVENTS_PER_ORBIT
    out_t = np.full((m, K), np.nan)
    out_d = np.full((m, K), np.nan)
    out_v = np.full((m, K), np.nan)
    out_s = np.full((m, K, 6), np.nan)
    count = np.zeros(m, dtype=np.int64)
    status = np.zeros(m, dtype=np.int64)
    for i in prange(m):
        e = np.empty(6)
        k = 0
        for leg in range(2):
            t1 = et_start if leg == 0 else et_end
            te, ye, yf, tf, ns, st = dop853.propagate_events(
                model, ctx, ev, et0[i], states[i], t1, rtol, atol, hmax, max_steps, 1, K, False, t_tol)
            if st != 0:
                status[i] = st
            for j in range(te.size):
                nbody_kernels.body_state(ctx, 399, te[j], e)
                dx = ye[j, 0] - e[0]
                dy = ye[j, 1] - e[1]
                dz = ye[j, 2] - e[2]
                d = np.sqrt(dx * dx + dy * dy + dz * dz)
                if d <= dist_max_km and k < K:
                    dvx = ye[j, 3] - e[3]
                    dvy = ye[j, 4] - e[4]
                    dvz = ye[j, 5] - e[5]
                    out_t[i, k] = te[j]
                    out_d[i, k] = d
                    out_v[i, k] = np.sqrt(dvx * dvx + dvy * dvy + dvz * dvz)
                    for c in range(6):
                        out_s[i, k, c] = ye[j, c]
                    k += 1
        count[i] = k
    return out_t, out_d, out_v, out_s, count, status


def find_encounters(ctx, et0_s, states_km, et_start_s: float, et_end_s: float, dist_max_km: float,
                    rtol: float = 1e-11, t_tol_s: float = 0.1):
    """Earth encounters of many orbits.

    et0_s: (m,) epochs of the states; states_km: (m, 6).
    Returns dict of flat arrays: index (row in the input), et_s, dist_km,
    v_rel_kms, state (k, 6); and per-orbit status (0 ok).
    """
    et0 = np.ascontiguousarray(et0_s, dtype=np.float64)
    Y = np.ascontiguousarray(states_km, dtype=np.float64)
    atol = np.array([1e-4, 1e-4, 1e-4, 1e-10, 1e-10, 1e-10])
    t, d, v, s, count, status = _encounter_batch(
        models.NBODY, models.EV_EARTH_RANGE_RATE, ctx, et0, Y, float(et_start_s), float(et_end_s),
        float(dist_max_km), float(rtol), atol, 20 * 86400.0, 2_000_000, float(t_tol_s))
    mask = np.isfinite(t)
    idx = np.nonzero(mask)[0]
    return {
        "index": idx, "et_s": t[mask], "dist_km": d[mask], "v_rel_kms": v[mask], "state": s[mask],
        "status": status, "count": count,
    }
