"""STM differential correctors for one- and two-impulse flybys (01 section 4.1, Eqs. 4-6).

Unknowns corrected here (the genetic algorithm of :mod:`.impulsive` fixes the
rest): the directions of the impulses as elevation/azimuth pairs
(eps, theta) in the propagation frame, and the time of flight. Impulse
magnitudes and the time of the second impulse are held fixed.

Impulse vector: dv = |dv| (cos eps cos theta, cos eps sin theta, sin eps).

Residual: F = r_sc(TOF) - P (3 equations), with 5 unknowns (two impulses)
or 3 (one impulse); the minimum-norm Newton step dz = -J^T (J J^T)^-1 F with
J = [Phi_rv(TOF,0) d dv1/d(eps1,theta1), Phi_rv(TOF,t2) d dv2/d(eps2,theta2),
v_sc(TOF)] (Eq. 4 with the chain rule of Eq. 5).

CR3BP (departure epoch free): P is a point of the asteroid's track in the
synodic frame. For the first ``reselect_iters`` iterations it is
re-selected as the asteroid point closest to the whole current spacecraft
trajectory (01: "selected as the point on the trajectory of the asteroid
closest to trajectory of the CubeSat in the previous iteration") and the
TOF is reset to the spacecraft time at that closest approach; afterwards P
is held so that Newton converges quadratically. The encounter time is the
asteroid epoch of P.

Ephemeris model (departure epoch fixed): P = r_ast(t_dep + TOF), so the
TOF column of J becomes v_sc - v_ast. The fixed-epoch analogue of the
target re-selection (01 section 4.1: "the same procedure as in the CR3BP,
but with the additional constraint in the departure epoch"): for the first
``reselect_iters`` iterations the TOF is reset to the time of the closest
*simultaneous* approach |r_sc(t) - r_ast(t)| over the part of
[t_dep, t_dep + TOF_max] that the asteroid track covers (after t_dv2 for two
impulses). Without it the corrector starts from TOF = TOF_max, i.e. from
the asteroid's position up to 150 - TOF_CR3BP days away from the encounter
(or past the end of the +-120-day track), and a Newton iteration cannot
slide that far: on the 2019 catalogue this lost every CR3BP solution with a
TOF below 100 days (see ``neoflyby.diagnostics.ephemeris_survival``).
With ``reselect_iters = 0`` the old start (TOF = TOF_max) is kept.

All in the units of the model: non-dimensional synodic for the CR3BP, km,
km/s, s for the n-body model. The asteroid track is given as samples
(time, position, velocity) in the same frame and units, interpolated by
cubic Hermite.
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np
from numba import njit

from ..dynamics import dop853, models
from ..interpolation import hermite


# Structured arguments of the compiled entry points (numba takes and builds named tuples); model units.
# Dynamics: right-hand side id and context, departure time t0 and state s0 (before dv1), integrator tolerances.
Dynamics = namedtuple("Dynamics", ["model", "ctx", "t0", "s0", "rtol", "atol"])
# Track: asteroid samples (t, X, V per track-time unit) and the map from model time to track time,
# t_track = t_dep_fixed + (t - t0) * time_scale (fixed-epoch model; the CR3BP's encounter is free).
Track = namedtuple("Track", ["t", "X", "V", "t_dep_fixed", "time_scale"])
# Guess: impulse magnitudes (held), directions (corrected), time of dv2 (absolute, held), TOF (corrected).
Guess = namedtuple("Guess", ["mag1", "e1", "th1", "two", "t2", "mag2", "e2", "th2", "tof"])
# Limits of the correction: free encounter epoch, TOF limit, iterations, re-selection iterations, miss
# tolerance (model length), spacecraft samples of the closest-approach scans.
Limits = namedtuple("Limits", ["free_epoch", "tof_max", "max_iter", "reselect_iters", "tol", "n_sc"])
# Result of :func:`correct`: converged directions and TOF, encounter (track time), miss, iterations used.
Correction = namedtuple("Correction", ["ok", "e1", "th1", "e2", "th2", "tof", "t_enc", "miss", "iterations"])


@njit(cache=True)
def dv_vector(mag, eps, th):
    ce = np.cos(eps)
    return np.array([mag * ce * np.cos(th), mag * ce * np.sin(th), mag * np.sin(eps)])


@njit(cache=True)
def dv_partials(mag, eps, th):
    ce, se, ct, st = np.cos(eps), np.sin(eps), np.cos(th), np.sin(th)
    de = np.array([-mag * se * ct, -mag * se * st, mag * ce])
    dt = np.array([-mag * ce * st, mag * ce * ct, 0.0])
    return de, dt


@njit(cache=True)
def angles_of(v):
    n = np.sqrt(v[0] ** 2 + v[1] ** 2 + v[2] ** 2)
    return np.arcsin(v[2] / n), np.arctan2(v[1], v[0])


def stm_to_end(D, dv1, times, t_end):
    """Phi(t_end, t_k) (6 x 6) for each of the sorted ``times`` t0 < t_k < t_end along the one-impulse flight
    from ``D`` (:data:`Dynamics`) with ``dv1`` at t0, and Phi(t_end, t0): one pass, the STM restarted at
    every sample and the pieces multiplied from the end (model units). Returns ((n, 6, 6), (6, 6))."""
    model, ctx, t0, s0, rtol, atol = D.model, D.ctx, D.t0, D.s0, D.rtol, D.atol
    mstm = models.CR3BP_STM if model == models.CR3BP else models.NBODY_STM
    hmax = abs(t_end - t0)
    y = np.zeros(42)
    y[:6] = s0
    y[3:6] += dv1
    pieces = []
    t = t0
    for tk in list(times) + [t_end]:
        for i in range(6):
            y[6 + i * 6 + i] = 1.0
        yb, _, _ = dop853.propagate(mstm, ctx, t, y, tk, rtol, atol, hmax, 5_000_000)
        pieces.append(yb[6:].copy().reshape(6, 6))
        y = np.zeros(42)
        y[:6] = yb[:6]
        t = tk
    out = np.empty((len(pieces) - 1, 6, 6))
    acc = np.eye(6)
    for k in range(len(pieces) - 2, -1, -1):
        acc = acc @ pieces[k + 1]
        out[k] = acc
    return out, acc @ pieces[0]


@njit(cache=True)
def fly(D, dv1, t2, dv2, two, t_end, want_stm):
    """Propagate from ``D`` (:data:`Dynamics`): dv1 at t0, dv2 at t2 (if two and t0 < t2 < t_end), to t_end.

    Returns (state at t_end, Phi(t_end, t0), Phi(t_end, t2), state just before t2, status).
    """
    model, ctx, t0, s0, rtol, atol = D.model, D.ctx, D.t0, D.s0, D.rtol, D.atol
    n = 42 if want_stm else 6
    mstm = models.CR3BP_STM if model == models.CR3BP else models.NBODY_STM
    mod = mstm if want_stm else model
    y = np.zeros(n)
    y[:6] = s0
    y[3:6] += dv1
    if want_stm:
        for i in range(6):
            y[6 + i * 6 + i] = 1.0
    PhiA = np.eye(6)
    PhiB = np.eye(6)
    pre = np.zeros(6)
    hmax = abs(t_end - t0)
    status = 0
    if two and (t2 - t0) * (t_end - t2) > 0.0:
        ya, _, st = dop853.propagate(mod, ctx, t0, y, t2, rtol, atol, hmax, 5_000_000)
        status = max(status, st)
        pre[:] = ya[:6]
        if want_stm:
            PhiA = ya[6:].copy().reshape(6, 6)
        y = np.zeros(n)
        y[:6] = ya[:6]
        y[3:6] += dv2
        if want_stm:
            for i in range(6):
                y[6 + i * 6 + i] = 1.0
        yb, _, st = dop853.propagate(mod, ctx, t2, y, t_end, rtol, atol, hmax, 5_000_000)
        status = max(status, st)
        if want_stm:
            PhiB = yb[6:].copy().reshape(6, 6)
        return yb[:6].copy(), PhiB @ PhiA, PhiB, pre, status
    yb, _, st = dop853.propagate(mod, ctx, t0, y, t_end, rtol, atol, hmax, 5_000_000)
    if want_stm:
        PhiB = yb[6:].copy().reshape(6, 6)
    return yb[:6].copy(), PhiB, np.eye(6), pre, st


@njit(cache=True)
def nearest_pair(Y, X, block=32):
    """Indices (i, j) of the smallest |Y[i, :3] - X[j, :3]|^2 and that squared distance; the first such pair in
    row-major (i, j) order, exactly as the plain double loop finds it.

    The rows of ``X`` (an asteroid track, consecutive samples close together) are cut into blocks of
    ``block`` with their axis-aligned boxes; a block whose box is farther from Y[i] than the best pair so far
    cannot hold a strictly closer pair and is skipped (the box distance is a floating-point lower bound of
    every sample's: |y - x| >= |y - bound| per axis under monotone rounding). Same result, a fraction of the
    distance evaluations: the spacecraft samples lie close together next to a track that is mostly far away.
    """
    m = X.shape[0]
    nb = (m + block - 1) // block
    lo = np.empty((nb, 3))
    hi = np.empty((nb, 3))
    for b in range(nb):
        for c in range(3):
            lo[b, c] = np.inf
            hi[b, c] = -np.inf
        for j in range(b * block, min(m, (b + 1) * block)):
            for c in range(3):
                x = X[j, c]
                if x < lo[b, c]:
                    lo[b, c] = x
                if x > hi[b, c]:
                    hi[b, c] = x
    best = np.inf
    bi = 0
    bj = 0
    for i in range(Y.shape[0]):
        y0, y1, y2 = Y[i, 0], Y[i, 1], Y[i, 2]
        for b in range(nb):
            g = 0.0
            for c in range(3):
                y = Y[i, c]
                if y < lo[b, c]:
                    g += (y - lo[b, c]) ** 2
                elif y > hi[b, c]:
                    g += (y - hi[b, c]) ** 2
            if g > best:
                continue
            for j in range(b * block, min(m, (b + 1) * block)):
                d = (y0 - X[j, 0]) ** 2 + (y1 - X[j, 1]) ** 2 + (y2 - X[j, 2]) ** 2
                if d < best:
                    best = d
                    bi = i
                    bj = j
    return bi, bj, best


@njit(cache=True)
def closest_on_track(D, dv1, t2, dv2, two, t_max, n_sc, T):
    """Closest (spacecraft time, asteroid time) between the trajectory over [t0, t_max] and the asteroid track
    ``T`` (:data:`Track`); ``D``: :data:`Dynamics`."""
    model, ctx, t0, s0, rtol, atol = D.model, D.ctx, D.t0, D.s0, D.rtol, D.atol
    ast_t, ast_X, ast_V = T.t, T.X, T.V
    grid = np.linspace(t0, t_max, n_sc)
    y = np.zeros(6)
    y[:] = s0
    y[3:6] += dv1
    if two and t0 < t2 < t_max:
        k2 = 0
        while k2 < n_sc and grid[k2] < t2:
            k2 += 1
        Ya, _, _ = dop853.propagate_grid(model, ctx, t0, y, grid[:k2].copy(), rtol, atol, abs(t_max - t0), 5_000_000)
        ya, _, _ = dop853.propagate(model, ctx, t0, y, t2, rtol, atol, abs(t_max - t0), 5_000_000)
        ya[3:6] += dv2
        Yb, _, _ = dop853.propagate_grid(model, ctx, t2, ya, grid[k2:].copy(), rtol, atol, abs(t_max - t0), 5_000_000)
        Y = np.empty((n_sc, 6))
        Y[:k2] = Ya
        Y[k2:] = Yb
    else:
        Y, _, _ = dop853.propagate_grid(model, ctx, t0, y, grid, rtol, atol, abs(t_max - t0), 5_000_000)
    # coarse: the closest (spacecraft sample, asteroid sample) pair
    bi, bj, _ = nearest_pair(Y, ast_X)
    return refine_closest(Y, grid, n_sc, bi, bj, ast_t, ast_X, ast_V)


@njit(cache=True)
def refine_closest(Y, grid, n, bi, bj, ast_t, ast_X, ast_V):
    """(spacecraft time, asteroid time, distance) of the closest approach near the closest sample pair
    (spacecraft sample ``bi`` of the first ``n`` rows of ``Y`` at times ``grid``, asteroid sample ``bj`` of the
    track ``ast_t``, ``ast_X``, ``ast_V``): the spacecraft chord around ``bi`` against the asteroid re-sampled
    densely (Hermite) around ``bj``, 33 x 33 points."""
    # local refinement: spacecraft position linear in its samples is too coarse, so re-sample
    # the asteroid densely around bj against the spacecraft chord around bi
    ja = max(bj - 1, 0)
    jb = min(bj + 1, ast_t.size - 1)
    ia = max(bi - 1, 0)
    ib = min(bi + 1, n - 1)
    best = np.inf
    tsc = grid[bi]
    tast = ast_t[bj]
    for a in range(33):
        ta = ast_t[ja] + (ast_t[jb] - ast_t[ja]) * a / 32.0
        p, _ = hermite(ast_t, ast_X, ast_V, ta)
        for b in range(33):
            f = b / 32.0
            if ib == ia:
                q = Y[bi, :3]
            else:
                pos = ia + (ib - ia) * f
                k = int(pos)
                if k >= ib:
                    k = ib - 1
                w = pos - k
                q = (1 - w) * Y[k, :3] + w * Y[k + 1, :3]
            d = (q[0] - p[0]) ** 2 + (q[1] - p[1]) ** 2 + (q[2] - p[2]) ** 2
            if d < best:
                best = d
                tast = ta
                tsc = grid[ia] + (grid[ib] - grid[ia]) * f
    return tsc, tast, np.sqrt(best)


@njit(cache=True)
def grid_flight(D, dv1, t_max, n_sc):
    """States (n_sc, 6) of the one-impulse trajectory (``dv1`` added to the departure velocity at t0) at the
    ``n_sc`` times ``np.linspace(t0, t_max, n_sc)`` (model units; ``D``: :data:`Dynamics`). The flight of
    :func:`closest_on_track_caps`; it depends on the departure, the impulse and the samples only, not on the
    asteroid, so the search keeps it per departure point (``search.grid_flights``)."""
    model, ctx, t0, s0, rtol, atol = D.model, D.ctx, D.t0, D.s0, D.rtol, D.atol
    grid = np.linspace(t0, t_max, n_sc)
    y = np.zeros(6)
    y[:] = s0
    y[3:6] += dv1
    Y, _, _ = dop853.propagate_grid(model, ctx, t0, y, grid, rtol, atol, abs(t_max - t0), 5_000_000)
    return Y


@njit(cache=True)
def closest_on_flight_caps(Y, t0, t_caps, T):
    """The closest approach of a flown trajectory ``Y`` (:func:`grid_flight` from ``t0`` to ``t_caps[-1]``, its
    rows at ``np.linspace(t0, t_caps[-1], len(Y))``) to the asteroid track ``T`` within each end time
    ``t_caps[k]`` (ascending, model time): the closest sample pair among the samples up to the cap, refined
    as :func:`closest_on_track` refines it. Returns arrays (spacecraft time, asteroid time, distance), one
    entry per cap."""
    ast_t, ast_X, ast_V = T.t, T.X, T.V
    n_sc = Y.shape[0]
    t_max = t_caps[-1]
    grid = np.linspace(t0, t_max, n_sc)
    nc = t_caps.size
    tsc = np.empty(nc)
    tast = np.empty(nc)
    dist = np.empty(nc)
    for k in range(nc):
        n = 0
        while n < n_sc and grid[n] <= t_caps[k] + 1e-12 * (t_max - t0):
            n += 1
        n = max(n, 2)
        bi, bj, _ = nearest_pair(Y[:n], ast_X)
        tsc[k], tast[k], dist[k] = refine_closest(Y, grid, n, bi, bj, ast_t, ast_X, ast_V)
    return tsc, tast, dist


@njit(cache=True)
def closest_on_track_caps(D, dv1, t_caps, n_sc, T):
    """:func:`closest_on_track` of a one-impulse trajectory (``dv1`` at t0) for several end times at once:
    the trajectory is flown once to ``t_caps[-1]`` on ``n_sc`` samples (:func:`grid_flight`), and for each
    ``t_caps[k]`` (ascending, model time) the closest pair is searched among the samples up to it and refined
    as :func:`closest_on_track` refines it (:func:`closest_on_flight_caps`). The capped trajectories are
    prefixes of the longest, so one flight serves every cap; the samples of a shorter cap are the longest
    one's (spacing (t_caps[-1] - t0) / (n_sc - 1)), not a fresh ``n_sc`` over the cap. Returns arrays
    (spacecraft time, asteroid time, distance), one entry per cap."""
    Y = grid_flight(D, dv1, t_caps[-1], n_sc)
    return closest_on_flight_caps(Y, D.t0, t_caps, T)


@njit(cache=True)
def closest_simultaneous(D, dv1, t2, dv2, two, t_lo, t_hi, n_sc, T):
    """Spacecraft time in [t_lo, t_hi] of the smallest |r_sc(t) - r_ast(t)| (same epoch), and that distance.

    The trajectory (dv1 at t0, dv2 at t2 if ``two``) is sampled on ``n_sc``
    points; the minimum sample is refined by the vertex of a parabola
    through it and its neighbours in d^2 (the corrector's Newton step
    removes what is left). Asteroid time = t_dep_fixed + (t - t0) * time_scale (``T``: :data:`Track`).
    """
    model, ctx, t0, s0, rtol, atol = D.model, D.ctx, D.t0, D.s0, D.rtol, D.atol
    ast_t, ast_X, ast_V, t_dep_fixed, time_scale = T.t, T.X, T.V, T.t_dep_fixed, T.time_scale
    grid = np.linspace(t_lo, t_hi, n_sc)
    y = np.zeros(6)
    y[:] = s0
    y[3:6] += dv1
    hmax = abs(t_hi - t0) + 1e-300
    if two and t0 < t2 <= t_lo:
        ya, _, _ = dop853.propagate(model, ctx, t0, y, t2, rtol, atol, hmax, 5_000_000)
        ya[3:6] += dv2
        Y, _, _ = dop853.propagate_grid(model, ctx, t2, ya, grid, rtol, atol, hmax, 5_000_000)
    else:
        Y, _, _ = dop853.propagate_grid(model, ctx, t0, y, grid, rtol, atol, hmax, 5_000_000)
    d2 = np.empty(n_sc)
    for i in range(n_sc):
        p, _ = hermite(ast_t, ast_X, ast_V, t_dep_fixed + (grid[i] - t0) * time_scale)
        d2[i] = (Y[i, 0] - p[0]) ** 2 + (Y[i, 1] - p[1]) ** 2 + (Y[i, 2] - p[2]) ** 2
        if not np.isfinite(d2[i]):
            d2[i] = np.inf
    k = int(np.argmin(d2))
    t_best = grid[k]
    if 0 < k < n_sc - 1 and np.isfinite(d2[k - 1]) and np.isfinite(d2[k + 1]):
        den = d2[k - 1] - 2.0 * d2[k] + d2[k + 1]
        if den > 0.0:
            h = grid[1] - grid[0]
            t_best = grid[k] + 0.5 * h * (d2[k - 1] - d2[k + 1]) / den
    return t_best, np.sqrt(d2[k])


@njit(cache=True)
def correct(D, T, G, L):
    """Differential correction from the guess ``G`` (:data:`Guess`) of the flight ``D`` (:data:`Dynamics`) to
    the track ``T`` (:data:`Track`) within the limits ``L`` (:data:`Limits`); see the module docstring.

    T.time_scale converts the model's time to the asteroid track's time
    (CR3BP: days per non-dimensional unit; n-body: 1). With ``L.free_epoch``
    the encounter point is re-selected; otherwise the asteroid time is
    t_dep_fixed + tof * time_scale.
    Returns a :data:`Correction`.
    """
    t0 = D.t0
    ast_t, ast_X, ast_V, t_dep_fixed, time_scale = T.t, T.X, T.V, T.t_dep_fixed, T.time_scale
    mag1, e1, th1, two, t2, mag2, e2, th2, tof = G.mag1, G.e1, G.th1, G.two, G.t2, G.mag2, G.e2, G.th2, G.tof
    free_epoch, tof_max, max_iter, reselect_iters, tol, n_sc = (L.free_epoch, L.tof_max, L.max_iter,
                                                                L.reselect_iters, L.tol, L.n_sc)
    nu = 5 if two else 3
    t_enc = 0.0
    P = np.zeros(3)
    Va = np.zeros(3)
    miss = np.inf
    for it in range(max_iter):
        dv1 = dv_vector(mag1, e1, th1)
        dv2 = dv_vector(mag2, e2, th2) if two else np.zeros(3)
        if free_epoch and it < reselect_iters:
            tsc, tast, dmin = closest_on_track(D, dv1, t2, dv2, two, t0 + tof_max, n_sc, T)
            tof = tsc - t0
            t_enc = tast
            P, Va = hermite(ast_t, ast_X, ast_V, t_enc)
        elif it < reselect_iters:
            # fixed epoch: TOF from the closest simultaneous approach inside the track and the TOF limit
            t_lo = t0 + max(0.0, (ast_t[0] - t_dep_fixed) / time_scale)
            if two and t2 > t_lo:
                t_lo = t2
            t_hi = t0 + min(tof_max, (ast_t[ast_t.size - 1] - t_dep_fixed) / time_scale)
            if t_hi > t_lo:
                tsc, _ = closest_simultaneous(D, dv1, t2, dv2, two, t_lo, t_hi, n_sc, T)
                tof = tsc - t0
        if tof <= 0.0 or tof > tof_max * 1.0000001 or (two and tof <= t2 - t0):
            return Correction(False, e1, th1, e2, th2, tof, t_enc, miss, it)
        if not free_epoch:
            t_enc = t_dep_fixed + tof * time_scale
            if t_enc < ast_t[0] or t_enc > ast_t[ast_t.size - 1]:
                return Correction(False, e1, th1, e2, th2, tof, t_enc, miss, it)
            P, Va = hermite(ast_t, ast_X, ast_V, t_enc)
        sf, Phi0, Phi2, pre, st = fly(D, dv1, t2, dv2, two, t0 + tof, True)
        if st != 0:
            return Correction(False, e1, th1, e2, th2, tof, t_enc, miss, it)
        F = sf[:3] - P
        miss = np.sqrt(F[0] ** 2 + F[1] ** 2 + F[2] ** 2)
        if not np.isfinite(miss):
            return Correction(False, e1, th1, e2, th2, tof, t_enc, miss, it)
        if miss < tol and (not free_epoch or it >= reselect_iters):
            return Correction(True, e1, th1, e2, th2, tof, t_enc, miss, it)
        J = np.zeros((3, nu))
        d1e, d1t = dv_partials(mag1, e1, th1)
        Jr1 = Phi0[:3, 3:6]
        J[:, 0] = Jr1 @ d1e
        J[:, 1] = Jr1 @ d1t
        col = 2
        if two:
            d2e, d2t = dv_partials(mag2, e2, th2)
            Jr2 = Phi2[:3, 3:6]
            J[:, 2] = Jr2 @ d2e
            J[:, 3] = Jr2 @ d2t
            col = 4
        for c in range(3):
            J[c, col] = sf[3 + c] - (0.0 if free_epoch else Va[c] * time_scale)
        # minimum-norm step by SVD (rank-deficient geometry fails cleanly instead of raising)
        U, S, Vt = np.linalg.svd(J, full_matrices=False)
        if not np.all(np.isfinite(S)) or S[0] <= 0.0 or S[S.size - 1] < 1e-12 * S[0]:
            return Correction(False, e1, th1, e2, th2, tof, t_enc, miss, it)
        dz = -(Vt.T @ ((U.T @ F) / S))
        # damp large steps (angles in rad, tof in model units)
        big = np.max(np.abs(dz[: col]))
        if big > 0.3:
            dz *= 0.3 / big
        e1 += dz[0]
        th1 += dz[1]
        if two:
            e2 += dz[2]
            th2 += dz[3]
        tof += dz[col]
    return Correction(False, e1, th1, e2, th2, tof, t_enc, miss, max_iter)
