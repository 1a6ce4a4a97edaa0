"""Adaptive Dormand-Prince 8(5,3) integrator compiled with numba.

This is the compiled core every propagation in the package runs on (the
poliastro-style split: plain compiled functions here, thin wrappers in the
model modules).  The Butcher tableau and error-estimator weights are taken
from :mod:`scipy.integrate._ivp.dop853_coefficients` (Hairer's DOP853); the
step-size controller and the 5th/3rd-order combined error norm follow
Hairer, Norsett & Wanner, *Solving ODEs I*, sec. II.10.

Right-hand sides and event functions are selected by integer ids from
:mod:`.models` (the ``model`` and ``ev`` arguments) and share one context
type, so every driver here is an ordinary function compiled once and cached
on disk: nothing is rebuilt per call or per process (:mod:`.models` says
why ids rather than function arguments).

Dense output is not used. States at grid times and at events are obtained by
one extra DOP853 step from the start of the accepted step that brackets them,
with a step no longer than the accepted one, so they carry the integrator's
own local accuracy rather than an interpolant's.

Units are whatever the model uses; ``atol`` is a per-component array.
Status codes: 0 ok, 1 max_steps reached, 2 step size underflow, 3 non-finite state or error estimate.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from scipy.integrate._ivp import dop853_coefficients as _dc

from . import models

N_STAGES = 12
_A = np.ascontiguousarray(_dc.A[:N_STAGES, :N_STAGES], dtype=np.float64)
_B = np.ascontiguousarray(_dc.B, dtype=np.float64)
_C = np.ascontiguousarray(_dc.C[:N_STAGES], dtype=np.float64)
_E3 = np.ascontiguousarray(_dc.E3, dtype=np.float64)
_E5 = np.ascontiguousarray(_dc.E5, dtype=np.float64)

SAFETY = 0.9
MIN_FACTOR = 0.2
MAX_FACTOR = 10.0

OK, MAX_STEPS, UNDERFLOW, NONFINITE = 0, 1, 2, 3

# states with at least this many components (the variational equations: 42, 110) take the stage-outer
# loop of _dop_step_wide; below it the component-outer loop is faster (a 6-dimensional grid: 10-15 %)
WIDE = 24


@njit(cache=True)
def dop_step(model, ctx, t, y, f0, h, K, ynew, fnew, rtol, atol, ytmp, A, B, C, E3, E5):
    """One DOP853 step of size h from (t, y) with f0 = f(t, y).

    Fills ynew, fnew = f(t+h, ynew) and returns the scaled error norm
    (accept when <= 1). K is a (13, n) work array, ytmp an (n,) work array.
    States of ``WIDE`` components or more take :func:`_dop_step_wide` (bit-identical, faster for them).
    """
    if y.size >= WIDE:
        return _dop_step_wide(model, ctx, t, y, f0, h, K, ynew, fnew, rtol, atol, ytmp, A, B, C, E3, E5)
    return _dop_step_narrow(model, ctx, t, y, f0, h, K, ynew, fnew, rtol, atol, ytmp, A, B, C, E3, E5)


@njit(cache=True)
def _dop_step_narrow(model, ctx, t, y, f0, h, K, ynew, fnew, rtol, atol, ytmp, A, B, C, E3, E5):
    """:func:`dop_step` with the component loop outside and every stage sum over the whole tableau row."""
    n = y.size
    for i in range(n):
        K[0, i] = f0[i]
    for s in range(1, N_STAGES):
        for i in range(n):
            acc = 0.0
            for j in range(s):
                acc += A[s, j] * K[j, i]
            ytmp[i] = y[i] + h * acc
        models.rhs(model, t + C[s] * h, ytmp, K[s], ctx)
    for i in range(n):
        acc = 0.0
        for j in range(N_STAGES):
            acc += B[j] * K[j, i]
        ynew[i] = y[i] + h * acc
    models.rhs(model, t + h, ynew, fnew, ctx)
    for i in range(n):
        K[N_STAGES, i] = fnew[i]
    e5 = 0.0
    e3 = 0.0
    for i in range(n):
        a5 = 0.0
        a3 = 0.0
        for j in range(N_STAGES + 1):
            a5 += E5[j] * K[j, i]
            a3 += E3[j] * K[j, i]
        sc = atol[i] + rtol * max(abs(y[i]), abs(ynew[i]))
        e5 += (a5 / sc) ** 2
        e3 += (a3 / sc) ** 2
    if e5 == 0.0 and e3 == 0.0:
        return 0.0
    denom = e5 + 0.01 * e3
    return abs(h) * e5 / np.sqrt(denom * n)


@njit(cache=True)
def _dop_step_wide(model, ctx, t, y, f0, h, K, ynew, fnew, rtol, atol, ytmp, A, B, C, E3, E5):
    """:func:`dop_step` for wide states (variational equations): the same sums, stage loop outside.

    Every component's sum runs over the stages in the same order as in :func:`_dop_step_narrow` and only the
    tableau's zero entries are left out (adding 0 * K to a sum that starts at +0.0 changes no bit of it
    while K is finite), so the result is bit-identical; the component loop innermost is contiguous in
    memory and the zeros (a third of the tableau) cost nothing.
    """
    n = y.size
    for i in range(n):
        K[0, i] = f0[i]
    for s in range(1, N_STAGES):
        for i in range(n):
            ytmp[i] = 0.0
        for j in range(s):
            a = A[s, j]
            if a != 0.0:
                for i in range(n):
                    ytmp[i] += a * K[j, i]
        for i in range(n):
            ytmp[i] = y[i] + h * ytmp[i]
        models.rhs(model, t + C[s] * h, ytmp, K[s], ctx)
    for i in range(n):
        ytmp[i] = 0.0
    for j in range(N_STAGES):
        b = B[j]
        if b != 0.0:
            for i in range(n):
                ytmp[i] += b * K[j, i]
    for i in range(n):
        ynew[i] = y[i] + h * ytmp[i]
    models.rhs(model, t + h, ynew, fnew, ctx)
    for i in range(n):
        K[N_STAGES, i] = fnew[i]
    a5 = np.zeros(n)
    a3 = np.zeros(n)
    for j in range(N_STAGES + 1):
        c5 = E5[j]
        c3 = E3[j]
        if c5 != 0.0:
            for i in range(n):
                a5[i] += c5 * K[j, i]
        if c3 != 0.0:
            for i in range(n):
                a3[i] += c3 * K[j, i]
    e5 = 0.0
    e3 = 0.0
    for i in range(n):
        sc = atol[i] + rtol * max(abs(y[i]), abs(ynew[i]))
        e5 += (a5[i] / sc) ** 2
        e3 += (a3[i] / sc) ** 2
    if e5 == 0.0 and e3 == 0.0:
        return 0.0
    denom = e5 + 0.01 * e3
    return abs(h) * e5 / np.sqrt(denom * n)


@njit(cache=True)
def initial_step(model, ctx, t0, y0, f0, direction, rtol, atol, hmax):
    """Hairer's starting step-size heuristic (order 8)."""
    n = y0.size
    d0 = 0.0
    d1 = 0.0
    for i in range(n):
        sc = atol[i] + rtol * abs(y0[i])
        d0 += (y0[i] / sc) ** 2
        d1 += (f0[i] / sc) ** 2
    d0 = np.sqrt(d0 / n)
    d1 = np.sqrt(d1 / n)
    if d0 < 1e-5 or d1 < 1e-5:
        h0 = 1e-6
    else:
        h0 = 0.01 * d0 / d1
    h0 = min(h0, hmax)
    y1 = y0 + direction * h0 * f0
    f1 = np.empty(n)
    models.rhs(model, t0 + direction * h0, y1, f1, ctx)
    d2 = 0.0
    for i in range(n):
        sc = atol[i] + rtol * abs(y0[i])
        d2 += ((f1[i] - f0[i]) / sc) ** 2
    d2 = np.sqrt(d2 / n) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / 8.0)
    return min(100.0 * h0, h1, hmax)


