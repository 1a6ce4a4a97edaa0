"""Impulsive flyby design (01 section 4.1) in the CR3BP and in the ephemeris model.

Per candidate (asteroid encounter, L-point, departure point):

1. Genetic algorithm: pymoo's NSGA-II over (t_dv2, |dv1|, |dv2|), minimising
   |dv1| + |dv2| with |dv1| + |dv2| <= dv_max; every individual is completed
   by the STM differential corrector of :mod:`.corrector` (directions, TOF,
   encounter point). Initial guess of the corrector: dv1 along the velocity
   part of the departure point's unstable direction, dv2 along the
   spacecraft velocity at t_dv2, TOF = tof_max (150 days). An individual
   whose corrector fails scores 2 dv_max + (normalised miss) so the search
   is still guided towards the feasible region.
2. One impulse: the smallest |dv1| for which the one-impulse corrector
   converges, by a scan in ``one_impulse_step_ms`` and bisection; used
   when it is cheaper than the best two-impulse individual.
3. Polish (the study notes the GA can miss the global minimum): SLSQP on
   the continuous problem from the best solution - variables dv1 (3),
   t_dv2, dv2 (3), TOF and, in the CR3BP, the encounter epoch - with the
   flyby constraint r_sc(TOF) = r_ast(t_enc) and its exact Jacobian from
   the STMs (d/d t_dv2 through the jump of the vector field across the
   impulse). Kept only if it lowers the total and still passes the 1 km
   re-propagation check; the gain is recorded (``polish_gain_ms``).

Feasible rows satisfy: total dV <= dv_max, TOF <= tof_max, miss < miss_max_km
after re-propagation of the stored solution.

CR3BP: non-dimensional synodic dynamics, departure epoch free (the
asteroid track is the DE421 synodic track of the ingest ephemerides).
Ephemeris model: heliocentric ECLIPJ2000 n-body (configured bodies),
departure epoch t_dep = t_enc - TOF_CR3BP and departure state the CR3BP
halo state at the departure point mapped to inertial at t_dep; only the
impulses, t_dv2 and TOF are free.
"""

from __future__ import annotations

import hashlib
import time as _time
from collections import OrderedDict
from dataclasses import dataclass, field, replace

import numpy as np

from ..constants import DAY_S
from ..dynamics import models
from . import corrector as dc
from ..interpolation import hermite


@dataclass
class Setup:
    """Everything the corrector needs, in the model's own units."""

    model: int
    ctx: tuple
    t0: float                 # departure time (model units)
    s0: np.ndarray            # departure state (before dv1)
    v_unstable: np.ndarray    # 3-vector: initial dv1 direction
    ast_t: np.ndarray         # asteroid track time (days for CR3BP, s for n-body)
    ast_X: np.ndarray
    ast_V: np.ndarray         # per asteroid-time unit
    free_epoch: bool
    time_scale: float         # asteroid time units per model time unit
    t_dep_fixed: float        # asteroid-time of departure (ephemeris model)
    tof_max: float            # model units
    dv_unit: float            # model velocity units per m/s
    dv_max_ms: float
    rtol: float
    atol: np.ndarray
    tol: float                # corrector tolerance on the miss, model length units
    n_sc: int = 301
    max_iter: int = 40
    reselect_iters: int = 4
    track_day: float = 1.0    # track-time units per day (CR3BP: TDB JD, 1; ephemeris model: s, 86400)

    @classmethod
    def from_problem(cls, pr, dv_max_ms: float, tof_max_days: float, miss_tol_km: float = 0.1,
                     reselect_iters: int = 4) -> "Setup":
        """The set-up of the flyby problem ``pr`` (:class:`neoflyby.flyby_problem.FlybyProblem`): dV budget
        ``dv_max_ms`` (m/s), TOF limit ``tof_max_days`` (days), corrector tolerance on the miss ``miss_tol_km``
        (km), ``reselect_iters`` the ephemeris-model iterations that reset the TOF to the closest approach."""
        kw = {} if pr.is_cr3bp else {"reselect_iters": int(reselect_iters), "track_day": DAY_S}
        return cls(model=pr.dynamics, ctx=pr.ctx, t0=pr.t0, s0=pr.s0, v_unstable=pr.v_unstable, ast_t=pr.ast_t,
                   ast_X=pr.ast_X, ast_V=pr.ast_V, free_epoch=pr.free_epoch, time_scale=pr.time_scale,
                   t_dep_fixed=0.0 if pr.is_cr3bp else pr.t0, tof_max=pr.days(tof_max_days), dv_unit=pr.dv_unit,
                   dv_max_ms=dv_max_ms, rtol=1e-12, atol=pr.atol, tol=miss_tol_km / pr.L, **kw)

    def dynamics(self, atol=None) -> dc.Dynamics:
        """The compiled corrector's flight argument (model, context, departure, tolerances)."""
        return dc.Dynamics(self.model, self.ctx, self.t0, self.s0, self.rtol, self.atol if atol is None else atol)

    def track(self) -> dc.Track:
        """The compiled corrector's asteroid-track argument."""
        return dc.Track(self.ast_t, self.ast_X, self.ast_V, self.t_dep_fixed, self.time_scale)

    def limits(self) -> dc.Limits:
        """The compiled corrector's limits argument."""
        return dc.Limits(self.free_epoch, self.tof_max, self.max_iter, self.reselect_iters, self.tol, self.n_sc)


@dataclass
class Solution:
    ok: bool
    two: bool
    mag1_ms: float
    mag2_ms: float
    t2: float                  # model time of dv2 (absolute)
    dv1: np.ndarray            # model units
    dv2: np.ndarray
    tof: float                 # model units
    t_enc: float               # asteroid-time units
    miss: float                # model length units
    iterations: int
    source: str = "ga"
    extra: dict = field(default_factory=dict)

    @property
    def total_ms(self):
        return self.mag1_ms + self.mag2_ms


