"""Low-thrust flyby trajectories, step 1: the suboptimal guess of 01 section 5 (Eq. 9).

One or two constant-magnitude thrust arcs (``thrust_n``, 100 uN for the
BET-100) of fixed direction; arc 1 starts at departure. A genetic algorithm
(pymoo NSGA-II, single objective) chooses the arc durations dt1, dt2 and the
start t2 of the second arc; every individual is completed by an
augmented-STM differential corrector (Eq. 8 with the chain rule of Eq. 5)
over the arc directions (elevation, azimuth per arc), the TOF and - in the
CR3BP - the encounter epoch. The objective is the final mass, i.e. (constant
magnitude) the total thrusting time, with m_final >= m_dry.

Choices where the study is brief:

* "Fixed direction" means constant thrust components in the frame of the
  equations of motion, as Eq. 7 (dT/dt = 0) states: the synodic frame in
  the CR3BP, ECLIPJ2000 in the ephemeris model.
* Encounter point: the study re-selects it as the asteroid point closest to
  the previous iterate. Here the encounter epoch is an unknown of the
  minimum-norm Newton step (its column is -v_asteroid), the continuous form
  of the same selection; in the ephemeris model it is tied to the TOF
  (t_enc = t_dep + TOF, departure epoch fixed).
* Improvement the study asks for: when no fixed-direction solution exists,
  the GA is re-run with *linearly varying* directions (elevation and
  azimuth each get a sweep across the arc, 4 unknowns per arc). The linear
  profile is flown as constant pieces of at most ``sweep_piece`` model time
  (midpoint angles); the stored profile is exactly what was flown.
* Each GA individual's corrector starts from the best converged solution
  found so far (or from the impulsive solution's directions), which keeps
  the cost per individual to a few Newton iterations.

Profiles are :class:`Segments`: pieces [t0, t1] with thrust linear from T0
to T1 (N, propagation-frame axes), coasting between pieces. The same type
carries the collocation solutions (:mod:`.collocation`), so one
re-propagation routine (:func:`fly`) checks every low-thrust artifact.

Units: model units (CR3BP: non-dimensional synodic; ephemeris model: km,
km/s, s past J2000 TDB); mass kg; thrust N.
"""

from __future__ import annotations

import time as _time
from dataclasses import dataclass, field

import numpy as np

from ..dynamics import dop853, models, thrust
from ..impulsive import corrector as dc
from ..interpolation import hermite


@dataclass
class Segments:
    """Piecewise-linear thrust profile (model time, N); coasting outside the pieces."""

    t0: np.ndarray
    t1: np.ndarray
    T0: np.ndarray
    T1: np.ndarray

    @property
    def n(self):
        return int(self.t0.size)

    def thrust_time(self, on_fraction: float = 0.01, tmax_n: float | None = None):
        """Model time with |T| above ``on_fraction`` of ``tmax_n`` (midpoint rule per piece)."""
        if self.n == 0:
            return 0.0
        mid = 0.5 * (np.linalg.norm(self.T0, axis=1) + np.linalg.norm(self.T1, axis=1))
        ref = tmax_n if tmax_n is not None else max(mid.max(), 1e-300)
        return float(np.sum((self.t1 - self.t0)[mid > on_fraction * ref]))

    def arcs(self, on_fraction: float, tmax_n: float):
        """Contiguous thrusting intervals [(start, end)] (pieces above ``on_fraction`` of the bound)."""
        out = []
        mid = 0.5 * (np.linalg.norm(self.T0, axis=1) + np.linalg.norm(self.T1, axis=1))
        for k in range(self.n):
            if mid[k] <= on_fraction * tmax_n:
                continue
            if out and abs(self.t0[k] - out[-1][1]) <= 1e-9 * max(1.0, abs(self.t0[k])):
                out[-1][1] = self.t1[k]
            else:
                out.append([self.t0[k], self.t1[k]])
        return [tuple(a) for a in out]