@njit(cache=True)
def _attempt(model, ctx, t, y, f, h, K, ynew, fnew, rtol, atol, ytmp, direction, t_end):
    """Take one accepted step (shrinking h as needed). Returns (h_used, h_next, status)."""
    while True:
        if direction * (t + h - t_end) > 0.0:
            h = t_end - t
        err = dop_step(model, ctx, t, y, f, h, K, ynew, fnew, rtol, atol, ytmp, _A, _B, _C, _E3, _E5)
        if not np.isfinite(err):
            # NaN/inf from the model (e.g. negative mass): shrinking the step cannot help
            return h, h, NONFINITE
        if err <= 1.0:
            if err == 0.0:
                fac = MAX_FACTOR
            else:
                fac = min(MAX_FACTOR, SAFETY * err ** (-1.0 / 8.0))
            return h, h * fac, OK
        fac = max(MIN_FACTOR, SAFETY * err ** (-1.0 / 8.0))
        h = h * fac
        if abs(h) < 1e-12 * max(1.0, abs(t)):
            return h, h, UNDERFLOW


@njit(cache=True)
def propagate(model, ctx, t0, y0, t1, rtol, atol, hmax, max_steps):
    """Integrate from t0 to t1. Returns (y1, n_steps, status)."""
    n = y0.size
    y = y0.copy()
    if t1 == t0:
        return y, 0, OK
    direction = 1.0 if t1 > t0 else -1.0
    f = np.empty(n)
    models.rhs(model, t0, y, f, ctx)
    h = direction * initial_step(model, ctx, t0, y, f, direction, rtol, atol, hmax)
    K = np.empty((N_STAGES + 1, n))
    ynew = np.empty(n)
    fnew = np.empty(n)
    ytmp = np.empty(n)
    t = t0
    steps = 0
    while direction * (t1 - t) > 0.0:
        if steps >= max_steps:
            return y, steps, MAX_STEPS
        hu, hn, st = _attempt(model, ctx, t, y, f, h, K, ynew, fnew, rtol, atol, ytmp, direction, t1)
        if st != OK:
            return y, steps, st
        t = t1 if direction * (t + hu - t1) >= 0.0 else t + hu
        y[:] = ynew
        f[:] = fnew
        h = direction * min(abs(hn), hmax)
        steps += 1
    return y, steps, OK