def _vel_at(st: Setup, dv1, t2):
    s, _, _, pre, status = dc.fly(st.dynamics(st.atol[:6]), dv1, t2, np.zeros(3), False, t2, False)
    return s[3:]


def solve_fixed(st: Setup, mag1_ms, two, t2_rel, mag2_ms, guess=None) -> Solution:
    """Corrector with fixed magnitudes and t_dv2 (t2_rel: model time after departure)."""
    m1 = mag1_ms * st.dv_unit
    m2 = mag2_ms * st.dv_unit
    if guess is None:
        e1, th1 = dc.angles_of(st.v_unstable)
        t2 = st.t0 + t2_rel
        if two:
            v2 = _vel_at(st, dc.dv_vector(m1, e1, th1), t2)
            e2, th2 = dc.angles_of(v2)
        else:
            e2 = th2 = 0.0
        tof = st.tof_max
    else:
        e1, th1, e2, th2, tof = guess
        t2 = st.t0 + t2_rel
    ok, e1, th1, e2, th2, tof, t_enc, miss, it = dc.correct(
        st.dynamics(), st.track(), dc.Guess(m1, e1, th1, two, t2, m2, e2, th2, tof), st.limits())
    return Solution(bool(ok), two, mag1_ms, mag2_ms if two else 0.0, t2, dc.dv_vector(m1, e1, th1),
                    dc.dv_vector(m2, e2, th2) if two else np.zeros(3), tof, t_enc, miss, int(it),
                    extra={"angles": (e1, th1, e2, th2)})


def ga_search(st: Setup, pop_size: int, n_gen: int, seed: int, seeds=None):
    """NSGA-II over (t_dv2, |dv1|, |dv2|). Returns (best Solution or None, n_evaluations, every converged
    solution within the dV budget)."""
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.core.problem import ElementwiseProblem
    from pymoo.optimize import minimize

    best = {"sol": None}
    count = {"n": 0}
    converged = []

    class Flyby(ElementwiseProblem):
        def __init__(self):
            super().__init__(n_var=3, n_obj=1, n_ieq_constr=1,
                             xl=np.array([0.02 * st.tof_max, 0.0, 0.0]),
                             xu=np.array([0.98 * st.tof_max, st.dv_max_ms, st.dv_max_ms]))

        def _evaluate(self, x, out, *args, **kwargs):
            count["n"] += 1
            t2, m1, m2 = float(x[0]), float(x[1]), float(x[2])
            sol = solve_fixed(st, m1, True, t2, m2)
            if sol.ok:
                out["F"] = [m1 + m2]
                within = m1 + m2 <= st.dv_max_ms
                if within:
                    converged.append(sol)
                if within and (best["sol"] is None or sol.total_ms < best["sol"].total_ms):
                    best["sol"] = sol
            else:
                out["F"] = [2 * st.dv_max_ms + min(sol.miss / max(st.tol, 1e-300), 1e6) ** 0.1]
            out["G"] = [m1 + m2 - st.dv_max_ms]

    kw = {}
    if seeds is not None:
        from pymoo.core.population import Population

        rng = np.random.default_rng(seed)
        X = np.column_stack([rng.uniform(0.02, 0.98, pop_size) * st.tof_max,
                             rng.uniform(0, st.dv_max_ms, pop_size), rng.uniform(0, st.dv_max_ms, pop_size)])
        X[: len(seeds)] = np.asarray(seeds)[:pop_size]
        kw["sampling"] = Population.new(X=X)
    alg = NSGA2(pop_size=pop_size, **kw)
    minimize(Flyby(), alg, ("n_gen", n_gen), seed=seed, verbose=False)
    return best["sol"], count["n"], converged


BASIN_DAYS = 2.0   # days: the (TOF, encounter epoch) cell of one family of flybys (polish starts, grid starts)


def basins(st: Setup, sols, width_days: float = BASIN_DAYS) -> list:
    """The cheapest solution of each basin among ``sols``, cheapest first; a basin is a (TOF, encounter epoch)
    cell of ``width_days`` days - the GA's converged individuals cluster in a few such families, and the
    cheapest of the whole population need not lie in the family the polish of the single best reaches."""
    out, seen = [], set()
    for s in sorted(sols, key=lambda s: s.total_ms):
        key = (round(s.tof * st.time_scale / st.track_day / width_days), round(s.t_enc / st.track_day / width_days))
        if key not in seen:
            seen.add(key)
            out.append(s)
    return out


def one_impulse_min(st: Setup, step_ms: float, tol_ms: float = 0.05):
    """Smallest |dv1| with a converged one-impulse flyby (scan + bisection), or None."""
    prev_fail = 0.0
    found = None
    m = step_ms
    while m <= st.dv_max_ms + 1e-9:
        s = solve_fixed(st, m, False, 0.0, 0.0)
        if s.ok:
            found = s
            break
        prev_fail = m
        m += step_ms
    if found is None:
        return None
    lo, hi = prev_fail, found.mag1_ms
    while hi - lo > tol_ms:
        mid = 0.5 * (lo + hi)
        s = solve_fixed(st, mid, False, 0.0, 0.0)
        if s.ok:
            found, hi = s, mid
        else:
            lo = mid
    return found


