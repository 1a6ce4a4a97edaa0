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
params = [mu_c, gr_flag, gm_sun]; build it with :func:`make_context`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..constants import C_KMS, GM_KM3_S2, GM_SUN
from ..ephem.de421 import _seg_state, load_tables
from ..frames import ECL_FROM_EQ
from . import dop853

C2 = C_KMS * C_KMS

DEFAULT_PERTURBERS = ("mercury", "venus", "earth", "moon", "mars", "jupiter", "saturn", "uranus", "neptune")


@njit(cache=True)
def _seg_pos(meta, coef, iseg, et, out, k0):
    """Position-only Chebyshev evaluation (faster than the full state)."""
    init = meta[iseg, 2]
    intlen = meta[iseg, 3]
    rsize = int(meta[iseg, 4])
    nrec = int(meta[iseg, 5])
    off = int(meta[iseg, 6])
    idx = int((et - init) // intlen)
    if idx < 0:
        idx = 0
    elif idx >= nrec:
        idx = nrec - 1
    rec = off + idx * rsize
    tau = (et - coef[rec]) / coef[rec + 1]
    ncf = (rsize - 2) // 3
    tt = 2.0 * tau
    for c in range(3):
        base = rec + 2 + c * ncf
        # Clenshaw recurrence
        b1 = 0.0
        b2 = 0.0
        for k in range(ncf - 1, 0, -1):
            b0 = coef[base + k] + tt * b1 - b2
            b2 = b1
            b1 = b0
        out[k0 + c] += coef[base] + tau * b1 - b2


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
    tmp = np.empty(6)
    for s in range(2):
        cc = 10 if s == 0 else code
        tgt = sun if s == 0 else b
        for k in range(6):
            tgt[k] = 0.0
        c = cc
        while c != 0:
            iseg = int(seg_of[c])
            _seg_state(meta, coef, iseg, et, tmp, 0)
            for k in range(6):
                tgt[k] += tmp[k]
            c = int(meta[iseg, 1])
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
def rhs(t, y, out, ctx):
    """Right-hand side for one particle, y = [r (km), v (km/s)]."""
    a = np.empty(3)
    jac = np.empty((3, 6))
    _accel(ctx, t, y, a, jac, False)
    out[0] = y[3]
    out[1] = y[4]
    out[2] = y[5]
    out[3] = a[0]
    out[4] = a[1]
    out[5] = a[2]


@njit(cache=True)
def rhs_stm(t, y, out, ctx):
    """Right-hand side with variational equations: y = [r, v, Phi (36, row-major)]."""
    a = np.empty(3)
    jac = np.empty((3, 6))
    _accel(ctx, t, y, a, jac, True)
    out[0] = y[3]
    out[1] = y[4]
    out[2] = y[5]
    out[3] = a[0]
    out[4] = a[1]
    out[5] = a[2]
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


def resolve_bodies(bodies) -> np.ndarray:
    """Perturber names or NAIF codes -> int64 codes; unknown names raise."""
    from ..constants import BODY_CODES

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
    tab = load_tables()
    codes = resolve_bodies(bodies)
    gms = np.array([GM_KM3_S2[int(c)] for c in codes], dtype=np.float64)
    params = np.array([GM_SUN if mu_central is None else mu_central, 1.0 if gr else 0.0, GM_SUN])
    return (tab.meta, tab.coef, tab.seg_of, np.ascontiguousarray(ECL_FROM_EQ), codes, gms, params)


DEFAULT_RTOL = 1e-12
# absolute tolerance: 1 mm in position, 1e-9 km/s in velocity (km units)
def default_atol(n: int = 6) -> np.ndarray:
    atol = np.empty(n)
    atol[:3] = 1e-6
    atol[3:6] = 1e-12
    if n > 6:
        atol[6:] = 1e-12
    return atol


def propagate_state(ctx, t0_s: float, state0, t1_s: float, rtol: float = DEFAULT_RTOL,
                    atol=None, stm: bool = False, hmax_s: float = 30 * 86400.0, max_steps: int = 10_000_000):
    """Propagate one heliocentric ECLIPJ2000 state (km, km/s) from t0 to t1 (s past J2000 TDB).

    Returns the final state (6,), or (state, Phi[6, 6]) when ``stm``.
    Raises RuntimeError when the integrator fails.
    """
    y0 = np.asarray(state0, dtype=np.float64)
    if stm:
        y0 = np.concatenate([y0, np.eye(6).ravel()])
        f = rhs_stm
    else:
        f = rhs
    if atol is None:
        atol = default_atol(y0.size)
    y1, nsteps, status = dop853.propagate(f, ctx, float(t0_s), y0, float(t1_s), float(rtol),
                                          np.asarray(atol, dtype=np.float64), float(hmax_s), int(max_steps))
    if status != dop853.OK:
        raise RuntimeError(f"n-body propagation failed (status {status}) after {nsteps} steps")
    if stm:
        return y1[:6], y1[6:].reshape(6, 6)
    return y1
