"""Compiled kernels of the heliocentric n-body model (see :mod:`neoflyby.dynamics.nbody`).

Context ``ctx = (meta, coef, seg_of, rot, codes, gms, params)``,
params = [mu_c, gr_flag, gm_sun] (km^3/s^2). Frame heliocentric ECLIPJ2000,
km, km/s, seconds past J2000 TDB.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..constants import C_KMS
from ..ephem.de421 import record, ssb_state_eq

C2 = C_KMS * C_KMS


@njit(cache=True)
def _seg_pos(meta, coef, iseg, et, out, k0):
    """Position-only Chebyshev evaluation (faster than the full state).

    The three axes' Clenshaw recurrences run in one loop: each axis gets exactly the operations of its own
    recurrence (bit-identical to three loops), and the three independent chains overlap in the processor
    instead of waiting on one another (the recurrence is latency-bound).
    """
    rec, tau, rad, ncf = record(meta, coef, iseg, et)
    tt = 2.0 * tau
    bx = rec + 2
    by = bx + ncf
    bz = by + ncf
    x1 = 0.0
    x2 = 0.0
    y1 = 0.0
    y2 = 0.0
    z1 = 0.0
    z2 = 0.0
    for k in range(ncf - 1, 0, -1):
        x0 = coef[bx + k] + tt * x1 - x2
        y0 = coef[by + k] + tt * y1 - y2
        z0 = coef[bz + k] + tt * z1 - z2
        x2 = x1
        x1 = x0
        y2 = y1
        y1 = y0
        z2 = z1
        z1 = z0
    out[k0] += coef[bx] + tau * x1 - x2
    out[k0 + 1] += coef[by] + tau * y1 - y2
    out[k0 + 2] += coef[bz] + tau * z1 - z2


@njit(cache=True)
def _ssb_pos(meta, coef, seg_of, code, et, out, k0):
    for k in range(3):
        out[k0 + k] = 0.0
    c = code
    while c != 0:
        iseg = int(seg_of[c])
        _seg_pos(meta, coef, iseg, et, out, k0)
        c = int(meta[iseg, 1])


@njit(cache=True)
def perturber_positions(ctx, et, P):
    """Heliocentric ECLIPJ2000 positions (km) of ctx's perturbers into P[n, 3]."""
    meta, coef, seg_of, rot, codes, gms, params = ctx
    buf = np.empty(3)
    sun = np.empty(3)
    _ssb_pos(meta, coef, seg_of, 10, et, sun, 0)
    for j in range(codes.size):
        _ssb_pos(meta, coef, seg_of, codes[j], et, buf, 0)
        bx = buf[0] - sun[0]
        by = buf[1] - sun[1]
        bz = buf[2] - sun[2]
        P[j, 0] = rot[0, 0] * bx + rot[0, 1] * by + rot[0, 2] * bz
        P[j, 1] = rot[1, 0] * bx + rot[1, 1] * by + rot[1, 2] * bz
        P[j, 2] = rot[2, 0] * bx + rot[2, 1] * by + rot[2, 2] * bz


@njit(cache=True)
def body_state(ctx, code, et, out):
    """Heliocentric ECLIPJ2000 state (km, km/s) of NAIF body ``code`` into out[6]."""
    meta, coef, seg_of, rot, codes, gms, params = ctx
    sun = np.empty(6)
    b = np.empty(6)
    ssb_state_eq(meta, coef, seg_of, 10, et, sun)
    ssb_state_eq(meta, coef, seg_of, code, et, b)
    for k in range(6):
        b[k] -= sun[k]
    for r in range(3):
        out[r] = rot[r, 0] * b[0] + rot[r, 1] * b[1] + rot[r, 2] * b[2]
        out[3 + r] = rot[r, 0] * b[3] + rot[r, 1] * b[4] + rot[r, 2] * b[5]


