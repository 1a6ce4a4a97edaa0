"""Target ephemerides around Earth encounters, and their interpolation.

Sampling: for each encounter, a uniform grid of ``step_hours`` over
``+/- half_window_days`` around the close-approach epoch, plus a fine grid
near the encounter where the geocentric geometry changes faster than the
coarse grid resolves. With tau = d_ca / v_rel (s), the fine grid has
spacing clip(0.1 tau, 60 s, step) over +/- clip(30 tau, 0, half window).
(Choice: cubic Hermite error scales like h^4 |r''''| and near an encounter
|r''''| ~ (GM_E / d^2) / tau^2; h = 0.1 tau keeps it far below 1 km for
every 2019-2030 target, which a test checks against direct propagation.)

States come from the same n-body propagator as the close approaches
(heliocentric ECLIPJ2000, km, km/s, TDB).

Interpolation: :class:`HermiteEphemeris`, piecewise cubic Hermite in
position using the stored positions and velocities; velocity from the
derivative of the cubic.
"""

from __future__ import annotations

import numpy as np

from ..dynamics import dop853, models, nbody
from ..interpolation import hermite_many


def encounter_grid(ca_et_s: float, dist_km: float, v_rel_kms: float, half_window_days: float,
                   step_hours: float) -> np.ndarray:
    """Sorted sample epochs (s past J2000 TDB) around one encounter."""
    step = step_hours * 3600.0
    half = half_window_days * 86400.0
    n = int(np.floor(half / step))
    coarse = ca_et_s + step * np.arange(-n, n + 1)
    tau = dist_km / max(v_rel_kms, 1e-3)
    fine_step = float(np.clip(0.1 * tau, 60.0, step))
    pieces = [coarse, [ca_et_s - half, ca_et_s + half]]
    if fine_step < step:
        fine_half = float(np.clip(30.0 * tau, 0.0, half))
        m = int(np.floor(fine_half / fine_step))
        pieces.append(ca_et_s + fine_step * np.arange(-m, m + 1))
    t = np.unique(np.concatenate(pieces))
    return t


def sample_orbit(ctx, et0_s: float, state0, times_s, rtol: float = 1e-12, stm: bool = False):
    """States at ``times_s`` (any order) from (et0, state0). Returns (m, 6) or (m, 42) with STM."""
    times = np.asarray(times_s, dtype=np.float64)
    y0 = np.asarray(state0, dtype=np.float64)
    if stm:
        y0 = np.concatenate([y0[:6], np.eye(6).ravel()])
    f = models.NBODY_STM if stm else models.NBODY
    atol = nbody.default_atol(y0.size)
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


class HermiteEphemeris:
    """Piecewise cubic Hermite interpolation of sampled states.

    t_s: (m,) strictly increasing epochs, s past J2000 TDB;
    states: (m, 6) heliocentric ECLIPJ2000 km, km/s.
    ``__call__(t)`` returns (..., 6) states; outside the sampled span it raises.
    """

    def __init__(self, t_s, states):
        t = np.asarray(t_s, dtype=float)
        s = np.asarray(states, dtype=float)
        if t.ndim != 1 or s.shape != (t.size, 6) or t.size < 2:
            raise ValueError("HermiteEphemeris needs m >= 2 epochs and (m, 6) states")
        if np.any(np.diff(t) <= 0):
            raise ValueError("HermiteEphemeris epochs must be strictly increasing")
        self.t = t
        self.s = s

    @property
    def span(self):
        return self.t[0], self.t[-1]

    def __call__(self, t_s):
        tq = np.atleast_1d(np.asarray(t_s, dtype=float))
        if tq.min() < self.t[0] - 1e-6 or tq.max() > self.t[-1] + 1e-6:
            raise ValueError(f"epoch outside the sampled ephemeris span [{self.t[0]}, {self.t[-1]}] s")
        pos, vel = hermite_many(self.t, self.s[:, :3], self.s[:, 3:], tq)
        out = np.concatenate([pos, vel], axis=1)
        return out[0] if np.ndim(t_s) == 0 else out