def _constraint(st: Setup, z, two, fixed_epoch):
    """r_sc(TOF) - r_ast(t_enc) and its Jacobian w.r.t. z (see :func:`polish`)."""
    dv1 = z[0:3]
    t2 = st.t0 + z[3]
    dv2 = z[4:7]
    tof = z[7]
    t_enc = st.t_dep_fixed + tof * st.time_scale if fixed_epoch else z[8]
    sf, Phi0, Phi2, pre, status = dc.fly(st.dynamics(), dv1, t2, dv2, two, st.t0 + tof, True)
    P, Va = hermite(st.ast_t, st.ast_X, st.ast_V, t_enc)
    c = sf[:3] - P
    J = np.zeros((3, z.size))
    J[:, 0:3] = Phi0[:3, 3:6]
    inside = (t2 - st.t0) * (st.t0 + tof - t2) > 0.0  # the second impulse really happens on the arc
    if two and inside:
        J[:, 4:7] = Phi2[:3, 3:6]
        post = pre.copy()
        post[3:] += dv2
        fa = np.empty(6)
        fb = np.empty(6)
        models.rhs(st.model, t2, pre, fa, st.ctx)
        models.rhs(st.model, t2, post, fb, st.ctx)
        J[:, 3] = Phi2[:3, :] @ (fa - fb)
    J[:, 7] = sf[3:6] - (Va * st.time_scale if fixed_epoch else 0.0)
    if not fixed_epoch:
        J[:, 8] = -Va
    return c, J, status


def polish(st: Setup, sol: Solution, max_iter: int = 60):
    """SLSQP refinement of a converged solution. Returns a Solution (source 'polish') or None."""
    from scipy.optimize import minimize

    two = sol.two
    fixed = not st.free_epoch
    z0 = np.concatenate([sol.dv1, [sol.t2 - st.t0], sol.dv2, [sol.tof]] + ([] if fixed else [[sol.t_enc]]))
    scale = np.concatenate([np.full(3, st.dv_unit), [st.tof_max], np.full(3, st.dv_unit), [st.tof_max]]
                           + ([] if fixed else [[st.tof_max * st.time_scale]]))
    eps = 1e-3 * st.dv_unit

    def obj(y):
        z = y * scale
        return (np.sqrt(z[0:3] @ z[0:3] + eps**2) + (np.sqrt(z[4:7] @ z[4:7] + eps**2) if two else 0.0)) / st.dv_unit

    def obj_grad(y):
        z = y * scale
        g = np.zeros_like(z)
        g[0:3] = z[0:3] / np.sqrt(z[0:3] @ z[0:3] + eps**2)
        if two:
            g[4:7] = z[4:7] / np.sqrt(z[4:7] @ z[4:7] + eps**2)
        return g * scale / st.dv_unit

    last = {}

    def flown(y):
        # SLSQP asks the constraint and its Jacobian at the same points: one flight (with STMs) serves both
        key = y.tobytes()
        if last.get("key") != key:
            last["key"], last["val"] = key, _constraint(st, y * scale, two, fixed)
        return last["val"]

    def con(y):
        return flown(y)[0] / st.tol

    def con_jac(y):
        return flown(y)[1] * scale[None, :] / st.tol

    lo = np.full(z0.size, -np.inf)
    hi = np.full(z0.size, np.inf)
    lo[3], hi[3] = (0.02 * st.tof_max, 0.98 * st.tof_max) if two else (z0[3], z0[3])
    lo[7], hi[7] = 0.01 * st.tof_max, st.tof_max
    if not two:
        lo[4:7] = hi[4:7] = 0.0
    if not fixed:
        lo[8], hi[8] = st.ast_t[0], st.ast_t[-1]
    y0 = z0 / scale
    try:
        res = minimize(obj, y0, jac=obj_grad, method="SLSQP", bounds=list(zip(lo / scale, hi / scale)),
                       constraints=[{"type": "eq", "fun": con, "jac": con_jac}],
                       options={"maxiter": max_iter, "ftol": 1e-10})
    except (ValueError, np.linalg.LinAlgError, ZeroDivisionError, FloatingPointError):
        return None
    z = res.x * scale
    try:
        c, _, status = _constraint(st, z, two, fixed)
    except ZeroDivisionError:
        return None
    miss = float(np.linalg.norm(c))
    m1 = float(np.linalg.norm(z[0:3]) / st.dv_unit)
    m2 = float(np.linalg.norm(z[4:7]) / st.dv_unit) if two else 0.0
    if status != 0 or miss > st.tol * 10 or m1 + m2 > st.dv_max_ms or not np.all(np.isfinite(z)):
        return None
    t_enc = st.t_dep_fixed + z[7] * st.time_scale if fixed else z[8]
    return Solution(True, two, m1, m2, st.t0 + z[3], z[0:3].copy(), z[4:7].copy() if two else np.zeros(3), z[7],
                    t_enc, miss, int(res.nit), source="polish")


def tilted_one_impulse(st: Setup, step_ms: float, tilt_rad: float) -> list:
    """One-impulse minima started from the unstable direction tilted by ``tilt_rad`` up, down, left and
    right (elevation / azimuth, propagation frame): other one-impulse families than the scan's."""
    import dataclasses

    e0, th0 = dc.angles_of(st.v_unstable)
    out = []
    for de, dt in ((tilt_rad, 0.0), (-tilt_rad, 0.0), (0.0, tilt_rad), (0.0, -tilt_rad)):
        s = one_impulse_min(dataclasses.replace(st, v_unstable=dc.dv_vector(1.0, e0 + de, th0 + dt)), step_ms)
        if s is not None:
            out.append(s)
    return out


def primer_magnitudes(st: Setup, sol: Solution, n_t: int = 48):
    """The primer vector of a one-impulse design along its flight (Lion & Handelsman 1968, for a terminal
    constraint on position only): p(t) = Phi_rv(tf, t)^T nu with nu fixed by p(t0) = dv1 / |dv1|, i.e.
    p(t) = Phi_rv(tf, t)^T Phi_rv(tf, t0)^-T u1 (the velocity costate; zero at the encounter because the
    flyby velocity is free). A small impulse dv at t changes the total dV by |dv| - p(t) . dv once dv1
    re-targets the same encounter point to first order, so the design is improvable by a second impulse
    where |p(t)| > 1. Returns (model times t_k on (0.02, 0.98) of the TOF, |p(t_k)|, p(t_k), Phi_rv(tf, t_k)
    (n, 3, 3), Phi_rv(tf, t0)); model units."""
    t0, tf = st.t0, st.t0 + sol.tof
    times = t0 + sol.tof * np.linspace(0.02, 0.98, int(n_t))
    Phis, Phi0 = dc.stm_to_end(st.dynamics(), sol.dv1, times, tf)
    A0 = Phi0[:3, 3:6]
    u1 = sol.dv1 / np.linalg.norm(sol.dv1)
    nu = np.linalg.solve(A0.T, u1)
    Ak = Phis[:, :3, 3:6]
    p = np.einsum("kji,j->ki", Ak, nu)
    return times, np.linalg.norm(p, axis=1), p, Ak, A0


