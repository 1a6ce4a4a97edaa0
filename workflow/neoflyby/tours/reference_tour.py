"""Low-thrust optimisation of one tour, Earth departure included (study 03 §3, Fig. 3).

Problem: a spacecraft of ``mass_kg`` leaves the Earth with C3 = 0 (the
Earth's heliocentric state at t_L) and reaches the tour's initial orbit
(its state at the start date t0 and initial mean anomaly M0: position and
velocity) after ``transfer_days``, then passes through every flyby point
(the asteroid's node, at its node-passage time; velocity free) of the
sequence. Thrust at most T_1au (1 au / r)^2 (RIT-uX class, 3 mN at 1 au),
Isp 3000 s; the motion is planar in the ecliptic (the tour is designed at the
asteroids' nodes in the ecliptic and the Earth's ecliptic latitude is
below 1e-4 au; its z is dropped), two-body about the Sun. Objective:
maximum final mass, i.e. minimum propellant; the optimiser decides the
thrust and coast arcs.

Transcription: Hermite-Simpson (separated), one interval per about
``interval_days`` in each phase between consecutive fixed events, controls u = T / T_max(r) at
nodes (linear across intervals), throttle slack Gamma with |u|^2 <=
Gamma^2 <= 1 and m' = -T_max(r) Gamma / (Isp g0), CasADi + IPOPT (MUMPS),
non-dimensional units (au, sqrt(au^3/GM_sun), m0). The NLP is cached per
(intervals per phase, iteration limit, tolerance), as the refinement
stage's collocation is. Mesh: a zero-thrust Kepler arc re-flown from
3.3-day intervals misses by about 40 km after 500 days (39 km in the
test), and the error falls as the fourth power of the interval. Warm start: Lambert arcs between consecutive
events (the revolution count closest to the incoming velocity), sampled on
their Kepler orbits.

Validation: the controls, linearly interpolated, are flown with an
independent integrator (scipy DOP853 at rtol 1e-12), each phase from the
NLP's state at its first event (the per-leg error a re-targeting TCM sees,
used for acceptance), and once from the Earth to the end (cumulative);
the position misses at the initial-orbit junction and at every flyby are
reported (km). Thrust arcs: intervals with throttle above ``arc_throttle``.

Frame heliocentric ecliptic J2000 (planar), km, km/s, kg; TDB Julian days.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from .. import elements
from ..constants import AU_KM, DAY_S, GM_SUN
from .search import cheapest, lambert_options

G0 = 9.80665
_SOLVERS: dict = {}


@dataclass
class Result:
    t_jd: np.ndarray        # (n,) node times
    state: np.ndarray       # (n, 5) x, y km; vx, vy km/s; m kg
    u: np.ndarray           # (n, 2) thrust / T_max(r)
    throttle: np.ndarray    # (n,)
    phase: np.ndarray       # (n,) phase index of each node (0 = Earth -> IO)
    status: str
    iterations: int
    dv_kms: float
    propellant_kg: float
    misses_km: np.ndarray   # validation misses at the phase ends, each phase flown from its NLP start state
    misses_cum_km: np.ndarray  # the same flown once from the Earth


def _solver(n_ints: tuple, max_iter: int, tol: float):
    key = (n_ints, max_iter, tol)
    if key in _SOLVERS:
        return _SOLVERS[key]
    import casadi as ca

    n_phase = len(n_ints)
    N = int(sum(n_ints))
    phase_of = np.repeat(np.arange(n_phase), n_ints)
    nc = 2 * N + 1
    X = ca.SX.sym("X", 5, nc)
    U = ca.SX.sym("U", 2, N + 1)
    Gm = ca.SX.sym("G", 1, N + 1)
    P = ca.SX.sym("p", 2 + n_phase)     # [thrust accel at 1 au / m0 (nd), mdot coefficient (nd), phase interval h]

    def f(x, u, g):
        r2 = x[0] ** 2 + x[1] ** 2
        r = ca.sqrt(r2)
        scale = 1.0 / r2            # (1 au / r)^2 in au units
        ax = -x[0] / (r2 * r) + P[0] * scale * u[0] / x[4]
        ay = -x[1] / (r2 * r) + P[0] * scale * u[1] / x[4]
        return ca.vertcat(x[2], x[3], ax, ay, -P[1] * scale * g)

    def ctrl(j):
        if j % 2 == 0:
            return U[:, j // 2], Gm[0, j // 2]
        return 0.5 * (U[:, j // 2] + U[:, j // 2 + 1]), 0.5 * (Gm[0, j // 2] + Gm[0, j // 2 + 1])

    F = [f(X[:, j], *ctrl(j)) for j in range(nc)]
    g = []
    for k in range(N):
        h = P[2 + int(phase_of[k])]
        a, c, b = 2 * k, 2 * k + 1, 2 * k + 2
        g.append(X[:, c] - (0.5 * (X[:, a] + X[:, b]) + h / 8 * (F[a] - F[b])))
        g.append(X[:, b] - X[:, a] - h / 6 * (F[a] + 4 * F[c] + F[b]))
    path = [ca.sumsqr(U[:, j]) - Gm[0, j] ** 2 for j in range(N + 1)]
    w = ca.vertcat(ca.vec(X), ca.vec(U), ca.vec(Gm))
    nlp = {"x": w, "p": P, "f": -X[4, nc - 1], "g": ca.vertcat(*g, *path)}
    opts = {"ipopt.print_level": 0, "print_time": 0, "ipopt.sb": "yes", "ipopt.max_iter": int(max_iter),
            "ipopt.tol": float(tol), "ipopt.mu_strategy": "adaptive"}
    out = (ca.nlpsol("tour_collocation", "ipopt", nlp, opts), nc, 10 * N, N + 1)
    _SOLVERS[key] = out
    return out


def _kepler_samples(r1, v1, t_s: np.ndarray) -> np.ndarray:
    """Two-body states (len(t), 6) from (r1, v1) at t = 0 (km, km/s, s)."""
    el = elements.cartesian_to_kepler(np.concatenate([r1, v1]), GM_SUN)
    a = el["a_km"][0]
    n_deg_s = np.rad2deg(np.sqrt(GM_SUN / a**3))
    return elements.kepler_to_cartesian(a, el["e"][0], el["i_deg"][0], el["node_deg"][0], el["peri_deg"][0],
                                        el["M_deg"][0] + n_deg_s * t_s, GM_SUN)


def warm_start(events_t_jd, events_r, v_start, n_ints, max_revs: int = 2):
    """Planar guess states (2 sum(n_ints) + 1, 4) km, km/s from Lambert arcs between the events."""
    out = []
    v_prev = np.asarray(v_start, dtype=float)
    for k in range(len(events_t_jd) - 1):
        r1 = np.append(events_r[k], 0.0)
        r2 = np.append(events_r[k + 1], 0.0)
        tof = (events_t_jd[k + 1] - events_t_jd[k]) * DAY_S
        leg, _ = cheapest(lambert_options(r1, r2, tof, max_revs), np.append(v_prev[:2], 0.0))
        if leg is None:
            raise RuntimeError(f"no Lambert warm start for phase {k}")
        v1 = leg.v1
        ts_ = np.linspace(0.0, tof, 2 * n_ints[k] + 1)
        S = _kepler_samples(r1, v1, ts_)
        out.append(S[:-1] if k < len(events_t_jd) - 2 else S)
        v_prev = S[-1, 3:]
    S = np.vstack(out)
    return np.column_stack([S[:, 0], S[:, 1], S[:, 3], S[:, 4]])


def intervals(events_t_jd, interval_days: float, n_min: int = 4) -> tuple:
    """Collocation intervals per phase: about one per ``interval_days``, at least ``n_min``."""
    return tuple(max(n_min, int(np.ceil(d / interval_days))) for d in np.diff(np.asarray(events_t_jd)))


def optimise(events_t_jd, events_r_km, earth_state, io_state, thrust_1au_n: float, isp_s: float, mass_kg: float,
             interval_days: float, max_iter: int, tol: float) -> Result:
    """events: [t_L, t0, t_flyby...] (TDB JD) and planar positions (n, 2) km; earth/io states planar (4,)."""
    n_phase = len(events_t_jd) - 1
    n_ints = intervals(events_t_jd, interval_days)
    S, nc, n_dyn, n_ctrl = _solver(n_ints, max_iter, tol)
    starts = np.concatenate([[0], np.cumsum(n_ints)])      # node index of each event
    L = AU_KM
    T = np.sqrt(AU_KM**3 / GM_SUN)
    V = L / T
    acc_nd = thrust_1au_n / mass_kg / 1000.0 / (L / T**2)
    mdot_nd = thrust_1au_n * T / (isp_s * G0 * mass_kg)
    h = np.diff(np.asarray(events_t_jd)) * DAY_S / T / np.asarray(n_ints)
    guess = warm_start(events_t_jd, events_r_km, earth_state[2:], n_ints)
    Xg = np.column_stack([guess[:, :2] / L, guess[:, 2:] / V, np.ones(len(guess))]).T
    w0 = np.concatenate([Xg.ravel(order="F"), np.zeros(2 * n_ctrl), 0.01 * np.ones(n_ctrl)])
    inf = np.inf
    lbx = np.full(w0.size, -inf)
    ubx = np.full(w0.size, inf)
    nX = 5 * nc

    def fix(col, comp, val):
        lbx[5 * col + comp] = val
        ubx[5 * col + comp] = val

    e0 = np.concatenate([earth_state[:2] / L, earth_state[2:] / V])
    for c in range(4):
        fix(0, c, e0[c])
    fix(0, 4, 1.0)
    io = np.concatenate([io_state[:2] / L, io_state[2:] / V])
    for c in range(4):
        fix(2 * starts[1], c, io[c])
    for k in range(2, len(events_t_jd)):
        col = 2 * starts[k]               # event k closes phase k - 1
        fix(col, 0, events_r_km[k][0] / L)
        fix(col, 1, events_r_km[k][1] / L)
    lbx[4:nX:5] = 0.05
    ubx[4:nX:5] = 1.0
    lbx[nX:nX + 2 * n_ctrl] = -1.0
    ubx[nX:nX + 2 * n_ctrl] = 1.0
    lbx[nX + 2 * n_ctrl:] = 0.0
    ubx[nX + 2 * n_ctrl:] = 1.0
    lbg = np.concatenate([np.zeros(n_dyn), np.full(n_ctrl, -inf)])
    ubg = np.zeros(n_dyn + n_ctrl)
    p = np.concatenate([[acc_nd, mdot_nd], h])
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1):   # MUMPS' BLAS: one thread, so the iterates do not depend on the cores
        sol = S(x0=w0, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg, p=p)
    st = S.stats()
    w = np.asarray(sol["x"]).ravel()
    X = w[:nX].reshape(nc, 5)
    Uc = w[nX:nX + 2 * n_ctrl].reshape(n_ctrl, 2)
    G = w[nX + 2 * n_ctrl:]
    Xn = X[0::2]
    t_nodes = np.concatenate([events_t_jd[k] + (events_t_jd[k + 1] - events_t_jd[k]) * np.arange(n_ints[k]) / n_ints[k]
                              for k in range(n_phase)] + [[events_t_jd[-1]]])
    phase = np.concatenate([np.repeat(np.arange(n_phase), n_ints), [n_phase - 1]])
    state = np.column_stack([Xn[:, :2] * L, Xn[:, 2:4] * V, Xn[:, 4] * mass_kg])
    mf = state[-1, 4]
    misses = validate(t_nodes, state[0], Uc, thrust_1au_n, isp_s, events_t_jd, events_r_km, io_state, starts, state)
    cum = validate(t_nodes, state[0], Uc, thrust_1au_n, isp_s, events_t_jd, events_r_km, io_state)
    return Result(t_nodes, state, Uc, G, phase, st["return_status"], int(st["iter_count"]),
                  float(isp_s * G0 * np.log(mass_kg / mf) / 1000.0), float(mass_kg - mf), misses, cum)


def validate(t_nodes_jd, x0, U, thrust_1au_n, isp_s, events_t_jd, events_r_km, io_state, starts=None,
             node_states=None) -> np.ndarray:
    """Fly the linearly interpolated controls (scipy DOP853); position misses (km) at the phase ends.

    With ``starts`` (node index of each event) and ``node_states`` every phase starts again from the NLP's
    state at its first event (the per-leg discretisation error, what a re-targeting TCM sees); without, one
    flight from the Earth (errors of the early legs carried into the later ones).
    """
    ts_all = (t_nodes_jd - t_nodes_jd[0]) * DAY_S

    def rhs(t, y):
        r = np.hypot(y[0], y[1])
        u = np.array([np.interp(t, ts_all, U[:, 0]), np.interp(t, ts_all, U[:, 1])])
        tmax = thrust_1au_n * (AU_KM / r) ** 2
        a = -GM_SUN * y[:2] / r**3 + tmax * u / y[4] / 1000.0
        return [y[2], y[3], a[0], a[1], -tmax * np.linalg.norm(u) / (isp_s * G0)]

    t_ev = (np.asarray(events_t_jd) - t_nodes_jd[0]) * DAY_S
    targets = [io_state[:2]] + [np.asarray(r) for r in events_r_km[2:]]
    if starts is None:
        sol = solve_ivp(rhs, (0.0, t_ev[-1]), x0, method="DOP853", rtol=1e-12, atol=1e-9, t_eval=t_ev[1:],
                        max_step=DAY_S)
        Y = np.asarray(sol.y) if sol.y is not None else np.zeros((5, 0))
        return np.array([np.linalg.norm(Y[:2, k] - targets[k]) if Y.ndim == 2 and k < Y.shape[1] else np.inf
                         for k in range(len(targets))])
    out = np.empty(len(targets))
    for k in range(len(targets)):
        sol = solve_ivp(rhs, (t_ev[k], t_ev[k + 1]), node_states[starts[k]], method="DOP853", rtol=1e-12,
                        atol=1e-9, max_step=DAY_S)
        out[k] = np.linalg.norm(sol.y[:2, -1] - targets[k]) if sol.success else np.inf
    return out