@njit(cache=True)
def _accel(ctx, et, y, a, jac, want_jac):
    """Acceleration a[3]; when want_jac, jac[3, 6] = d a / d (r, v)."""
    meta, coef, seg_of, rot, codes, gms, params = ctx
    mu_c = params[0]
    gr = params[1]
    gm_sun = params[2]
    nb = codes.size
    P = np.empty((nb, 3))
    perturber_positions(ctx, et, P)
    x, yy, z = y[0], y[1], y[2]
    r2 = x * x + yy * yy + z * z
    r = np.sqrt(r2)
    ir3 = 1.0 / (r2 * r)
    a[0] = -mu_c * x * ir3
    a[1] = -mu_c * yy * ir3
    a[2] = -mu_c * z * ir3
    if want_jac:
        for i in range(3):
            for j in range(6):
                jac[i, j] = 0.0
        ir5 = ir3 / r2
        rv = (x, yy, z)
        for i in range(3):
            for j in range(3):
                jac[i, j] += mu_c * 3.0 * rv[i] * rv[j] * ir5
            jac[i, i] -= mu_c * ir3
    for j in range(nb):
        dx = x - P[j, 0]
        dy = yy - P[j, 1]
        dz = z - P[j, 2]
        d2 = dx * dx + dy * dy + dz * dz
        d = np.sqrt(d2)
        id3 = 1.0 / (d2 * d)
        p2 = P[j, 0] ** 2 + P[j, 1] ** 2 + P[j, 2] ** 2
        ip3 = 1.0 / (p2 * np.sqrt(p2))
        g = gms[j]
        a[0] += -g * dx * id3 - g * P[j, 0] * ip3
        a[1] += -g * dy * id3 - g * P[j, 1] * ip3
        a[2] += -g * dz * id3 - g * P[j, 2] * ip3
        if want_jac:
            id5 = id3 / d2
            dd = (dx, dy, dz)
            for i in range(3):
                for k in range(3):
                    jac[i, k] += g * 3.0 * dd[i] * dd[k] * id5
                jac[i, i] -= g * id3
    if gr > 0.0:
        vx, vy, vz = y[3], y[4], y[5]
        v2 = vx * vx + vy * vy + vz * vz
        rdv = x * vx + yy * vy + z * vz
        k = gm_sun / C2
        c1 = 4.0 * gm_sun / r - v2
        fx = c1 * x + 4.0 * rdv * vx
        fy = c1 * yy + 4.0 * rdv * vy
        fz = c1 * z + 4.0 * rdv * vz
        a[0] += k * fx * ir3
        a[1] += k * fy * ir3
        a[2] += k * fz * ir3
        if want_jac:
            rr = (x, yy, z)
            vv = (vx, vy, vz)
            ff = (fx, fy, fz)
            ir5 = ir3 / r2
            for i in range(3):
                for j in range(3):
                    dfdr = -4.0 * gm_sun * ir3 * rr[i] * rr[j] + 4.0 * vv[i] * vv[j]
                    if i == j:
                        dfdr += c1
                    jac[i, j] += k * (dfdr * ir3 - 3.0 * ff[i] * rr[j] * ir5)
                    dfdv = -2.0 * rr[i] * vv[j] + 4.0 * vv[i] * rr[j]
                    if i == j:
                        dfdv += 4.0 * rdv
                    jac[i, 3 + j] += k * dfdv * ir3


@njit(cache=True)
def state_derivative(ctx, t, y, out, want_jac):
    """out[0:6] = (v, a) for y[0:6]; returns the 3x6 acceleration Jacobian (filled when want_jac)."""
    a = np.empty(3)
    jac = np.empty((3, 6))
    _accel(ctx, t, y, a, jac, want_jac)
    for k in range(3):
        out[k] = y[3 + k]
        out[3 + k] = a[k]
    return jac


@njit(cache=True)
def rhs(t, y, out, ctx):
    """Right-hand side for one particle, y = [r (km), v (km/s)]."""
    state_derivative(ctx, t, y, out, False)


@njit(cache=True)
def rhs_stm(t, y, out, ctx):
    """Right-hand side with variational equations: y = [r, v, Phi (36, row-major)]."""
    jac = state_derivative(ctx, t, y, out, True)
    # Phi' = F Phi with F = [[0, I], [jac_r, jac_v]]
    for c in range(6):
        for i in range(3):
            out[6 + i * 6 + c] = y[6 + (3 + i) * 6 + c]
        for i in range(3):
            acc = 0.0
            for k in range(6):
                acc += jac[i, k] * y[6 + k * 6 + c]
            out[6 + (3 + i) * 6 + c] = acc


@njit(cache=True)
def earth_range_rate(t, y, ctx):
    """Event function: (r - r_Earth).(v - v_Earth), km^2/s (zero at range extrema)."""
    e = np.empty(6)
    body_state(ctx, 399, t, e)
    return ((y[0] - e[0]) * (y[3] - e[3]) + (y[1] - e[1]) * (y[4] - e[4])
            + (y[2] - e[2]) * (y[5] - e[5]))