def primer_starts(st: Setup, sol: Solution, eps_ms: float = 1.0, n_t: int = 48, n_max: int = 2) -> list:
    """Two-impulse polish starts that primer-vector theory says improve the one-impulse design ``sol``
    (:func:`primer_magnitudes`): at each of the ``n_max`` highest local maxima of |p| above 1, a second
    impulse of ``eps_ms`` m/s along p, and dv1 changed by -Phi_rv(tf, t0)^-1 Phi_rv(tf, t*) dv2 so that the
    encounter point is met to first order (TOF and encounter epoch as ``sol``'s). The starts are guesses,
    not converged designs: they serve :func:`polish` only. Why (issue 32, design reference): the stage's GA
    converged nowhere for 1997 XF11 L2 departure 4, whose cheapest design under 80 m/s (77.68 m/s) has two
    impulses, while a one-impulse design at 81.4 m/s was found; a one-impulse polish cannot open a second
    impulse (|dv2| = 0 is a corner of the cost)."""
    if sol.two or not np.isfinite(sol.tof) or np.linalg.norm(sol.dv1) == 0.0:
        return []
    try:
        times, mag, p, Ak, A0 = primer_magnitudes(st, sol, n_t)
    except np.linalg.LinAlgError:
        return []
    peaks = [k for k in range(len(mag)) if mag[k] > 1.0 + 1e-6
             and (k == 0 or mag[k] >= mag[k - 1]) and (k == len(mag) - 1 or mag[k] >= mag[k + 1])]
    peaks = sorted(peaks, key=lambda k: -mag[k])[:int(n_max)]
    out = []
    for k in peaks:
        if not (0.02 * st.tof_max < times[k] - st.t0 < 0.98 * st.tof_max):
            continue
        dv2 = eps_ms * st.dv_unit * p[k] / mag[k]
        dv1 = sol.dv1 - np.linalg.solve(A0, Ak[k] @ dv2)
        out.append(Solution(True, True, float(np.linalg.norm(dv1) / st.dv_unit), float(eps_ms), float(times[k]),
                            dv1, dv2, sol.tof, sol.t_enc, sol.miss, 0, source="primer start",
                            extra={"primer_max": float(mag[k])}))
    return out


def primer_polished(st: Setup, pool: list, best: Solution | None, info: dict) -> Solution | None:
    """``best``, or the cheapest polish (within ``st.tof_max``) of the primer starts (:func:`primer_starts`)
    of ``best`` and of the cheapest one-impulse design of ``pool`` when one beats it; counts the starts in
    ``info['primer_starts']``."""
    ones = [s for s in pool if s is not None and not s.two]
    seeds = ([best] if best is not None and not best.two else []) + \
        ([min(ones, key=lambda s: s.total_ms)] if ones else [])
    starts = [q for s in {id(s): s for s in seeds}.values() for q in primer_starts(st, s)]
    info["primer_starts"] = info.get("primer_starts", 0) + len(starts)
    pol = [q for q in (polish(st, s) for s in starts) if q is not None and _within(q, st.tof_max)]
    if pol:
        q = min(pol, key=lambda s: s.total_ms)
        if best is None or q.total_ms < best.total_ms - 1e-6:
            q.source = "primer polish"
            return q
    return best


def midcourse_designs(st: Setup, dv1, tof: float, t2s, dv2s=None, max_iter: int = 10, t_enc: float | None = None) -> list:
    """Two-impulse designs that keep the first impulse ``dv1`` (model velocity, propagation axes) and the TOF
    ``tof`` (model time), with a second impulse at each absolute model time of ``t2s`` re-targeting the
    asteroid at the encounter: in a fixed-epoch problem (the ephemeris model) at t_dep + TOF, in the
    free-epoch CR3BP at the given track time ``t_enc`` (required there, refused in a fixed-epoch problem: the
    departure epoch then follows as t_enc - TOF). Newton on dv2 alone,
    dv2 <- dv2 - Phi_rv(tf, t2)^-1 (r_sc(tf) - r_ast(t_enc)), from ``dv2s`` (one start per t2; zero
    without), until the miss is below ``st.tol``. Returns the converged Solutions within ``st.dv_max_ms``
    (source "midcourse"), polish starts. Two uses (issue 32, design reference): the mid-course correction a
    CR3BP design flown in the n-body model needs - where the polish of the mapped CR3BP impulses does not
    converge, the reference's ephemeris designs have two impulses at the CR3BP TOF (2001 WN5 L1 departure 6:
    7.18 m/s from a 2.54-m/s CR3BP design), which the stage's 60-evaluation GA did not find - and, in the
    CR3BP, two-impulse designs from grid trajectories where nothing else converged (:func:`grid_midcourse`)."""
    if st.free_epoch and t_enc is None:
        raise ValueError("midcourse_designs: a free-epoch problem needs t_enc (a fixed-epoch problem has it from "
                         "the TOF)")
    if not st.free_epoch and t_enc is not None:
        raise ValueError("midcourse_designs: in a fixed-epoch problem the encounter follows from the TOF; no t_enc")
    D = st.dynamics()
    tf = st.t0 + tof
    if not st.free_epoch:
        t_enc = st.t_dep_fixed + tof * st.time_scale
    P, _ = hermite(st.ast_t, st.ast_X, st.ast_V, t_enc)
    out = []
    for j, t2 in enumerate(t2s):
        if not (st.t0 < t2 < tf):
            continue
        dv2 = np.zeros(3) if dv2s is None else np.array(dv2s[j], dtype=float)
        for it in range(int(max_iter)):
            sf, _, Phi2, _, status = dc.fly(D, np.asarray(dv1, dtype=float), t2, dv2, True, tf, True)
            c = sf[:3] - P
            miss = float(np.linalg.norm(c))
            if status != 0 or not np.isfinite(miss):
                break
            if miss < st.tol:
                m1 = float(np.linalg.norm(dv1) / st.dv_unit)
                m2 = float(np.linalg.norm(dv2) / st.dv_unit)
                if m1 + m2 <= st.dv_max_ms + 1e-9:
                    out.append(Solution(True, True, m1, m2, float(t2), np.asarray(dv1, dtype=float).copy(),
                                        dv2.copy(), float(tof), float(t_enc), miss, it, source="midcourse"))
                break
            try:
                dv2 = dv2 - np.linalg.solve(Phi2[:3, 3:6], c)
            except np.linalg.LinAlgError:
                break
    return out


