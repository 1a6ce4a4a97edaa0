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
non-dimensional units (au, sqrt(au^3/GM_sun), m0); the defects are built by
the package's one transcription (:func:`neoflyby.transcription.hermite_simpson_solver`), which caches the
NLP per (intervals per phase, iteration limit, tolerance). Mesh: a zero-thrust Kepler arc re-flown from
3.3-day intervals misses by about 40 km after 500 days (39 km in the
test), and the error falls as the fourth power of the interval. Warm start: Lambert arcs between consecutive
events (the revolution count closest to the incoming velocity), sampled on
their Kepler orbits.

Validation: the controls, linearly interpolated, are flown with an
independent integrator (scipy DOP853 at rtol 1e-12), each phase from the
NLP's state at its first event (the per-leg discretisation error a
re-targeting TCM would see) and once from the Earth to the end
(cumulative); the position misses at the initial-orbit junction and at
every flyby are reported (km).

Closure (:func:`close_controls`): the collocation's discretisation error
(about 1,600 km at the initial-orbit junction for 3-day intervals and a
bang-bang profile, whose switches fall inside intervals) is then removed the
way the other stages' correctors do, on the flown trajectory itself: phase
by phase from the Earth, the controls of the phase's interior nodes get a
smooth correction du(t) = sum_j c_j P_j(tau) (Legendre polynomials P_0..P_3
of the phase's normalised time, per axis; at full throttle only the
direction turns), and Newton's method with a finite-difference Jacobian
(minimum-norm steps) drives the flown end point onto the event - position
and velocity at the initial orbit, position at every flyby - to
``close_km`` (default 0.01 km); the next phase starts from the flown state.
The stored controls, node states and mass are those of this closed flight,
so the artifact re-flies within ``close_km`` at every junction and flyby.
Thrust arcs: intervals with throttle above ``arc_throttle``.

Frame heliocentric ecliptic J2000 (planar), km, km/s, kg; TDB Julian days.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from .. import elements
from ..constants import AU_KM, DAY_S, GM_SUN
from .search import cheapest, lambert_options
from ..transcription import Sizes, hermite_simpson_solver

G0 = 9.80665


@dataclass(frozen=True)
class Tour:
    """The events a tour's transfer passes: epochs [t_L, t0, t_flyby...] (TDB JD), their planar positions (n, 2)
    km (the Earth at t_L, the initial orbit at t0, the asteroids), the initial orbit's planar state (4,) at t0
    (km, km/s)."""

    t_jd: np.ndarray
    r_km: list
    io_state: np.ndarray


@dataclass(frozen=True)
class Engine:
    """The spacecraft's electric propulsion: thrust at 1 au ``thrust_1au_n`` (N; T_max(r) = T_1au (1 au / r)^2),
    ``isp_s`` (s), the initial mass ``mass_kg`` (kg)."""

    thrust_1au_n: float
    isp_s: float
    mass_kg: float


@dataclass
class Closure:
    u: np.ndarray             # (n, 2) corrected controls at the nodes
    state: np.ndarray         # (n, 5) the closed flight at the nodes: x, y km; vx, vy km/s; m kg
    misses_km: np.ndarray     # flown position misses at the junction and every flyby
    io_dv_miss_kms: float     # flown velocity miss at the initial-orbit junction
    iterations: list          # Newton iterations per phase
    du_max: float             # largest control change (fraction of T_max)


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
    starts: np.ndarray | None = None   # node index of each event


def _solver(n_ints: tuple, max_iter: int, tol: float):
    """The cached NLP of one phase structure: (solver, nc, n_defects, n_path). Parameters: thrust
    acceleration at 1 au / m0 and the mdot coefficient (non-dimensional), then each phase's interval h."""
    import casadi as ca

    phase_of = np.repeat(np.arange(len(n_ints)), n_ints)

    def rhs(x, u, g, j, P):
        r2 = x[0] ** 2 + x[1] ** 2
        r = ca.sqrt(r2)
        scale = 1.0 / r2            # (1 au / r)^2 in au units
        ax = -x[0] / (r2 * r) + P[0] * scale * u[0] / x[4]
        ay = -x[1] / (r2 * r) + P[0] * scale * u[1] / x[4]
        return ca.vertcat(x[2], x[3], ax, ay, -P[1] * scale * g)

    return hermite_simpson_solver(tuple(n_ints), "tour_collocation", Sizes(5, 2, int(sum(n_ints)), 2 + len(n_ints)),
                                  rhs, lambda k, P: P[2 + int(phase_of[k])], max_iter, tol)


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