@dataclass
class Problem:
    """One low-thrust flyby problem in model units."""

    cr3bp: bool
    ctx: tuple                # thrust context (dynamics.thrust)
    t0: float                 # departure (model time)
    s0: np.ndarray            # departure state (6,)
    m0_kg: float
    m_dry_kg: float
    thrust_n: float           # arc magnitude / control bound (N)
    tof_max: float            # model time
    ast_t: np.ndarray         # asteroid track: CR3BP tdb_jd (days), ephemeris et (s)
    ast_X: np.ndarray
    ast_V: np.ndarray         # per track-time unit
    t_enc0: float             # reference encounter, track time (CR3BP: JD; ephemeris: et = t0 + TOF)
    time_scale: float         # track-time units per model time unit (CR3BP T_days; ephemeris 1)
    day: float                # one day in model time units
    tol: float                # miss tolerance, model length units
    rtol: float = 1e-12
    sweep_piece_days: float = 1.0
    max_iter: int = 25
    stall_iters: int = 0      # corrector gives up after this many iterations without a new smallest miss (0: never)
    extra: dict = field(default_factory=dict)

    @classmethod
    def from_problem(cls, pr, isp_s: float, m0_kg: float, m_dry_kg: float, thrust_n: float, tof_max_days: float,
                     miss_tol_km: float, **solver) -> "Problem":
        """The low-thrust problem of the flyby problem ``pr`` (:class:`neoflyby.flyby_problem.FlybyProblem`,
        built from a stored impulsive row) around its reference encounter; Isp s, masses kg, thrust N, TOF
        limit days, miss tolerance km; ``solver`` the solver's own fields as given (``sweep_piece_days``,
        ``stall_iters``: the corrector's stall limit in iterations, 0 none; ``max_iter``; ``rtol``)."""
        return cls(pr.is_cr3bp, pr.thrust_context(isp_s), pr.t0, pr.s0, m0_kg, m_dry_kg, thrust_n,
                   pr.days(tof_max_days), pr.ast_t, pr.ast_X, pr.ast_V, pr.reference()["t_enc"], pr.time_scale,
                   pr.day, miss_tol_km / pr.L, **solver)

    def target(self, t_enc):
        """Asteroid position and velocity (per model time) at track time ``t_enc``."""
        P, V = hermite(self.ast_t, self.ast_X, self.ast_V, float(t_enc))
        return P, V * self.time_scale


def _atol(cr3bp: bool, n: int):
    a = np.full(n, 1e-14 if cr3bp else 1e-9)
    if not cr3bp:
        a[:3] = 1e-6
    return a


def fly(pr: Problem, seg: Segments, tf: float, stm: bool = False, rtol: float | None = None):
    """Propagate departure state + thrust profile to ``tf``.

    Returns (y10, G) where y10 = [r, v, m, T] at tf and, when ``stm``, G is
    (n_pieces, 3, 3): d r(tf) / d T_k for a uniform shift of piece k's thrust.
    Pieces beyond ``tf`` are cut there. Raises RuntimeError if the
    integrator fails.
    """
    rtol = pr.rtol if rtol is None else rtol
    n_state = 110 if stm else 10
    mid = (models.CR3BP_THRUST_STM if stm else models.CR3BP_THRUST) if pr.cr3bp else \
        (models.NBODY_THRUST_STM if stm else models.NBODY_THRUST)
    atol = _atol(pr.cr3bp, n_state)
    y = np.zeros(n_state)
    y[:6] = pr.s0
    y[6] = pr.m0_kg
    if stm:
        y[10:] = np.eye(10).ravel()
    t = pr.t0
    phis = []  # (piece index or -1, Phi)

    def run(y, t, t1, ctx, k):
        if t1 <= t:
            return y
        y1, _, st = dop853.propagate(mid, ctx, t, y, t1, rtol, atol, abs(t1 - t) + 1e-30, 20_000_000)
        if st != 0:
            raise RuntimeError(f"low-thrust propagation failed (status {st})")
        y1 = y1.copy()
        if stm:
            phis.append((k, y1[10:].reshape(10, 10).copy()))
            y1[10:] = np.eye(10).ravel()
        return y1

    order = np.argsort(seg.t0)
    for k in order:
        a, b = seg.t0[k], min(seg.t1[k], tf)
        if a >= tf:
            break
        y[7:10] = 0.0
        y = run(y, t, a, pr.ctx, -1)
        t = max(t, a)
        y[7:10] = seg.T0[k]
        dur = seg.t1[k] - seg.t0[k]
        rate = (seg.T1[k] - seg.T0[k]) / dur if dur > 0 else np.zeros(3)
        y = run(y, t, b, thrust.with_rate(pr.ctx, pr.cr3bp, rate), int(k))
        t = b
    y[7:10] = 0.0
    y = run(y, t, tf, pr.ctx, -1)
    if not stm:
        return y[:10], None
    G = np.zeros((seg.n, 3, 3))
    acc = np.eye(10)
    for k, Phi in reversed(phis):
        if k >= 0:
            G[k] = (acc @ Phi)[:3, 7:10]
        acc = acc @ Phi
        acc[:, 7:10] = 0.0  # the thrust state is re-set at the start of this piece
    return y[:10], G


