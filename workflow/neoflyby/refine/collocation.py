"""Low-thrust flyby trajectories, step 2: direct collocation with CasADi + IPOPT (01 section 5).

Transcription: Hermite-Simpson (separated form; the package's one
transcription, :func:`neoflyby.transcription.hermite_simpson_solver`) on ``n_intervals``
intervals of the fixed flight [t_dep, t_dep + TOF] of the step-1 guess,
states [r, v, m] at the 2N+1 nodes and midpoints, controls at the nodes
and linear across each interval (the midpoint control is the mean of its
nodes - so the piecewise-linear profile that is flown afterwards is the
one the NLP integrated; free midpoint controls weight a bang-bang switch
by Simpson's 4/6 and flying them linearly missed by 1e4 km). The mesh
puts half the intervals on the guess's thrust arcs (widened by half their
length each side) and spreads the rest uniformly (:func:`mesh`). The
controls are the thrust components u = T / T_max (the study's choice) plus
a throttle slack Gamma with |u|^2 <= Gamma^2, 0 <= Gamma <= 1 and
m' = -(T_max / (Isp g0)) Gamma, the standard smooth form of |T| <= T_max
for a minimum-propellant problem (at the optimum Gamma = |u|). Objective:
maximise m(t_f); m(t_f) >= m_dry; r(t_f) = the step-1 encounter point (same
encounter epoch; the TOF is held as well, which the ephemeris model needs
for its fixed node epochs and which keeps the comparison with step 1
like-for-like). Controls are free over the whole flight - a superset of the
study's two-arc T1(t), T2(t) - so the optimiser may move, lengthen or split
the arcs; the step-1 profile is the warm start (states sampled by
propagation).

Non-dimensional units (the study's recommendation): the CR3BP's own; in the
ephemeris model length 1 au, time sqrt(au^3 / GM_sun), mass m0, thrust
T_max. Ephemeris dynamics in the NLP: heliocentric central body plus the
configured DE421 perturbers (direct and indirect terms) at the node
epochs, which are fixed; the 1PN solar term is omitted from the NLP (about
1e-8 of the solar acceleration) and recovered by the trim below. Exact
Hessian (IPOPT's default with CasADi's SX graphs), MUMPS.

Solver cache (the pykep lesson): the NLP structure depends only on the
model, N and the number of bodies, so one IPOPT instance per such key is
built per process and reused; everything candidate-specific enters as NLP
parameters or bounds.

Validation: the discrete solution's controls, linearly interpolated
between consecutive collocation points, are flown with the compiled
propagator (:func:`.low_thrust.fly`, exact for piecewise-linear thrust).
The miss of that propagation is the discretisation error
(``miss_before``). The trim then removes it: minimum-norm shifts of each
piece's thrust from the augmented STM, weighted by the piece's throttle
and restricted to rotations on pieces at the bound, so thrust and
propellant bounds hold; the trimmed profile is what is stored.
"""

from __future__ import annotations

import time as _time
from dataclasses import dataclass

import numpy as np

from ..constants import AU_KM, GM_SUN
from . import low_thrust as lt
from ..transcription import Sizes, hermite_simpson_solver
from ..dynamics import nbody_kernels as nk

@dataclass
class Result:
    ok: bool
    status: str
    iterations: int
    solve_s: float
    segments: lt.Segments | None
    bangbang_share: float
    times: np.ndarray | None = None     # model time of the N+1 nodes
    throttle: np.ndarray | None = None  # Gamma at the nodes
    mass_final_kg: float = np.nan       # NLP value


def _rhs_cr3bp(x, u, g, mu, acc, mdot):
    ca = _ca()
    X, Y, Z, vx, vy, vz, m = (x[i] for i in range(7))
    d1 = ((X + mu) ** 2 + Y ** 2 + Z ** 2) ** 1.5
    d2 = ((X - 1 + mu) ** 2 + Y ** 2 + Z ** 2) ** 1.5
    ax = 2 * vy + X - (1 - mu) * (X + mu) / d1 - mu * (X - 1 + mu) / d2 + acc * u[0] / m
    ay = -2 * vx + Y - (1 - mu) * Y / d1 - mu * Y / d2 + acc * u[1] / m
    az = -(1 - mu) * Z / d1 - mu * Z / d2 + acc * u[2] / m
    return ca.vertcat(vx, vy, vz, ax, ay, az, -mdot * g)


def _rhs_nbody(x, u, g, gm_c, gms, B, acc, mdot):
    ca = _ca()
    r = x[0:3]
    v = x[3:6]
    m = x[6]
    a = -gm_c * r / (ca.sumsqr(r) ** 1.5)
    for b in range(len(gms)):
        rb = B[3 * b:3 * b + 3]
        d = r - rb
        a = a - gms[b] * (d / (ca.sumsqr(d) ** 1.5) + rb / (ca.sumsqr(rb) ** 1.5))
    a = a + acc * u / m
    return ca.vertcat(v, a, -mdot * g)