def optimise(tour: Tour, earth_state, engine: Engine, interval_days: float, max_iter: int, tol: float) -> Result:
    """The low-thrust transfer through the events of ``tour`` (:class:`Tour`) with ``engine``; the Earth's planar
    state (4,) at t_L; about one collocation interval per ``interval_days``; IPOPT's iteration limit and
    tolerance."""
    events_t_jd, events_r_km, io_state = tour.t_jd, tour.r_km, tour.io_state
    thrust_1au_n, isp_s, mass_kg = engine.thrust_1au_n, engine.isp_s, engine.mass_kg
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
    misses = validate(t_nodes, state[0], Uc, engine, tour, starts, state)
    cum = validate(t_nodes, state[0], Uc, engine, tour)
    return Result(t_nodes, state, Uc, G, phase, st["return_status"], int(st["iter_count"]),
                  float(isp_s * G0 * np.log(mass_kg / mf) / 1000.0), float(mass_kg - mf), misses, cum, starts)


def closed(res: "Result", tour: Tour, engine: Engine, close_km: float = 0.01) -> tuple["Result", Closure]:
    """The optimised tour with its controls closed on the flown trajectory (:func:`close_controls`): node
    states, controls, throttle, dV and propellant of the closed flight; ``misses_km`` and ``misses_cum_km``
    both the closed flight's (it is one flight from the Earth)."""
    from dataclasses import replace

    cl = close_controls(res, tour, engine, close_km)
    mf = cl.state[-1, 4]
    isp_s, mass_kg = engine.isp_s, engine.mass_kg
    return replace(res, state=cl.state, u=cl.u, throttle=np.hypot(cl.u[:, 0], cl.u[:, 1]),
                   dv_kms=float(isp_s * G0 * np.log(mass_kg / mf) / 1000.0), propellant_kg=float(mass_kg - mf),
                   misses_km=cl.misses_km, misses_cum_km=cl.misses_km), cl


def validate(t_nodes_jd, x0, U, engine: Engine, tour: Tour, starts=None, node_states=None) -> np.ndarray:
    """Fly the linearly interpolated controls (scipy DOP853); position misses (km) at the phase ends.

    With ``starts`` (node index of each event) and ``node_states`` every phase starts again from the NLP's
    state at its first event (the per-leg discretisation error, what a re-targeting TCM sees); without, one
    flight from the Earth (errors of the early legs carried into the later ones).
    """
    thrust_1au_n, isp_s = engine.thrust_1au_n, engine.isp_s
    ts_all = (t_nodes_jd - t_nodes_jd[0]) * DAY_S
    t_ev = (np.asarray(tour.t_jd) - t_nodes_jd[0]) * DAY_S
    targets = [tour.io_state[:2]] + [np.asarray(r) for r in tour.r_km[2:]]
    out = np.empty(len(targets))
    y = np.asarray(x0, dtype=float)
    for k in range(len(targets)):
        y0 = y if starts is None else node_states[starts[k]]
        try:
            y = _fly(ts_all, U, y0, t_ev[k], t_ev[k + 1], thrust_1au_n, isp_s)[1][-1]
        except RuntimeError:
            out[k:] = np.inf
            break
        out[k] = np.linalg.norm(y[:2] - targets[k])
    return out


def _rhs(ts_all, U, thrust_1au_n, isp_s):
    def rhs(t, y):
        r = np.hypot(y[0], y[1])
        u = np.array([np.interp(t, ts_all, U[:, 0]), np.interp(t, ts_all, U[:, 1])])
        tmax = thrust_1au_n * (AU_KM / r) ** 2
        a = -GM_SUN * y[:2] / r**3 + tmax * u / y[4] / 1000.0
        return [y[2], y[3], a[0], a[1], -tmax * np.linalg.norm(u) / (isp_s * G0)]
    return rhs


def _fly(ts_all, U, y0, t0_s, t1_s, thrust_1au_n, isp_s):
    """Fly the linearly interpolated controls from t0 to t1 (s past the first node), restarting the
    integrator at every node: the control has a kink there, and stepping across kinks leaves DOP853 a
    global error of ~0.1 km over a phase (measured), which would floor the closure. Returns the states at
    every node inside (t0, t1] and at t1, and their times."""
    rhs = _rhs(ts_all, U, thrust_1au_n, isp_s)
    cuts = np.concatenate([[t0_s], ts_all[(ts_all > t0_s + 1e-6) & (ts_all < t1_s - 1e-6)], [t1_s]])
    y = np.asarray(y0, dtype=float)
    out = np.empty((cuts.size - 1, y.size))
    for j in range(cuts.size - 1):
        sol = solve_ivp(rhs, (cuts[j], cuts[j + 1]), y, method="DOP853", rtol=1e-12, atol=1e-9, max_step=DAY_S)
        if not sol.success:
            raise RuntimeError(f"re-flight failed: {sol.message}")
        y = sol.y[:, -1]
        out[j] = y
    return cuts[1:], out