# --- step 1: fixed / linearly varying direction arcs -------------------------------------------------------------

def arc_pieces(pr: Problem, arcs, ang: np.ndarray, linear: bool):
    """Segments of the arcs [(start, duration)] and dT/d(angle unknowns) per piece.

    ang: per arc [elevation, azimuth] (+ [elevation sweep, azimuth sweep]
    across the arc when ``linear``), rad. Returns (Segments, D) with D of
    shape (n_pieces, 3, n_ang).
    """
    na = 4 if linear else 2
    t0s, t1s, Ts, Ds = [], [], [], []
    for a, (ts, dur) in enumerate(arcs):
        if dur <= 0:
            continue
        n_sub = max(1, int(np.ceil(dur / (pr.sweep_piece_days * pr.day)))) if linear else 1
        for j in range(n_sub):
            f = (j + 0.5) / n_sub - 0.5
            e = ang[na * a] + (ang[na * a + 2] * f if linear else 0.0)
            th = ang[na * a + 1] + (ang[na * a + 3] * f if linear else 0.0)
            t0s.append(ts + dur * j / n_sub)
            t1s.append(ts + dur * (j + 1) / n_sub)
            T = dc.dv_vector(pr.thrust_n, e, th)
            Ts.append(T)
            de, dt = dc.dv_partials(pr.thrust_n, e, th)
            D = np.zeros((3, na * len(arcs)))
            D[:, na * a] = de
            D[:, na * a + 1] = dt
            if linear:
                D[:, na * a + 2] = de * f
                D[:, na * a + 3] = dt * f
            Ds.append(D)
    T = np.array(Ts).reshape(-1, 3)
    seg = Segments(np.array(t0s, float), np.array(t1s, float), T, T.copy())
    return seg, np.array(Ds).reshape(len(Ts), 3, na * len(arcs))


@dataclass
class ArcSolution:
    ok: bool
    segments: Segments
    ang: np.ndarray
    tof: float
    t_enc: float              # track time
    miss: float               # model length units
    iterations: int
    m_final_kg: float
    arcs: list                # [(start, duration)] model time, after cutting at the encounter
    linear: bool