def fibonacci_directions(n: int) -> np.ndarray:
    """``n`` unit vectors spread evenly over the sphere (a Fibonacci lattice), propagation-frame axes."""
    k = np.arange(n) + 0.5
    z = 1.0 - 2.0 * k / n
    phi = np.pi * (1.0 + 5.0 ** 0.5) * k
    r = np.sqrt(1.0 - z * z)
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)


def grid_one_impulse(st: Setup, n_dirs: int, mags_ms, n_best: int) -> tuple[list, int]:
    """One-impulse corrector runs started from the departure impulses of a grid whose trajectories pass
    closest to the asteroid's track: ``n_dirs`` directions (:func:`fibonacci_directions`) times the
    magnitudes ``mags_ms`` (m/s; those above the ceiling are skipped) are flown to the TOF ceiling, their
    closest approach to the track is found as the free-epoch corrector's own re-selection finds it
    (``corrector.closest_on_track``; the CR3BP, where the encounter epoch is free - in a fixed-epoch model
    the closest approach would not rank the starts, so the function refuses one), and
    the ``n_best`` closest start the corrector at their magnitude, direction and TOF. Returns (converged
    solutions, grid trajectories ranked).

    Why (issue 33): the scan and the GA start every correction along the departure's unstable direction (or
    four directions tilted 0.2 rad from it), and a family of flybys whose impulse points elsewhere is never
    reached from there. An independent search (``neoflyby.diagnostics.independent_search``: own dynamics,
    scipy DOP853, a grid of impulses and an SQP) found 2010 XC15 from L1 at 7.1 m/s (departure 6) and 12.0
    m/s (departure 7; the study lists it at about 12 m/s) where the stage declared every candidate of the
    pair infeasible."""
    (sols,), n = grid_one_impulse_caps([st], n_dirs, mags_ms, n_best)
    return sols, n


def _one_per_family(st: Setup, trials: list, n_best: int) -> list:
    """The ``n_best`` grid trials (dmin, |dv1| m/s, direction, TOF, asteroid time; sorted by dmin) that start
    the corrector: the ``n_best // 2`` closest, then the closest of each family not yet started - a family is
    a (TOF, encounter epoch) cell of :data:`BASIN_DAYS` days, the cell in which :func:`basins` groups polish
    starts - then the next closest of any. The closest half keeps a family's second and third start (one
    start of a family can fail where the next converges: the test configuration's 1997 XF11 L2 departure 1
    has no design with one start per family, 81.4 m/s with this rule).
    Starts of one family converge to one design, so ranking by closeness alone spends every start on the
    family passing nearest: 2001 WN5 L1 departure 2 (design reference), whose 150 x 11 grid's 20 closest
    trajectories at the 130-d cap all meet the track within 18 d and polish to 51.5 m/s, while the 127-d
    family of the 8.33-m/s design ranks 21st. (On the reference's 11 rows the stage's default grid missed,
    one start per cell of 2, 5 and 10 days recovered 7, 7 and 5; on the whole 551-candidate sample the 2-day
    rule gave 98.7 % recall and no pair lost.)"""
    w = BASIN_DAYS
    n_close = n_best // 2
    keep, rest, seen = [], [], set()
    for i, t in enumerate(trials):
        key = (round(t[3] * st.time_scale / st.track_day / w), round(t[4] / st.track_day / w))
        if i >= n_close and key in seen:
            rest.append(t)
            continue
        seen.add(key)
        keep.append(t)
        if len(keep) == n_best:
            return keep
    return keep + rest[:n_best - len(keep)]


GRID_CACHE_MB = 512.0   # grid flights kept per process (least recently used dropped first): the stage's grid is
                        # 600 x 301 samples, 8.7 MB per departure point (18 points: 156 MB); the design
                        # reference's 400 x 11 grid 64 MB per point
_GRID_FLIGHTS: OrderedDict = OrderedDict()


def _flight_key(st: Setup, atol, dirs: np.ndarray, mags: list, t_max: float) -> tuple:
    """What a grid flight depends on: the model, its context (DE421 tables by their layout record and size;
    frame matrix, bodies, GMs and parameters by value), the departure (t0, s0), the tolerances, the samples
    (t_max, n_sc), the velocity unit and the impulses (directions, magnitudes) - not the asteroid."""
    ctx = st.ctx
    tables = hashlib.sha256(np.ascontiguousarray(ctx[0]).tobytes()).hexdigest() + repr(np.shape(ctx[1]))
    return (int(st.model), tables, tuple(np.ascontiguousarray(c).tobytes() for c in ctx[3:]), float(st.t0),
            np.asarray(st.s0, dtype=float).tobytes(), float(st.rtol), np.asarray(atol, dtype=float).tobytes(),
            float(t_max), int(st.n_sc), float(st.dv_unit), np.ascontiguousarray(dirs).tobytes(),
            np.asarray(mags, dtype=float).tobytes())