def close_controls(res: "Result", tour: Tour, engine: Engine, close_km: float = 0.01, max_iter: int = 10,
                   n_basis: int = 4) -> Closure:
    """Correct the controls of the optimised ``res`` so the flown trajectory passes every event of ``tour``
    within ``close_km`` (see the module docstring). Times TDB JD, planar ecliptic km, km/s, kg; U as fractions
    of T_max(r)."""
    from numpy.polynomial import legendre

    t_nodes_jd, U, x0, starts = res.t_jd, res.u, res.state[0], res.starts
    events_t_jd, events_r_km, io_state = tour.t_jd, tour.r_km, tour.io_state
    thrust_1au_n, isp_s = engine.thrust_1au_n, engine.isp_s

    ts_all = (np.asarray(t_nodes_jd) - t_nodes_jd[0]) * DAY_S
    U = np.array(U, dtype=float)
    t_ev = (np.asarray(events_t_jd) - t_nodes_jd[0]) * DAY_S
    y = np.asarray(x0, dtype=float)
    node_states = np.empty((len(ts_all), 5))
    node_states[0] = y
    misses, iters = [], []
    io_dv = np.nan
    du_max = 0.0
    for k in range(len(t_ev) - 1):
        a, b = int(starts[k]), int(starts[k + 1])
        inner = np.arange(a + 1, b)                        # the boundary nodes belong to the neighbours too
        tau = 2.0 * (ts_all[inner] - t_ev[k]) / (t_ev[k + 1] - t_ev[k]) - 1.0
        B = np.column_stack([legendre.legval(tau, np.eye(n_basis)[j]) for j in range(n_basis)])   # (m, nb)
        U0 = U[inner].copy()
        mag = np.hypot(U0[:, 0], U0[:, 1])
        sat = mag > 1.0 - 1e-3              # at (or within 0.1 % of) full throttle: turn, do not push
        tang = np.column_stack([-U0[:, 1], U0[:, 0]]) / np.maximum(mag, 1e-300)[:, None]
        is_io = k == 0
        target = np.asarray(io_state, float) if is_io else np.asarray(events_r_km[k + 1], float)

        def controls(c):
            du = np.column_stack([B @ c[:n_basis], B @ c[n_basis:]])
            du[sat] = (np.einsum("ij,ij->i", du[sat], tang[sat]))[:, None] * tang[sat]
            Un = U.copy()
            Un[inner] = U0 + du
            m = np.hypot(Un[inner, 0], Un[inner, 1])
            Un[inner] /= np.maximum(m, 1.0)[:, None]
            return Un

        def residual(c):
            """(miss at the phase's event, the flown node states of the phase)."""
            Y = _fly(ts_all, controls(c), y, t_ev[k], t_ev[k + 1], thrust_1au_n, isp_s)[1]
            return (Y[-1, :4] - target) if is_io else (Y[-1, :2] - target), Y

        c = np.zeros(2 * n_basis)
        res, Y = residual(c)
        scale = np.array([1.0, 1.0, 1e5, 1e5]) if is_io else np.ones(2)   # km/s weighted as 1e-5 km/s per km
        it = 0
        while np.linalg.norm(res[:2]) > close_km or (is_io and np.linalg.norm(res[2:]) > close_km * 1e-5):
            if it >= max_iter:
                raise RuntimeError(f"phase {k}: controls did not close within {max_iter} iterations "
                                   f"(miss {np.linalg.norm(res[:2]):.3f} km)")
            h = 1e-6
            J = np.column_stack([(residual(c + h * e)[0] - res) / h for e in np.eye(c.size)])
            step = np.linalg.lstsq(J * scale[:, None], -res * scale, rcond=None)[0]
            c = c + step
            res, Y = residual(c)
            it += 1
        U = controls(c)
        du_max = max(du_max, float(np.abs(U[inner] - U0).max()) if inner.size else 0.0)
        node_states[a + 1:b + 1] = Y        # the flight of the accepted controls, flown once already
        y = Y[-1]
        misses.append(float(np.linalg.norm(res[:2])))
        if is_io:
            io_dv = float(np.linalg.norm(res[2:]))
        iters.append(it)
    return Closure(U, node_states, np.array(misses), io_dv, iters, du_max)