def correct_arcs(pr: Problem, arcs, ang0, tof0, t_enc0, linear: bool) -> ArcSolution:
    """Augmented-STM corrector over directions, TOF (and the CR3BP encounter epoch) for given arcs.

    Gives up (``ok`` False) after ``pr.max_iter`` iterations, or - when ``pr.stall_iters`` > 0 - once that
    many consecutive iterations brought no miss below the smallest so far: on the GA's corrections of the
    2019 run, a damped Newton iteration stalled that long rarely converges later (replay of
    ``tests/benchmarks/lt_corrector_stall.py``). A failed correction reports the smallest miss it reached
    (``miss``, model length units), the GA's penalty for the individual: how close it came, not where the
    last damped step left it - and, for a stalled correction, the same value it would have reported after
    all its iterations unless a later iteration would have set a new smallest miss. The other fields of a
    failed correction (``ang``, ``tof``, ``t_enc``, ``segments``) are its last iterate's; nothing reads them
    (warm starts and the GA's best take converged corrections only). The
    measured effect of the limit on the GA's corrections and on the stage's rows:
    ``tests/benchmarks/lt_corrector_stall.py`` and ``bench_low_thrust.py``.
    """
    ang = np.array(ang0, dtype=float)
    tof, t_enc = float(tof0), float(t_enc0)
    n_ang = ang.size
    free_epoch = pr.cr3bp
    t_step = 10.0 * pr.day  # scale of the time unknowns
    miss = np.inf
    best_miss, it_best = np.inf, 0
    for it in range(pr.max_iter + 1):
        tf = pr.t0 + tof
        if not free_epoch:
            t_enc = (pr.t0 + tof) * pr.time_scale
        cut = [(s, max(0.0, min(d, tf - s))) for s, d in arcs]
        seg, D = arc_pieces(pr, cut, ang, linear)
        try:
            y, G = fly(pr, seg, tf, stm=True)
        except RuntimeError:
            break
        P, Va = pr.target(t_enc)
        F = y[:3] - P
        miss = float(np.linalg.norm(F))
        if not np.isfinite(miss):
            break
        if miss < pr.tol:
            return ArcSolution(True, seg, ang, tof, t_enc, miss, it, float(y[6]), cut, linear)
        if miss < best_miss:
            best_miss, it_best = miss, it
        if it == pr.max_iter or (pr.stall_iters > 0 and it - it_best >= pr.stall_iters):
            break
        cols = [np.einsum("kij,kjn->in", G, D) if seg.n else np.zeros((3, n_ang))]
        v = y[3:6]
        if free_epoch:
            cols.append((v * t_step)[:, None])            # d/d TOF
            cols.append((-Va * t_step)[:, None])          # d/d t_enc (model time)
        else:
            cols.append(((v - Va) * t_step)[:, None])     # t_enc = t_dep + TOF
        J = np.hstack(cols)
        w = -np.linalg.lstsq(J, F, rcond=1e-12)[0]
        big = np.max(np.abs(w))
        if big > 0.3:
            w *= 0.3 / big
        ang = ang + w[:n_ang]
        tof = min(tof + w[n_ang] * t_step, pr.tof_max)
        if free_epoch:
            t_enc = t_enc + w[n_ang + 1] * t_step * pr.time_scale
            t_enc = min(max(t_enc, pr.ast_t[0]), pr.ast_t[-1])
        if tof <= 0:
            break
    seg, _ = arc_pieces(pr, arcs, ang, linear)
    return ArcSolution(False, seg, ang, tof, t_enc, best_miss, it, np.nan, list(arcs), linear)


def _arcs_of(pr: Problem, x_days):
    d1, d2, t2 = (float(v) * pr.day for v in x_days)
    arcs = [(pr.t0, d1)]
    if d2 > 0.05 * pr.day:
        arcs.append((pr.t0 + max(t2, d1), d2))
    return arcs


def _guess_angles(arcs, dirs, linear):
    ang = []
    for a in range(len(arcs)):
        e, th = dc.angles_of(dirs[min(a, len(dirs) - 1)])
        ang += [e, th] + ([0.0, 0.0] if linear else [])
    return np.array(ang)


@dataclass(frozen=True)
class Start:
    """The impulsive design a low-thrust search starts from (01 section 5): its impulse directions (list of (3,),
    model frame), its TOF (model time) and its encounter (track time: CR3BP TDB JD, ephemeris s past J2000)."""

    dirs: list
    tof0: float
    t_enc0: float