def grid_flights(st: Setup, dirs: np.ndarray, mags: list, t_max: float) -> np.ndarray:
    """The grid trajectories of :func:`grid_one_impulse_caps` (``corrector.grid_flight`` of the impulse
    ``d * (m * st.dv_unit)`` - model velocity units, the model's frame (CR3BP: synodic, non-dimensional) - for
    every magnitude ``m`` of ``mags`` (m/s), then every unit direction ``d`` of ``dirs``, from the departure
    of ``st`` to model time ``t_max`` on ``st.n_sc`` samples), shape (len(mags) * len(dirs), n_sc, 6), model
    units (positions, velocities). A grid trajectory depends on the departure point, not on the asteroid, so every
    candidate of one departure point ranks the same flights (2019 run: about 26 searched candidates on each
    of the 18 points, about 3 per point in each of the 8 batch jobs): they are flown once per process and kept
    (:data:`GRID_CACHE_MB`; the key, :func:`_flight_key`, holds everything the flight depends on, so a kept
    array is bit-identical to a fresh flight). The array is shared, so it is read-only."""
    atol = st.atol[:6]
    key = _flight_key(st, atol, dirs, mags, t_max)
    Y = _GRID_FLIGHTS.get(key)
    if Y is not None:
        _GRID_FLIGHTS.move_to_end(key)
        return Y
    D = st.dynamics(atol)
    Y = np.empty((len(mags) * len(dirs), int(st.n_sc), 6))
    i = 0
    for m in mags:
        for d in dirs:
            Y[i] = dc.grid_flight(D, d * (m * st.dv_unit), t_max, int(st.n_sc))
            i += 1
    Y.setflags(write=False)
    _GRID_FLIGHTS[key] = Y
    while sum(v.nbytes for v in _GRID_FLIGHTS.values()) > GRID_CACHE_MB * 1e6 and len(_GRID_FLIGHTS) > 1:
        _GRID_FLIGHTS.popitem(last=False)
    return Y


def grid_one_impulse_caps(setups: list, n_dirs: int, mags_ms, n_best: int, picks: list | None = None) -> tuple[list, int]:
    """:func:`grid_one_impulse` for several TOF limits at once: ``setups`` differ only in ``tof_max`` (model
    time; e.g. ``dataclasses.replace(st, tof_max=...)``). Each grid trajectory is flown once per process and
    departure point, to the longest limit (:func:`grid_flights`), and ranked per limit over its prefix
    (``corrector.closest_on_flight_caps``; with one setup exactly :func:`grid_one_impulse`'s ranking); the
    ``n_best`` closest of each limit start the corrector in that limit's setup. Returns (one list of converged
    solutions per setup, grid trajectories ranked); ``picks``, a list, receives per setup the started trials
    (closest distance, |dv1| m/s, unit direction, TOF model time and track time of the closest approach)."""
    st = setups[0]
    if not st.free_epoch:
        raise ValueError("grid_one_impulse: the grid starts rank by the closest approach to the track, which "
                         "needs a free encounter epoch (the CR3BP search)")
    if any(s.t0 != st.t0 or s.dv_max_ms != st.dv_max_ms or s.n_sc != st.n_sc for s in setups):
        raise ValueError("grid_one_impulse_caps: the setups must differ only in tof_max")
    order = np.argsort([s.tof_max for s in setups], kind="stable")
    caps = np.array([st.t0 + setups[i].tof_max for i in order])
    T = st.track()
    trials = [[] for _ in setups]
    dirs = fibonacci_directions(int(n_dirs))
    mags = [m for m in mags_ms if not m > st.dv_max_ms + 1e-9]
    Y = grid_flights(st, dirs, mags, float(caps[-1]))
    n = 0
    for m in mags:
        for d in dirs:
            tsc, tast, dmin = dc.closest_on_flight_caps(Y[n], st.t0, caps, T)
            n += 1
            for k, i in enumerate(order):
                trials[i].append((float(dmin[k]), float(m), d, float(tsc[k] - st.t0), float(tast[k])))
    out = []
    for sc, tr in zip(setups, trials):
        tr.sort(key=lambda x: x[0])
        sols = []
        started = _one_per_family(st, tr, int(n_best))
        if picks is not None:
            picks.append(started)
        for _, m, d, tof, _ in started:
            e, th = dc.angles_of(d)
            sol = solve_fixed(sc, m, False, 0.0, 0.0, guess=(e, th, 0.0, 0.0, max(tof, 1e-6)))
            if sol.ok and sol.total_ms <= sc.dv_max_ms + 1e-9 and _within(sol, sc.tof_max):
                sol.source = "grid"
                sols.append(sol)
        out.append(sols)
    return out, n


@dataclass(frozen=True)
class Effort:
    """How hard the per-candidate search looks (01 section 4.1): the GA's ``pop_size`` and ``n_gen``, the
    one-impulse scan's magnitude step ``one_impulse_step_ms`` (m/s), whether to ``polish`` (SLSQP) and from how
    many ``polish_basins``, the tilted one-impulse starts' angle ``tilt_rad`` (rad; 0: none) and the ``grid``
    starts (directions, magnitudes m/s, best per TOF cap; None: none). Built once per rule from the config
    (:meth:`of`)."""

    pop_size: int
    n_gen: int
    one_impulse_step_ms: float
    polish: bool = True
    polish_basins: int = 1
    tilt_rad: float = 0.0
    grid: tuple | None = None

    @classmethod
    def of(cls, p: dict, model: dict | None = None, grid: bool = True) -> "Effort":
        """From the ``impulsive`` settings ``p``; with the ``ephemeris_model`` section ``model``, its GA size and
        tilt (the ephemeris-model search); ``grid`` False: no grid starts."""
        m = model if model is not None else p
        g = (p["grid_directions"], p["grid_magnitudes_ms"], p["grid_best"]) if grid else None
        return cls(m["ga_pop_size"], m["ga_n_gen"], p["one_impulse_step_ms"], p["polish"], p["polish_basins"],
                   m["polish_tilt_rad"], g)