def _solver(cr3bp: bool, n_int: int, nb: int, max_iter: int, tol: float):
    """The cached NLP of one structure (model, intervals, perturbing bodies): (solver, nc, n_defects).

    Parameters: acc, mdot, mu (or GM_c / GM_sun), spare, the interval lengths; in the ephemeris model also
    the bodies' GMs and their positions at every collocation point."""
    n_fix = 4 + n_int

    def rhs(x, u, g, j, prm):
        if cr3bp:
            return _rhs_cr3bp(x, u, g, prm[2], prm[0], prm[1])
        gms = [prm[n_fix + b] for b in range(nb)]
        off = n_fix + nb + 3 * nb * j
        return _rhs_nbody(x, u, g, prm[2], gms, prm[off:off + 3 * nb], prm[0], prm[1])

    nc = 2 * n_int + 1
    S, nc, n_def, _ = hermite_simpson_solver(
        (cr3bp, n_int, nb), "lt_collocation", Sizes(7, 3, n_int, n_fix + (0 if cr3bp else nb + 3 * nb * nc)), rhs,
        lambda k, prm: prm[4 + k], max_iter, tol, {"ipopt.hessian_approximation": "exact"})
    return S, nc, n_def


def _ca():
    import casadi

    return casadi


def _scales(pr: lt.Problem):
    """(length km or model, time s or model, velocity) scales and NLP acc/mdot factors."""
    c_acc = pr.ctx[6][1 if pr.cr3bp else 3]
    c_mdot = pr.ctx[6][2 if pr.cr3bp else 4]
    if pr.cr3bp:
        return 1.0, 1.0, c_acc * pr.thrust_n / pr.m0_kg, c_mdot * pr.thrust_n / pr.m0_kg
    TU = float(np.sqrt(AU_KM**3 / GM_SUN))
    return AU_KM, TU, c_acc * pr.thrust_n / pr.m0_kg * TU**2 / AU_KM, c_mdot * pr.thrust_n * TU / pr.m0_kg


def mesh(t0: float, tf: float, arcs, n_intervals: int, arc_share: float = 0.5, margin: float = 0.5):
    """Node times: ``arc_share`` of the intervals spread over the guess's thrust arcs (each widened by
    ``margin`` of its length on both sides), the rest uniform over the flight (inverse-CDF of a
    piecewise-constant density)."""
    T = tf - t0
    win = []
    for a, b in arcs:
        w = margin * (b - a)
        win.append((max(t0, a - w), min(tf, b + w)))
    total_w = sum(b - a for a, b in win)
    if total_w <= 0:
        return np.linspace(t0, tf, n_intervals + 1)
    brk = sorted(set([t0, tf] + [x for ab in win for x in ab]))
    dens = []
    for a, b in zip(brk[:-1], brk[1:]):
        m = 0.5 * (a + b)
        inside = any(wa <= m <= wb for wa, wb in win)
        dens.append((1 - arc_share) / T + (arc_share / total_w if inside else 0.0))
    cdf = np.concatenate([[0.0], np.cumsum([d * (b - a) for d, a, b in zip(dens, brk[:-1], brk[1:])])])
    cdf /= cdf[-1]
    return np.interp(np.linspace(0.0, 1.0, n_intervals + 1), cdf, np.array(brk))