@njit(cache=True)
def propagate_grid(model, ctx, t0, y0, t_grid, rtol, atol, hmax, max_steps):
    """States at the monotone times ``t_grid`` (all on one side of t0).

    Returns (Y[m, n], n_steps, status). Grid points equal to t0 get y0.
    """
    n = y0.size
    m = t_grid.size
    Y = np.empty((m, n))
    Y[:, :] = np.nan
    if m == 0:
        return Y, 0, OK
    t1 = t_grid[m - 1]
    direction = 1.0 if t1 >= t0 else -1.0
    y = y0.copy()
    f = np.empty(n)
    models.rhs(model, t0, y, f, ctx)
    k = 0
    while k < m and t_grid[k] == t0:
        Y[k] = y0
        k += 1
    if k == m:
        return Y, 0, OK
    h = direction * initial_step(model, ctx, t0, y, f, direction, rtol, atol, hmax)
    K = np.empty((N_STAGES + 1, n))
    K2 = np.empty((N_STAGES + 1, n))
    ynew = np.empty(n)
    fnew = np.empty(n)
    ytmp = np.empty(n)
    ysub = np.empty(n)
    fsub = np.empty(n)
    t = t0
    steps = 0
    while k < m:
        if steps >= max_steps:
            return Y, steps, MAX_STEPS
        hu, hn, st = _attempt(model, ctx, t, y, f, h, K, ynew, fnew, rtol, atol, ytmp, direction, t1)
        if st != OK:
            return Y, steps, st
        tn = t + hu
        if direction * (tn - t1) >= 0.0:
            tn = t1
        while k < m and direction * (t_grid[k] - tn) < 0.0:
            dt = t_grid[k] - t
            dop_step(model, ctx, t, y, f, dt, K2, ysub, fsub, rtol, atol, ytmp, _A, _B, _C, _E3, _E5)
            Y[k] = ysub
            k += 1
        while k < m and t_grid[k] == tn:
            Y[k] = ynew
            k += 1
        t = tn
        y[:] = ynew
        f[:] = fnew
        h = direction * min(abs(hn), hmax)
        steps += 1
    return Y, steps, OK


@njit(cache=True)
def _locate(model, ctx, ev, t, y, f, h, g0, g1, K, ysub, fsub, rtol, atol, ytmp, t_tol):
    """Root of the event function inside the step [t, t+h] (Illinois method).

    The state at a trial time t+s is one DOP853 step of size s from (t, y).
    Returns the step fraction s (state left in ysub).
    """
    a = 0.0
    b = h
    ga = g0
    gb = g1
    side = 0
    s = b
    for _ in range(60):
        s = (a * gb - b * ga) / (gb - ga)
        dop_step(model, ctx, t, y, f, s, K, ysub, fsub, rtol, atol, ytmp, _A, _B, _C, _E3, _E5)
        gs = models.event(ev, t + s, ysub, ctx)
        if abs(b - a) < t_tol or gs == 0.0:
            break
        if gs * gb > 0.0:
            b = s
            gb = gs
            if side == -1:
                ga *= 0.5
            side = -1
        else:
            a = s
            ga = gs
            if side == 1:
                gb *= 0.5
            side = 1
        if abs(b - a) < t_tol:
            s = 0.5 * (a + b)
            dop_step(model, ctx, t, y, f, s, K, ysub, fsub, rtol, atol, ytmp, _A, _B, _C, _E3, _E5)
            break
    return s