def design(st: Setup, effort: Effort, seed: int, seeds=None):
    """Full per-candidate search with the ``effort`` of :class:`Effort`. Returns (best Solution or None, info
    dict).

    The polish starts from the one-impulse minimum and from the cheapest converged GA individual of each of
    the ``effort.polish_basins`` cheapest basins (:func:`basins`; 1 = the GA's best only). On the 2019 catalogue
    the single-start polish left Apophis L2 departure 2 at 50.55 m/s where a ten-times wider search finds
    0.51 m/s; the basin starts reach 0.51 m/s from the same GA population
    (``neoflyby.diagnostics.search_completeness``).

    With ``effort.tilt_rad`` > 0, a candidate that has any solution also gets the one-impulse minima from four
    tilted directions (:func:`tilted_one_impulse`) as polish starts: the search for optimality is spent only
    where the search for feasibility succeeded (1997 XF11 L1 departure 3: 9.37 -> 0.24 m/s; the scan of
    the unstable direction alone never starts in that family).

    ``effort.grid`` = (directions, magnitudes m/s, best): the grid starts of :func:`grid_one_impulse`, for
    every candidate, their solutions polish starts too; None or 0 directions: off."""
    (best, info), = design_levels(st, effort, seed, seeds)
    return best, info


def _within(sol: Solution, tof_max: float) -> bool:
    return sol.tof <= tof_max * (1.0 + 1e-9)


def _best_of(cands: list, one):
    """The cheapest of ``cands``; the one-impulse minimum ``one`` wins a tie (fewer impulses)."""
    best = min(cands, key=lambda s: s.total_ms)
    if one is not None and best is not one and one.total_ms <= best.total_ms:
        best = one
    return best


def _polished(st: Setup, starts: list, best: Solution | None, info: dict) -> Solution | None:
    """The cheapest SLSQP polish (:func:`polish`) of ``starts`` within ``st.tof_max`` if it beats ``best``
    (gain in ``info``; NaN when there was no ``best``), else ``best``."""
    pol = [p for p in (polish(st, s) for s in starts) if p is not None and _within(p, st.tof_max)]
    if pol:
        p = min(pol, key=lambda s: s.total_ms)
        if best is None or p.total_ms < best.total_ms - 1e-6:
            info["polish_gain_ms"] = (best.total_ms - p.total_ms) if best is not None else np.nan
            return p
    return best


MIDCOURSE_FRACTIONS = (0.3, 0.5, 0.7)   # of the TOF: where a re-targeting second impulse is tried
MIDCOURSE_START_FACTOR = 3.0            # mid-course re-targetings up to this x the ceiling start a polish


def grid_midcourse(st: Setup, started: list, polish_starts: bool = True) -> list:
    """Two-impulse designs from the grid trajectories that started the one-impulse corrector (``started``: the
    trials of :func:`grid_one_impulse_caps` at the ceiling): each keeps its grid impulse and re-targets the
    track point of its closest approach, at the same TOF, with a second impulse at each of
    :data:`MIDCOURSE_FRACTIONS` of it (:func:`midcourse_designs`). For a candidate where nothing else
    converged. Why (issue 32 point 1, issue 33): the design reference's 2007 VF8 L2 departure 7 (58.77 m/s,
    36.77 + 21.99 at 53.6 d) and 2016 AJ193 L1 departure 7 (61.45 m/s) have no one-impulse design within the
    ceiling and the stage's GA converged nowhere there, so no start existed; the independent two-impulse
    search (``neoflyby.diagnostics.independent_two_impulse``: its own dynamics, scipy's DOP853 and SLSQP, no
    stage code) found both from exactly such mid-course re-targetings of its closest grid trajectories.

    A re-targeting dearer than the ceiling but within :data:`MIDCOURSE_START_FACTOR` times it is not a design
    but still a start: its SLSQP polish (:func:`polish`: both impulses, their epoch, the TOF and the encounter
    epoch free) is kept when it ends within the ceiling and the TOF limit. Why (issue 33): the independent
    two-impulse search found 2011 LJ19 L2 departure 4 at 98.94 m/s (38.22 + 60.73 at 79.9 d, 122.1 d) where
    the stage had nothing below its 100-m/s ceiling; every re-targeting of the stage was dearer than the
    ceiling and was dropped before a polish. Polished, the 17th cheapest of its 27 (184.5 m/s) ends at the
    independent optimum (98.94 m/s), so the starts are not cut to the cheapest few; 3x covers the dearest
    start that reached a design on the sample measured (``tests/benchmarks/midcourse_starts.py``).
    ``polish_starts`` False (``impulsive.polish`` off): the re-targetings above the ceiling are dropped."""
    wide = replace(st, dv_max_ms=MIDCOURSE_START_FACTOR * st.dv_max_ms)
    out = []
    for _, m, d, tof, t_ast in started:      # (a t2 outside (t0, t0 + tof) is skipped by midcourse_designs)
        t2s = [st.t0 + f * tof for f in MIDCOURSE_FRACTIONS]
        for sol in midcourse_designs(wide, d * (m * st.dv_unit), tof, t2s, t_enc=t_ast):
            if sol.total_ms <= st.dv_max_ms + 1e-9:
                if _within(sol, st.tof_max):
                    out.append(sol)
                continue
            if not polish_starts:
                continue
            pol = polish(st, sol)      # (None unless within the ceiling; the TOF limit is its bound)
            if pol is not None and _within(pol, st.tof_max):
                pol.source = "midcourse polish"
                out.append(pol)
    return out