def ga_search(pr: Problem, start: Start, seeds_days, pop_size: int, n_gen: int, seed: int, linear: bool,
              exit_gen: int = 0):
    """NSGA-II over (dt1, dt2, t2) in days from ``start``.

    ``exit_gen`` > 0: the GA stops after that many generations (the initial population is generation 1) if no
    individual has converged within the propellant by then; a GA that has one runs all ``n_gen`` exactly as
    without the exit (same evaluations, same best), so the exit changes only the rows whose first feasible
    individual comes later. The stage uses it for the linear-direction GA only (``low_thrust.linear_exit_gen``,
    8 of 16: the latest first feasible generation of a linear guess on the full run at 83c08cb was 6,
    ``tests/benchmarks/lt_linear_exit.py``), not for the fixed-direction GA: on the 465d588 full run
    (``tests/benchmarks/lt_ga_early_exit.py``) an exit of both after generation 3 would save about 800 s (estimated
    from the rows' guess wall times and the CPU share saved on 16 sampled rows per model) on the rows that
    find no guess, but change up to 17 of the 367 guesses found (their first feasible generation is 4 to 8 of
    8; a fixed-direction row among them could still get a linear-direction guess), and neither the smallest
    miss nor the smallest thrust time of the converged individuals so far separates those late rows from
    the rows that never find one.
    Returns (best ArcSolution or None, evaluations, generation of the first feasible individual: 1-based,
    0 if none, trace: per generation the smallest miss over the tolerance of every individual so far
    (``miss``), the smallest thrust-on time over the propellant's of every converged individual so far
    (``need``; > 1: over the propellant) and the process CPU seconds since the GA began (``cpu_s``: what an
    exit after that generation would have spent; it reads the clock only)).
    """
    dirs, tof0, t_enc0 = start.dirs, start.tof0, start.t_enc0
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.core.population import Population
    from pymoo.core.problem import ElementwiseProblem

    c_mdot = pr.ctx[6][2 if pr.cr3bp else 4]          # kg per model time per N
    dt_max_days = (pr.m0_kg - pr.m_dry_kg) / (c_mdot * pr.thrust_n) / pr.day
    tof_max_days = pr.tof_max / pr.day
    state = {"best": None, "warm": {}, "n": 0, "gen": 0, "first_gen": 0, "miss": np.inf, "need": np.inf,
             "trace": {"miss": [], "need": [], "cpu_s": []}}

    def evaluate(x):
        state["n"] += 1
        arcs = _arcs_of(pr, x)
        warm = state["warm"].get(len(arcs))
        if warm is not None:
            ang0, tof_g, tenc_g = warm.ang, warm.tof, warm.t_enc
        else:
            ang0, tof_g, tenc_g = _guess_angles(arcs, dirs, linear), tof0, t_enc0
        sol = correct_arcs(pr, arcs, ang0, tof_g, tenc_g, linear)
        if not sol.ok and warm is not None:
            sol = correct_arcs(pr, arcs, _guess_angles(arcs, dirs, linear), tof0, t_enc0, linear)
        return sol

    class LowThrust(ElementwiseProblem):
        def __init__(self):
            super().__init__(n_var=3, n_obj=1, n_ieq_constr=1, xl=np.array([0.05, 0.0, 0.0]),
                             xu=np.array([dt_max_days, dt_max_days, 0.98 * tof_max_days]))

        def _evaluate(self, x, out, *args, **kwargs):
            sol = evaluate(x)
            state["miss"] = min(state["miss"], sol.miss / max(pr.tol, 1e-300))
            on_days = sum(d for _, d in sol.arcs) / pr.day
            if sol.ok:
                state["need"] = min(state["need"], on_days / dt_max_days)
            if sol.ok and sol.m_final_kg >= pr.m_dry_kg:
                out["F"] = [on_days]
                state["warm"][len(sol.arcs)] = sol
                state["first_gen"] = state["first_gen"] or state["gen"]
                best = state["best"]
                if best is None or sol.m_final_kg > best.m_final_kg:
                    state["best"] = sol
            else:
                out["F"] = [2.0 * dt_max_days + min(sol.miss / max(pr.tol, 1e-300), 1e6) ** 0.1]
            out["G"] = [float(x[0] + x[1]) - dt_max_days]

    cpu0 = _time.process_time()
    rng = np.random.default_rng(seed)
    X = np.column_stack([rng.uniform(0.05, 1.0, pop_size) * dt_max_days, rng.uniform(0, 1.0, pop_size) * dt_max_days,
                         rng.uniform(0, 0.98, pop_size) * tof_max_days])
    S = np.clip(np.asarray(seeds_days, float).reshape(-1, 3), [0.05, 0.0, 0.0],
                [dt_max_days, dt_max_days, 0.98 * tof_max_days])[:pop_size]
    X[: len(S)] = S
    alg = NSGA2(pop_size=pop_size, sampling=Population.new(X=X))
    # pymoo's minimize() is setup() + run(), run() is "while has_next(): next()": the same loop, one generation
    # per next(), so the exit can look between generations
    alg.setup(LowThrust(), termination=("n_gen", n_gen), seed=seed, verbose=False)
    while alg.has_next():
        state["gen"] += 1
        alg.next()
        state["trace"]["miss"].append(state["miss"])
        state["trace"]["need"].append(state["need"])
        state["trace"]["cpu_s"].append(_time.process_time() - cpu0)
        if exit_gen > 0 and state["best"] is None and state["gen"] >= exit_gen:
            break
    return state["best"], state["n"], state["first_gen"], state["trace"]