@njit(cache=True)
def propagate_events(model, ctx, ev, t0, y0, t1, rtol, atol, hmax, max_steps,
                     direction_filter, max_events, terminal, t_tol):
    """Integrate t0 -> t1 and locate zeros of ``models.event(ev, t, y, ctx)``.

    direction_filter: +1 keeps only increasing crossings, -1 decreasing,
    0 both. Integration stops at the first event when ``terminal``.
    Returns (t_events[k], y_events[k, n], y_final, t_final, n_steps, status).
    """
    n = y0.size
    te = np.empty(max_events)
    ye = np.empty((max_events, n))
    ne = 0
    y = y0.copy()
    direction = 1.0 if t1 > t0 else -1.0
    f = np.empty(n)
    models.rhs(model, t0, y, f, ctx)
    if t1 == t0:
        return te[:0], ye[:0], y, t0, 0, OK
    h = direction * initial_step(model, ctx, t0, y, f, direction, rtol, atol, hmax)
    K = np.empty((N_STAGES + 1, n))
    K2 = np.empty((N_STAGES + 1, n))
    ynew = np.empty(n)
    fnew = np.empty(n)
    ytmp = np.empty(n)
    ysub = np.empty(n)
    fsub = np.empty(n)
    t = t0
    g = models.event(ev, t, y, ctx)
    steps = 0
    while direction * (t1 - t) > 0.0:
        if steps >= max_steps:
            return te[:ne], ye[:ne], y, t, steps, MAX_STEPS
        hu, hn, st = _attempt(model, ctx, t, y, f, h, K, ynew, fnew, rtol, atol, ytmp, direction, t1)
        if st != OK:
            return te[:ne], ye[:ne], y, t, steps, st
        tn = t + hu
        if direction * (tn - t1) >= 0.0:
            tn = t1
            hu = t1 - t
        gn = models.event(ev, tn, ynew, ctx)
        crossed = (g < 0.0 and gn >= 0.0) or (g > 0.0 and gn <= 0.0)
        if crossed:
            # sign of the crossing in the direction of integration time
            inc = (gn - g) * direction > 0.0
            keep = direction_filter == 0 or (direction_filter > 0 and inc) or (direction_filter < 0 and not inc)
            if keep and ne < max_events:
                s = _locate(model, ctx, ev, t, y, f, hu, g, gn, K2, ysub, fsub, rtol, atol, ytmp, t_tol)
                te[ne] = t + s
                ye[ne] = ysub
                ne += 1
                if terminal:
                    return te[:ne], ye[:ne], ysub.copy(), t + s, steps + 1, OK
        t = tn
        y[:] = ynew
        f[:] = fnew
        g = gn
        h = direction * min(abs(hn), hmax)
        steps += 1
    return te[:ne], ye[:ne], y, t, steps, OK


@njit(cache=True)
def propagate_fixed(model, ctx, t0, y0, t1, n_steps):
    """n_steps equal DOP853 steps from t0 to t1, no error control.

    The derivative of this discrete map with respect to y0 is exactly what
    the same steps give for the variational equations (explicit Runge-Kutta
    methods commute with linearisation), so finite differences of it test a
    variational right-hand side free of step-selection noise.
    """
    n = y0.size
    h = (t1 - t0) / n_steps
    y = y0.copy()
    f = np.empty(n)
    K = np.empty((N_STAGES + 1, n))
    ynew = np.empty(n)
    fnew = np.empty(n)
    ytmp = np.empty(n)
    ones = np.ones(n)
    models.rhs(model, t0, y, f, ctx)
    for k in range(n_steps):
        dop_step(model, ctx, t0 + k * h, y, f, h, K, ynew, fnew, 1.0, ones, ytmp, _A, _B, _C, _E3, _E5)
        y[:] = ynew
        f[:] = fnew
    return y
