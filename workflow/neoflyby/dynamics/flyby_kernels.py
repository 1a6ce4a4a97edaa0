"""Compiled right-hand side of the dual-flyby model (study 03 Eq. 14).

Two spacecraft and an asteroid about the Sun; the asteroid attracts the
spacecraft (point mass), only the Sun attracts the asteroid. Kilometre and
millimetre quantities next to 1 au positions are carried as differences, so
that both the integrator's error control and round-off see them at their own
scale:

    y = [s2 = x2 - xa (3), s2' (3), d = x1 - x2 (3), d' (3), xa (3), xa' (3)]

The solar parts of s2'' and d'' are tidal differences evaluated without
cancellation: for g(x, e) = (x+e)/|x+e|^3 - x/|x|^3,
g = e/r'^3 + x (r^3 - r'^3)/(r'^3 r^3), r - r' = -(2 x.e + e.e)/(r + r'),
r^3 - r'^3 = (r - r')(r^2 + r r' + r'^2).

params = [gm_sun, gm_ast] (km^3/s^2). km, km/s, seconds (any origin).
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def _tidal(x0, x1, x2, e0, e1, e2, out, k0, gm):
    """out[k0:k0+3] -= gm * g(x, e) (see module docstring)."""
    rs = x0 * x0 + x1 * x1 + x2 * x2
    r = np.sqrt(rs)
    q = 2.0 * (x0 * e0 + x1 * e1 + x2 * e2) + e0 * e0 + e1 * e1 + e2 * e2
    rps = rs + q
    rp = np.sqrt(rps)
    dr3 = (-q / (r + rp)) * (rs + r * rp + rps)
    irp3 = 1.0 / (rps * rp)
    c = dr3 * irp3 / (rs * r)
    out[k0] -= gm * (e0 * irp3 + x0 * c)
    out[k0 + 1] -= gm * (e1 * irp3 + x1 * c)
    out[k0 + 2] -= gm * (e2 * irp3 + x2 * c)


@njit(cache=True)
def rhs(t, y, out, params):
    gs = params[0]
    ga = params[1]
    s2x, s2y, s2z = y[0], y[1], y[2]
    dx, dy, dz = y[6], y[7], y[8]
    ax, ay, az = y[12], y[13], y[14]
    s1x, s1y, s1z = s2x + dx, s2y + dy, s2z + dz
    q2 = (s2x * s2x + s2y * s2y + s2z * s2z) ** 1.5
    q1 = (s1x * s1x + s1y * s1y + s1z * s1z) ** 1.5
    ras = ax * ax + ay * ay + az * az
    ira3 = 1.0 / (ras * np.sqrt(ras))
    for k in range(3):
        out[k] = y[3 + k]
        out[6 + k] = y[9 + k]
        out[12 + k] = y[15 + k]
        out[15 + k] = -gs * y[12 + k] * ira3
    out[3] = -ga * s2x / q2
    out[4] = -ga * s2y / q2
    out[5] = -ga * s2z / q2
    _tidal(ax, ay, az, s2x, s2y, s2z, out, 3, gs)
    out[9] = -ga * (s1x / q1 - s2x / q2)
    out[10] = -ga * (s1y / q1 - s2y / q2)
    out[11] = -ga * (s1z / q1 - s2z / q2)
    _tidal(ax + s2x, ay + s2y, az + s2z, dx, dy, dz, out, 9, gs)