def seeds_from_impulsive(pr: Problem, dv1_ms, dv2_ms, t_dv2_days, factors=(1.0, 1.3, 1.7, 2.2)):
    """GA seeds (dt1, dt2, t2 in days): arcs whose rocket-equation dV is ``factor`` x the impulses,
    the second centred on the impulsive t_dv2; plus one-arc seeds with the total."""
    a_ms2 = pr.thrust_n / pr.m0_kg
    out = []
    for f in factors:
        d1 = f * dv1_ms / a_ms2 / 86400.0
        d2 = f * dv2_ms / a_ms2 / 86400.0
        out.append([max(d1, 0.05), d2, max(t_dv2_days - d2 / 2, d1)])
        out.append([max(f * (dv1_ms + dv2_ms) / a_ms2 / 86400.0, 0.05), 0.0, 0.0])
    return np.array(out)


def suboptimal(pr: Problem, start: Start, seeds_days, pop_size, n_gen, seed, allow_linear=True, exit_gen: int = 0,
               linear_exit_gen: int | None = None):
    """Fixed-direction GA, then (if it finds nothing and ``allow_linear``) the linear-direction GA, from the
    impulsive design ``start`` (:class:`Start`); ``exit_gen`` the early exit of each (:func:`ga_search`),
    ``linear_exit_gen`` the linear GA's own (None: ``exit_gen``; 0: none).

    Returns (ArcSolution or None, info dict with evaluations, variant, first feasible generation of each GA
    (0: none or not run), each GA's trace (:func:`ga_search`), seconds).
    """
    t_start = _time.perf_counter()
    sol, n_fixed, g_fixed, tr_fixed = ga_search(pr, start, seeds_days, pop_size, n_gen, seed, linear=False,
                                                exit_gen=exit_gen)
    info = {"evaluations_fixed": n_fixed, "evaluations_linear": 0, "variant": "fixed" if sol is not None else "",
            "first_gen_fixed": g_fixed, "first_gen_linear": 0, "trace_fixed": tr_fixed, "trace_linear": {}}
    if sol is None and allow_linear:
        sol, n_lin, g_lin, tr_lin = ga_search(pr, start, seeds_days, pop_size, n_gen, seed + 1, linear=True,
                                              exit_gen=exit_gen if linear_exit_gen is None else linear_exit_gen)
        info["evaluations_linear"] = n_lin
        info["first_gen_linear"] = g_lin
        info["trace_linear"] = tr_lin
        info["variant"] = "linear" if sol is not None else ""
    info["seconds"] = _time.perf_counter() - t_start
    return sol, info


def sample_states(pr: Problem, seg: Segments, times) -> np.ndarray:
    """States [r, v, m] (n, 7) of the departure state flown with ``seg`` at the sorted model ``times``."""
    times = np.asarray(times, float)
    marks = sorted(set(np.concatenate([times, seg.t0, seg.t1]).tolist()))
    mid = models.CR3BP_THRUST if pr.cr3bp else models.NBODY_THRUST
    atol = _atol(pr.cr3bp, 10)
    y = np.zeros(10)
    y[:6] = pr.s0
    y[6] = pr.m0_kg
    t = pr.t0
    out = {}
    for t_next in marks:
        if t_next > t:
            k = np.nonzero((seg.t0 <= t) & (seg.t1 >= t_next))[0]
            if k.size:
                k = int(k[0])
                dur = seg.t1[k] - seg.t0[k]
                rate = (seg.T1[k] - seg.T0[k]) / dur
                y[7:10] = seg.T0[k] + rate * (t - seg.t0[k])
                ctx = thrust.with_rate(pr.ctx, pr.cr3bp, rate)
            else:
                y[7:10] = 0.0
                ctx = pr.ctx
            y1, _, st = dop853.propagate(mid, ctx, t, y, t_next, pr.rtol, atol, abs(t_next - t) + 1e-30, 20_000_000)
            if st != 0:
                raise RuntimeError(f"low-thrust propagation failed (status {st})")
            y = y1.copy()
            t = t_next
        out[t_next] = y[:7].copy()
    return np.array([out[float(x)] for x in times])


def thrust_at(seg: Segments, times) -> np.ndarray:
    """Thrust vector (N) of the profile at model ``times`` (zero while coasting)."""
    out = np.zeros((len(times), 3))
    for i, t in enumerate(times):
        k = np.nonzero((seg.t0 <= t) & (seg.t1 >= t))[0]
        if k.size:
            k = int(k[0])
            dur = seg.t1[k] - seg.t0[k]
            f = (t - seg.t0[k]) / dur if dur > 0 else 0.0
            out[i] = seg.T0[k] + f * (seg.T1[k] - seg.T0[k])
    return out
