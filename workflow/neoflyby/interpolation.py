"""Piecewise cubic Hermite interpolation of sampled curves (positions and their derivatives).

One interpolant for the whole package: given samples ``t`` (strictly
increasing), positions ``X`` (m, 3) and derivatives ``V`` (m, 3) in
*position units per unit of t*, the cubic on [t_k, t_k+1] matches both ends'
values and derivatives (error O(h^4 |x''''|)). Units and frame are the
caller's (e.g. km and km/s with t in s, heliocentric ECLIPJ2000; or CR3BP
non-dimensional synodic with t in days and V per day).

* :func:`hermite` - one epoch, compiled (numba);
  used inside the correctors.
* :func:`hermite_many` - many epochs at once (numpy).

Outside the sampled span both extend the first or last cubic (callers that
must not extrapolate check the span, e.g. :class:`HermiteEphemeris` below).
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def hermite(ts, X, V, t):
    """Position and derivative at ``t`` (scalar); outside the span the end cubic is extended."""
    m = ts.size
    if t <= ts[0]:
        k = 0
    elif t >= ts[m - 1]:
        k = m - 2
    else:
        k = np.searchsorted(ts, t) - 1
        if k < 0:
            k = 0
        if k > m - 2:
            k = m - 2
    h = ts[k + 1] - ts[k]
    u = (t - ts[k]) / h
    h00 = 2 * u**3 - 3 * u**2 + 1
    h10 = u**3 - 2 * u**2 + u
    h01 = -2 * u**3 + 3 * u**2
    h11 = u**3 - u**2
    d00 = (6 * u**2 - 6 * u) / h
    d10 = 3 * u**2 - 4 * u + 1
    d01 = (-6 * u**2 + 6 * u) / h
    d11 = 3 * u**2 - 2 * u
    p = np.empty(3)
    v = np.empty(3)
    for c in range(3):
        p[c] = h00 * X[k, c] + h10 * h * V[k, c] + h01 * X[k + 1, c] + h11 * h * V[k + 1, c]
        v[c] = d00 * X[k, c] + d10 * V[k, c] + d01 * X[k + 1, c] + d11 * V[k + 1, c]
    return p, v


def hermite_many(t, X, V, tq, derivative: bool = True):
    """Positions (n, d) and, with ``derivative``, derivatives (n, d) at the epochs ``tq`` (n,), each from the cubic of
    the interval it falls in (the end interval outside the span); ``X``, ``V``: (m, d)."""
    t = np.asarray(t, dtype=float)
    tq = np.asarray(tq, dtype=float)
    k = np.clip(np.searchsorted(t, tq, side="right") - 1, 0, t.size - 2)
    h = (t[k + 1] - t[k])[:, None]
    u = ((tq - t[k])[:, None]) / h
    h00 = 2 * u**3 - 3 * u**2 + 1
    h10 = u**3 - 2 * u**2 + u
    h01 = -2 * u**3 + 3 * u**2
    h11 = u**3 - u**2
    pos = h00 * X[k] + h10 * h * V[k] + h01 * X[k + 1] + h11 * h * V[k + 1]
    if not derivative:
        return pos
    d00 = (6 * u**2 - 6 * u) / h
    d10 = 3 * u**2 - 4 * u + 1
    d01 = (-6 * u**2 + 6 * u) / h
    d11 = 3 * u**2 - 2 * u
    return pos, d00 * X[k] + d10 * V[k] + d01 * X[k + 1] + d11 * V[k + 1]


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