def optimise(pr: lt.Problem, guess: lt.Segments, tf: float, P, n_intervals: int = 100, max_iter: int = 500,
             tol: float = 1e-9, arc_share: float = 0.5) -> Result:
    """Collocation refinement of a step-1 guess; returns :class:`Result` (segments in model units)."""
    nb = 0 if pr.cr3bp else int(pr.ctx[4].size)
    S, nc, n_dyn = _solver(pr.cr3bp, n_intervals, nb, max_iter, tol)
    Lk, TU, acc, mdot = _scales(pr)
    nodes = mesh(pr.t0, tf, guess.arcs(0.01, pr.thrust_n), n_intervals, arc_share)
    times = np.empty(nc)
    times[0::2] = nodes
    times[1::2] = 0.5 * (nodes[:-1] + nodes[1:])
    hs = np.diff(nodes) / TU
    Xg = lt.sample_states(pr, guess, times)
    Ug = lt.thrust_at(guess, nodes) / pr.thrust_n
    Gg = np.clip(np.linalg.norm(Ug, axis=1), 0.0, 1.0)
    Xs = Xg.copy()
    Xs[:, :3] /= Lk
    Xs[:, 3:6] *= TU / Lk
    Xs[:, 6] /= pr.m0_kg
    if pr.cr3bp:
        prm = np.concatenate([[acc, mdot, pr.ctx[6][0], 0.0], hs])
    else:
        Bpos = np.empty((nc, nb, 3))
        for j, t in enumerate(times):
            nk.perturber_positions(pr.ctx, float(t), Bpos[j])
        # gravitational parameters relative to GM_sun (the time unit's)
        prm = np.concatenate([[acc, mdot, pr.ctx[6][0] / GM_SUN, 0.0], hs, pr.ctx[5] / GM_SUN,
                              (Bpos / AU_KM).ravel()])
    # CasADi's vec() is column-major: X (7 x nc) -> Xs (nc x 7) row-major, likewise U and G
    x0 = np.concatenate([Xs.ravel(), Ug.ravel(), Gg])
    nn = n_intervals + 1
    iX = np.arange(7 * nc).reshape(nc, 7)
    iU = 7 * nc + np.arange(3 * nn).reshape(nn, 3)
    iG = 7 * nc + 3 * nn + np.arange(nn)
    lbx = np.full(x0.size, -np.inf)
    ubx = np.full(x0.size, np.inf)
    first = np.concatenate([pr.s0[:3] / Lk, pr.s0[3:6] * TU / Lk, [1.0]])
    lbx[iX[0]] = ubx[iX[0]] = first
    lbx[iX[-1, :3]] = ubx[iX[-1, :3]] = np.asarray(P) / Lk
    lbx[iX[:, 6]] = pr.m_dry_kg / pr.m0_kg
    ubx[iX[:, 6]] = 1.0
    lbx[iU] = -1.0
    ubx[iU] = 1.0
    lbx[iG] = 0.0
    ubx[iG] = 1.0
    lbg = np.concatenate([np.zeros(n_dyn), np.full(nn, -np.inf)])
    ubg = np.zeros(n_dyn + nn)
    t_start = _time.perf_counter()
    sol = S(x0=x0, p=prm, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
    solve_s = _time.perf_counter() - t_start
    st = S.stats()
    status = str(st.get("return_status", "unknown"))
    ok = bool(st.get("success", False)) or status in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
    w = np.asarray(sol["x"]).ravel()
    T = w[iU] * pr.thrust_n
    G = w[iG]
    seg = lt.Segments(nodes[:-1].copy(), nodes[1:].copy(), T[:-1].copy(), T[1:].copy())
    bang = float(np.mean((G <= 0.01) | (G >= 0.99)))
    return Result(ok, status, int(st.get("iter_count", -1)), solve_s, seg, bang, nodes, G,
                  float(w[iX[-1, 6]] * pr.m0_kg))


@dataclass
class Trim:
    ok: bool
    segments: lt.Segments
    miss_before: float
    miss_after: float
    iterations: int


def validate_and_trim(pr: lt.Problem, seg: lt.Segments, tf: float, P, tol: float, max_iter: int = 12) -> Trim:
    """Fly the interpolated controls; null the miss by bounded minimum-norm thrust shifts per piece."""
    T0, T1 = seg.T0.copy(), seg.T1.copy()
    tmax = pr.thrust_n
    miss0 = np.nan
    miss = np.inf
    for it in range(max_iter + 1):
        cur = lt.Segments(seg.t0, seg.t1, T0, T1)
        y, G = lt.fly(pr, cur, tf, stm=True)
        F = y[:3] - np.asarray(P)
        miss = float(np.linalg.norm(F))
        if it == 0:
            miss0 = miss
        if miss < tol and y[6] >= pr.m_dry_kg:
            return Trim(True, cur, miss0, miss, it)
        if it == max_iter:
            break
        mean = 0.5 * (T0 + T1)
        thr = 0.5 * (np.linalg.norm(T0, axis=1) + np.linalg.norm(T1, axis=1)) / tmax
        Gp = G.copy()
        sat = np.maximum(np.linalg.norm(T0, axis=1), np.linalg.norm(T1, axis=1)) > 0.98 * tmax
        for k in np.nonzero(sat)[0]:
            e = mean[k] / max(np.linalg.norm(mean[k]), 1e-300)
            Pk = np.eye(3) - np.outer(e, e)
            Gp[k] = G[k] @ Pk
        wgt = np.maximum(thr, 1e-3) ** 2
        # minimum weighted-norm solution of sum_k Gp_k d_k = -F
        A = np.einsum("k,kij,klj->il", wgt, Gp, Gp)
        lam = np.linalg.solve(A, -F)
        d = wgt[:, None] * np.einsum("kji,j->ki", Gp, lam)
        for k in np.nonzero(sat)[0]:
            e = mean[k] / max(np.linalg.norm(mean[k]), 1e-300)
            d[k] -= e * (d[k] @ e)
        T0 = T0 + d
        T1 = T1 + d
        for arr in (T0, T1):
            nrm = np.linalg.norm(arr, axis=1)
            over = nrm > tmax
            arr[over] *= (tmax / nrm[over])[:, None]
    return Trim(False, lt.Segments(seg.t0, seg.t1, T0, T1), miss0, miss, max_iter)
