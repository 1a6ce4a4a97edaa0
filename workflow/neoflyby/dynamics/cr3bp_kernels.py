"""Compiled kernels of the CR3BP (see :mod:`neoflyby.dynamics.cr3bp`). ``ctx`` here is params = [mu]."""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def _grad(mu, x, y, z):
    """Gradient of the CR3BP effective potential at (x, y, z): (ax, ay, az), synodic non-dimensional units,
    without the Coriolis terms (added by the right-hand side)."""
    dx = x + mu
    rx = x - 1.0 + mu
    d2 = dx * dx + y * y + z * z
    r2 = rx * rx + y * y + z * z
    d3 = d2 * np.sqrt(d2)
    r3 = r2 * np.sqrt(r2)
    ax = -(1.0 - mu) * dx / d3 - mu * rx / r3 + x
    ay = -(1.0 - mu) * y / d3 - mu * y / r3 + y
    az = -(1.0 - mu) * z / d3 - mu * z / r3
    return ax, ay, az


@njit(cache=True)
def rhs(t, s, out, ctx):
    mu = ctx[0]
    ax, ay, az = _grad(mu, s[0], s[1], s[2])
    out[0] = s[3]
    out[1] = s[4]
    out[2] = s[5]
    out[3] = ax + 2.0 * s[4]
    out[4] = ay - 2.0 * s[3]
    out[5] = az


@njit(cache=True)
def jacobian(mu, x, y, z):
    """3x3 Hessian of the effective potential (the A_rr block of the variational equations)."""
    dx = x + mu
    rx = x - 1.0 + mu
    d2 = dx * dx + y * y + z * z
    r2 = rx * rx + y * y + z * z
    d3 = d2 * np.sqrt(d2)
    r3 = r2 * np.sqrt(r2)
    d5 = d3 * d2
    r5 = r3 * r2
    p = (dx, y, z)
    q = (rx, y, z)
    U = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            v = 3.0 * (1.0 - mu) * p[i] * p[j] / d5 + 3.0 * mu * q[i] * q[j] / r5
            if i == j:
                v -= (1.0 - mu) / d3 + mu / r3
            U[i, j] = v
    U[0, 0] += 1.0
    U[1, 1] += 1.0
    return U


@njit(cache=True)
def rhs_stm(t, s, out, ctx):
    """State + 6x6 STM (row-major): Phi' = A Phi, A = [[0, I], [U, 2 Omega]]."""
    mu = ctx[0]
    rhs(t, s, out, ctx)
    U = jacobian(mu, s[0], s[1], s[2])
    for c in range(6):
        for i in range(3):
            out[6 + i * 6 + c] = s[6 + (3 + i) * 6 + c]
        vx = s[6 + 3 * 6 + c]
        vy = s[6 + 4 * 6 + c]
        for i in range(3):
            acc = 0.0
            for k in range(3):
                acc += U[i, k] * s[6 + k * 6 + c]
            out[6 + (3 + i) * 6 + c] = acc
        out[6 + 3 * 6 + c] += 2.0 * vy
        out[6 + 4 * 6 + c] -= 2.0 * vx