def design_levels(st: Setup, effort: Effort, seed: int, seeds=None, tof_levels=()) -> list:
    """The search of :func:`design` once, to the ceiling of ``st`` (its ``dv_max_ms`` and ``tof_max``), and
    the cheapest design under each TOF level: a list of (best Solution or None, info dict), one per level of
    ``tof_levels`` (model time units, each <= ``st.tof_max``) and last the ceiling's own.

    The dV budget is a filter over this search (issue 32 point 2): the GA box, the one-impulse scan and the
    polish all reach the ceiling, so the cheapest design found is the same whatever budget then selects it.
    A TOF limit shorter than the ceiling is not a filter of the ceiling's best alone - a cheaper design with a
    longer TOF hides the dearer short one - so each level gets its own minimum from the same search: the
    converged GA individuals and one-impulse minima whose TOF is within the level, the one-impulse minimum
    of the corrector capped at the level, and the polish (TOF bounded by the level) from the cheapest basins
    within it and from the next longer level's best. Levels are solved longest first; a level whose longer
    neighbour's best already fits reuses it and its record (no work). Last, a cheaper design of a shorter
    level replaces a longer level's (it satisfies the longer limit too), so the cheapest dV never rises with
    the limit. Every returned design is within its level. ``effort.grid``: the grid starts of :func:`design` (at the
    ceiling; their solutions join the pool the levels draw from). When nothing converged at the ceiling but a
    level's own grid ranking did, the levels are still solved and the ceiling gets the cheapest of theirs (not
    polished at the ceiling); when neither converged, every entry is (None, info)."""
    t0 = _time.perf_counter()
    one_impulse_step_ms, do_polish, polish_basins = effort.one_impulse_step_ms, effort.polish, effort.polish_basins
    tilt_rad, grid = effort.tilt_rad, effort.grid
    ga, n_eval, converged = ga_search(st, effort.pop_size, effort.n_gen, seed, seeds)
    one = one_impulse_min(st, one_impulse_step_ms)
    starts = basins(st, converged)[:max(1, int(polish_basins))] if converged else []
    cands = [s for s in (ga, one) if s is not None] + [s for s in starts if s is not ga]
    if cands and tilt_rad > 0.0:
        cands += tilted_one_impulse(st, one_impulse_step_ms, tilt_rad)
    levels = sorted({float(x) for x in tof_levels}, reverse=True)
    grid_at = {}
    if grid is not None and int(grid[0]) > 0:
        # one flight per grid trajectory, ranked at the ceiling and at every level over its prefix: a level's
        # own closest trajectories reach families the ceiling's ranking passes over (2001 WN5 L1 departure 2:
        # 8.33 m/s at 127 d from the 130-d ranking, 51.5 m/s from the ceiling's alone; design reference)
        setups = [st] + [replace(st, tof_max=level) for level in levels]
        picks = []
        per_cap, _ = grid_one_impulse_caps(setups, int(grid[0]), grid[1], int(grid[2]), picks)
        cands += per_cap[0]
        grid_at = dict(zip(levels, per_cap[1:]))
        if not cands:       # (a level's own grid solutions do not count here: the mid-course designs run too)
            cands += grid_midcourse(st, picks[0], do_polish)
    info = {"n_eval": n_eval, "ga_total_ms": ga.total_ms if ga else np.nan,
            "one_impulse_ms": one.total_ms if one else np.nan, "polish_gain_ms": 0.0, "polish_starts": len(cands)}
    if not cands and not any(grid_at.values()):
        info["solve_wall_s"] = _time.perf_counter() - t0
        return [(None, dict(info)) for _ in range(len(tof_levels) + 1)]
    # nothing at the ceiling but a level's own grid ranking converged: the levels still run (their designs are
    # carried up to the ceiling below), where before every level was returned empty (issue 33)
    best = _best_of(cands, one) if cands else None
    if do_polish and cands:
        best = primer_polished(st, cands, _polished(st, cands, best, info), info)
    info["solve_wall_s"] = _time.perf_counter() - t0
    solved = {float(st.tof_max): (best, info)}
    pool = cands + ([best] if best is not None else [])
    above, above_info = best, info
    for level in levels:
        t1 = _time.perf_counter()
        g_l = grid_at.get(level, [])
        if above is not None and _within(above, level) and not any(g.total_ms < above.total_ms - 1e-9 for g in g_l):
            solved[level] = (above, above_info)   # the same design and record: the same row-memo key downstream
            continue
        lv = dict(info, polish_gain_ms=0.0, polish_starts=0, primer_starts=0)
        sl = replace(st, tof_max=level)
        one_l = one_impulse_min(sl, one_impulse_step_ms)
        fit = [s for s in pool + converged if _within(s, level)]
        starts_l = basins(sl, [s for s in converged if _within(s, level)])[:max(1, int(polish_basins))]
        lc = ([one_l] if one_l is not None else []) + [s for s in fit if s.source != "ga"] + starts_l + g_l
        pol_starts = lc + ([above] if above is not None else [])
        lv["polish_starts"] = len(pol_starts)
        lv["one_impulse_ms"] = one_l.total_ms if one_l else np.nan
        b = _best_of(lc, one_l) if lc else None
        if do_polish:
            b = primer_polished(sl, lc, _polished(sl, pol_starts, b, lv), lv)
        lv["solve_wall_s"] = _time.perf_counter() - t1
        solved[level] = (b, lv)
        if b is not None:
            pool.append(b)
        above, above_info = b, lv
    # a longer limit admits every design of a shorter one: carry the cheaper design up, so the cheapest design
    # never rises with the limit (a shorter level's capped search can find one the longer level's missed)
    prev = None
    for level in sorted(solved):
        cur = solved[level]
        if prev is not None and prev[0] is not None and (cur[0] is None or prev[0].total_ms < cur[0].total_ms - 1e-9):
            solved[level] = prev
        prev = solved[level]
    return [solved[float(x)] for x in tof_levels] + [solved[float(st.tof_max)]]
