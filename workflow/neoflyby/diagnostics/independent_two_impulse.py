"""Two-impulse flybys for the independent search (issue 33; study 01 section 4.1): the same independence, a second impulse.

:mod:`.independent_search` finds single-impulse flybys only, so a stage or reference row whose design has two
impulses (2007 VF8 L2 departure 7, 2016 AJ193 L1 departure 7 of the design reference) has no independent
check there. This module adds one, with the same model, frame, track and integrator as that module (the
Sun-EMB CR3BP right-hand side written there, scipy's DOP853, the DE421 synodic track through scipy's cubic
Hermite spline) and none of the stage's code (no compiled propagator, corrector, GA, SLSQP polish or primer
vector):

* **Problem**: leave the halo departure state with dv1, fly f2 * tau, add dv2, fly the rest of tau and meet
  the asteroid's track point at t_enc; minimise |dv1| + |dv2| (each norm smoothed by 1e-3 m/s so the
  objective is differentiable where an impulse vanishes). Unknowns x = (dv1 m/s (3), f2, dv2 m/s (3), tau
  days, t_enc offset days); bounds 0.02 <= f2 <= 0.98, 1 d <= tau <= the TOF limit, the offset within the
  track and within +-40 d of the start's epoch. Feasible: miss < 1 km after a re-propagation at rtol 1e-12, |dv1| + |dv2| <= the ceiling.
* **Starts** (mid-course re-targeting): the coarse grid of :func:`.independent_search.coarse` (departure
  impulses flown for the TOF limit, their closest approach to the track); from each of the ``--starts``
  closest trajectories and the closest of each impulse magnitude, and each mid-course fraction f2 of its
  flight time, the dv2 that meets the track point of its closest approach at the same epoch (Newton on the
  three components of dv2 with a finite-difference Jacobian, all starts together).
* **Check in the stage's model**: a feasible design is also flown by the stage's own re-propagation and track
  (:func:`.independent_search.stage_model_miss`, which flies both impulses): a small miss there
  means the stage's model has the flyby, so a stage verdict of infeasible is a miss of its search.
* **Local solve**: scipy's SLSQP on the problem above from each start (the flyby constraint in units of
  1,000 km, its Jacobian by forward differences in dv1, f2, dv2 and tau - eight extra trajectories per
  evaluation, flown together - and the track's rate for t_enc).

    python -m neoflyby.diagnostics.independent_two_impulse --results RUN/results \\
        --rows "2007 VF8:L2:7" "2016 AJ193:L1:7" [--starts 12] [--fractions 0.3 0.5 0.7] [--out FILE.csv]
    python -m neoflyby.diagnostics.independent_two_impulse --results RUN/results --sample 100 --out FILE.csv

``--fly SPEC ...`` flies instead the stage's own designs of those candidates (their stored synodic impulses,
second-impulse epoch, TOF and encounter epoch; every row feasible to the ceiling) through this module's model
and track, and prints the miss at the encounter: a design the independent search does not find but that
meets the asteroid here exists in a model that shares no code with the stage (a miss of the independent
search's starts, not a stage artefact).

    python -m neoflyby.diagnostics.independent_two_impulse --results RUN/results --fly "2005 LW3:L2:0"

``--sample N`` adds the first N candidates of the seeded infeasible sample the one-impulse search draws
(:func:`.independent_search.pick` with its defaults: the same candidates for both searches of one run), and
the summary counts the candidates each side finds feasible.

Units: m/s, days, km; synodic frame of :mod:`.independent_search`; epochs TDB Julian dates.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pandas as pd
from scipy.integrate import solve_ivp
from scipy.optimize import minimize

from . import independent_search as I
from ..artifacts import PLAN_KEYS
from . import parser
from ..config import load_config
from ..constants import GM_EMB, GM_SUN

C_SCALE_KM = 1000.0     # the flyby constraint's unit in the local solve (km)
SMOOTH_MS = 1e-3        # smoothing of each impulse norm in the objective (m/s)


def fly_two(mu: float, s0: np.ndarray, dv1: np.ndarray, f2: np.ndarray, dv2: np.ndarray, tau: np.ndarray,
            rtol: float) -> np.ndarray:
    """Final states (N, 6) of N two-impulse flights from the synodic state s0 (non-dimensional): dv1 (N, 3) at
    departure, dv2 (N, 3) after f2 * tau, arrival after tau (N,) non-dimensional time; one vectorised system
    per leg, each trajectory in its own normalised time."""
    n = len(dv1)
    y = np.repeat(s0[None, :], n, axis=0)
    y[:, 3:] += dv1
    for k, scale in enumerate((f2 * tau, (1.0 - f2) * tau)):
        if k == 1:
            y[:, 3:] += dv2
        r = solve_ivp(I.rhs(mu, np.asarray(scale, float)), (0.0, 1.0), y.ravel(), method="DOP853", rtol=rtol,
                      atol=rtol * 1e-3)
        if not r.success:
            raise RuntimeError(f"propagation failed: {r.message}")
        y = r.y[:, -1].reshape(n, 6)
    return y


class Leg(NamedTuple):
    """A candidate's fixed data: departure state (non-dimensional synodic), track, units, the TOF limit (days)
    and the propagation's rtol."""

    s0: np.ndarray
    track: I.Track
    u: I.Units
    tof_max_d: float
    rtol: float = 1e-10


def constraint(leg: Leg, X: np.ndarray, t_enc0, jac: bool = False, cols=range(8)):
    """The flyby constraint (N, 3), units of :data:`C_SCALE_KM`, of the unknowns X (N, 9) of the module docstring
    (t_enc = t_enc0 + X[:, 8], t_enc0 a TDB JD or one per row); with ``jac`` also its Jacobian (N, 3, 9): the
    columns ``cols`` (of the first eight) by forward differences of steps :data:`FD`, the t_enc column from the
    track's rate, the other columns zero; all flights in one system."""
    n = len(X)
    cols = list(cols) if jac else []
    te0 = np.broadcast_to(np.asarray(t_enc0, float), (n,))
    Xs = np.concatenate([X] + [X + FD[j] * np.eye(9)[j] for j in cols])
    kms = 1e-3 / leg.u.V
    S = fly_two(leg.u.mu, leg.s0, Xs[:, 0:3] * kms, Xs[:, 3], Xs[:, 4:7] * kms, Xs[:, 7] / leg.u.T_d, leg.rtol)
    te = np.tile(te0, 1 + len(cols)) + Xs[:, 8]
    c_all = (S[:, :3] - leg.track(te)) * (leg.u.L / C_SCALE_KM)
    c = c_all[:n]
    if not jac:
        return c
    J = np.zeros((n, 3, 9))
    for k, j in enumerate(cols):
        J[:, :, j] = (c_all[(k + 1) * n:(k + 2) * n] - c) / FD[j]
    J[:, :, 8] = -leg.track.rate(te[:n]) * (leg.u.L / C_SCALE_KM)
    return c, J


FD = np.array([1e-3, 1e-3, 1e-3, 1e-5, 1e-3, 1e-3, 1e-3, 1e-4, 0.0])   # m/s, -, m/s, days (t_enc analytic)


def midcourse_starts(leg: Leg, coarse_rows: pd.DataFrame, fractions, newton: int = 12) -> pd.DataFrame:
    """Two-impulse starts: per coarse trajectory (dv1, closest approach tau and t_enc) and fraction f2, the dv2
    that meets the track at that epoch with tau held (Newton on dv2 from zero, all starts together, each step
    at most 50 m/s and halved until it shrinks the miss). Returns
    the starts: columns x0..x8 (the scaled unknowns), t_enc0 (TDB JD), miss_km after the Newton and dv_sum_ms
    (|dv1| + |dv2|, m/s)."""
    u = leg.u
    rows = []
    for f in fractions:
        for _, r in coarse_rows.iterrows():
            dv1 = np.array([r["dvx"], r["dvy"], r["dvz"]]) * u.V * 1e3
            rows.append([*dv1, f, 0.0, 0.0, 0.0, r["tau_d"], 0.0, r["t_enc_jd"]])
    A = np.array(rows, float)
    X, te0 = A[:, :9].copy(), A[:, 9]
    c = constraint(leg, X, te0)
    for _ in range(newton):
        _, J = constraint(leg, X, te0, jac=True, cols=range(4, 7))
        step = -np.einsum("nij,nj->ni", np.linalg.pinv(J[:, :, 4:7]), c)
        step *= np.minimum(1.0, 50.0 / np.maximum(np.linalg.norm(step, axis=1), 1e-12))[:, None]  # <= 50 m/s a step
        # backtracking per start: a step that does not shrink the miss is halved, up to five times
        todo = np.ones(len(X), bool)
        for _ in range(6):
            trial = X.copy()
            trial[todo, 4:7] += step[todo]
            ct = constraint(leg, trial[todo], te0[todo])
            better = np.linalg.norm(ct, axis=1) < np.linalg.norm(c[todo], axis=1)
            idx = np.nonzero(todo)[0]
            X[idx[better]] = trial[idx[better]]
            c[idx[better]] = ct[better]
            todo[idx[better]] = False
            step[todo] *= 0.5
            if not todo.any():
                break
    out = pd.DataFrame(X, columns=[f"x{k}" for k in range(9)])
    out["t_enc0"] = te0
    out["miss_km"] = np.linalg.norm(c, axis=1) * C_SCALE_KM
    out["dv_sum_ms"] = np.linalg.norm(X[:, 0:3], axis=1) + np.linalg.norm(X[:, 4:7], axis=1)
    return out


def _objective(x):
    a, b = x[0:3], x[4:7]
    na, nb = np.sqrt(a @ a + SMOOTH_MS ** 2), np.sqrt(b @ b + SMOOTH_MS ** 2)
    g = np.zeros(9)
    g[0:3], g[4:7] = a / na, b / nb
    return na + nb, g


def local_solve(leg: Leg, x0: np.ndarray, t_enc0: float, ceiling_ms: float, max_iter: int = 80) -> dict:
    """SLSQP of the module docstring from one start (scaled unknowns x0 (9,), encounter epoch t_enc0 JD); the
    final iterate re-propagated at rtol 1e-12: dict with dv1_ms, dv2_ms, dv_ms (sum), t_dv2_days, tof_days,
    t_enc_jd, miss_km, the impulse vectors (m/s, synodic axes) and SLSQP's status."""
    lo_te, hi_te = leg.track.t[0] - t_enc0, leg.track.t[-1] - t_enc0
    bounds = [(-ceiling_ms, ceiling_ms)] * 3 + [(0.02, 0.98)] + [(-ceiling_ms, ceiling_ms)] * 3 + \
        [(1.0, leg.tof_max_d), (max(lo_te, -40.0), min(hi_te, 40.0))]
    cache = {}

    def cj(x):
        k = x.tobytes()
        if k not in cache:
            c, J = constraint(leg, x[None, :], t_enc0, jac=True)
            cache.clear()
            cache[k] = (c[0], J[0])
        return cache[k]

    x0 = np.clip(x0, [b[0] for b in bounds], [b[1] for b in bounds])
    res = minimize(lambda x: _objective(x)[0], x0, jac=lambda x: _objective(x)[1], method="SLSQP", bounds=bounds,
                   constraints=[{"type": "eq", "fun": lambda x: cj(x)[0], "jac": lambda x: cj(x)[1]}],
                   options={"maxiter": max_iter, "ftol": 1e-10})
    x = res.x
    fine = leg._replace(rtol=1e-12)
    c = constraint(fine, x[None, :], t_enc0)[0]
    dv1, dv2 = x[0:3], x[4:7]
    return {"dv1_ms": float(np.linalg.norm(dv1)), "dv2_ms": float(np.linalg.norm(dv2)),
            "dv_ms": float(np.linalg.norm(dv1) + np.linalg.norm(dv2)), "t_dv2_days": float(x[3] * x[7]),
            "tof_days": float(x[7]), "t_enc_jd": float(t_enc0 + x[8]), "miss_km": float(np.linalg.norm(c) * C_SCALE_KM),
            **{f"dv1_syn_{a}_ms": float(v) for a, v in zip("xyz", dv1)},
            **{f"dv2_syn_{a}_ms": float(v) for a, v in zip("xyz", dv2)}, "slsqp_status": int(res.status)}


class Search(NamedTuple):
    """Effort of one candidate's two-impulse search: coarse grid directions (n, 3) and magnitudes (m/s), the
    coarse trajectories refined (closest), the mid-course fractions, the dV ceiling (m/s), the TOF limit
    (days), the feasibility miss (km) and the starts' miss below which SLSQP starts from them (km)."""

    dirs: np.ndarray
    mags_ms: list
    n_coarse: int
    fractions: tuple
    ceiling_ms: float
    tof_max_d: float
    miss_max_km: float
    start_miss_km: float = 1e5


def solve_candidate(leg: Leg, search: Search) -> dict:
    """The cheapest feasible two-impulse flyby of one candidate by the search of the module docstring, or the
    closest result when none (``feasible`` False), with the counts of starts, of those given to SLSQP (the
    starts within ``start_miss_km`` and three times the ceiling) and of solves whose propagation failed."""
    g = I.coarse(leg.s0, leg.track, leg.u, search.dirs, search.mags_ms, search.tof_max_d)
    pick = pd.concat([g.nsmallest(search.n_coarse, "dist_nd"),
                      g.loc[g.groupby(g["dv_ms"].round(3))["dist_nd"].idxmin()]]).drop_duplicates()
    starts = midcourse_starts(leg, pick, search.fractions)
    usable = starts[(starts["miss_km"] < search.start_miss_km) & (starts["dv_sum_ms"] < 3 * search.ceiling_ms)]
    sols = []
    for _, s in usable.sort_values("dv_sum_ms").iterrows():
        x0 = s[[f"x{k}" for k in range(9)]].to_numpy(float)
        try:
            sols.append(local_solve(leg, x0, float(s["t_enc0"]), search.ceiling_ms))
        except RuntimeError:
            continue
    d = pd.DataFrame(sols)
    out = {"n_starts": len(starts), "n_tried": len(usable), "n_failed": len(usable) - len(sols),
           "coarse_min_dist_km": float(g["dist_nd"].min() * leg.u.L)}
    if d.empty:
        return {**out, "feasible": False}
    ok = d[(d["miss_km"] < search.miss_max_km) & (d["dv_ms"] <= search.ceiling_ms) &
           (d["tof_days"] <= search.tof_max_d + 1e-9)]
    out["n_converged"] = int((d["miss_km"] < search.miss_max_km).sum())
    if len(ok):
        return {**out, "feasible": True, **ok.loc[ok["dv_ms"].idxmin()].to_dict()}
    conv = d[d["miss_km"] < search.miss_max_km]
    r = conv.loc[conv["dv_ms"].idxmin()] if len(conv) else d.loc[d["miss_km"].idxmin()]
    return {**out, "feasible": False, **r.to_dict()}


def fly_stage_design(r, s0: np.ndarray, track: I.Track, u: I.Units, rtol: float = 1e-12) -> float:
    """Miss (km) at the stored encounter epoch of the stage's design ``r`` (a row of the impulsive CR3BP table:
    ``dv1_syn_*_ms``, ``dv2_syn_*_ms`` (m/s, synodic axes), ``t_dv2_days`` (days after departure; NaN for one
    impulse, whose ``dv2`` the stage stores as zero), ``tof_days``, ``encounter_tdb_jd`` (TDB JD)) flown from
    the departure state ``s0`` (non-dimensional synodic) by :func:`fly_two` against ``track``. A second
    impulse outside the flight (t_dv2 <= 0 or >= TOF) is refused, as the stage refuses it."""
    kms = 1e-3 / u.V
    dv1 = np.array([[r["dv1_syn_x_ms"], r["dv1_syn_y_ms"], r["dv1_syn_z_ms"]]], float) * kms
    dv2 = np.array([[r["dv2_syn_x_ms"], r["dv2_syn_y_ms"], r["dv2_syn_z_ms"]]], float) * kms
    two = bool(np.all(np.isfinite(dv2))) and np.isfinite(r["t_dv2_days"])
    if two and not 0.0 < float(r["t_dv2_days"]) < float(r["tof_days"]):
        raise ValueError(f"t_dv2_days = {r['t_dv2_days']} is outside the flight (0, tof_days = {r['tof_days']}): "
                         f"the second impulse is not flown")
    f2 = np.array([float(r["t_dv2_days"]) / float(r["tof_days"]) if two else 0.5])
    S = fly_two(u.mu, s0, dv1, f2, dv2 if two else np.zeros((1, 3)), np.array([float(r["tof_days"]) / u.T_d]), rtol)
    return float(np.linalg.norm(S[0, :3] - track(float(r["encounter_tdb_jd"]))) * u.L)


def candidate_rows(cr: pd.DataFrame, spec: str) -> pd.DataFrame:
    """The impulsive CR3BP rows of the candidate ``spec`` = designation:L-point:departure_index (designation
    by substring), as ``--rows`` and ``--fly`` name them."""
    des, lp, k = spec.rsplit(":", 2)
    return cr[cr["designation"].str.contains(des, regex=False) & (cr["lpoint"] == lp) &
              (cr["departure_index"] == int(k))]


def write_csv_atomic(d: pd.DataFrame, out: Path) -> None:
    """``d`` to ``out`` through ``out.part`` and a rename, so an interrupted write leaves no half file."""
    tmp = Path(f"{out}.part")
    d.to_csv(tmp, index=False)
    tmp.replace(out)


def fly_stage_rows(cr: pd.DataFrame, dep: pd.DataFrame, eph: pd.DataFrame, u: I.Units, specs) -> pd.DataFrame:
    """:func:`fly_stage_design` for every ceiling-feasible row of the candidates ``specs``
    (designation:L-point:departure_index, substring match), one line printed per row."""
    ok = cr["ceiling_feasible"].astype(bool) if "ceiling_feasible" in cr.columns else cr["feasible"].astype(bool)
    out = []
    for spec in specs:
        sel = candidate_rows(cr[ok], spec)
        if sel.empty:
            raise SystemExit(f"--fly {spec!r}: no design feasible to the ceiling in the impulsive CR3BP rows")
        for _, r in sel.iterrows():
            key, lp, k = (r["designation"], float(r["ca_tdb_jd"])), r["lpoint"], int(r["departure_index"])
            miss = fly_stage_design(r, dep.loc[(lp, int(k))][I.DEP].to_numpy(dtype=float), I.track_of(eph, key, u), u)
            out.append({"designation": key[0], "lpoint": lp, "departure_index": int(k),
                        "dv_total_ms": float(r["dv_total_ms"]), "stage_miss_km": float(r["miss_km"]),
                        "independent_miss_km": miss})
            print(f"{key[0]} {lp} dep {k}: stage {r['dv_total_ms']:.2f} m/s ({r['dv1_ms']:.2f} + "
                  f"{r['dv2_ms']:.2f} at {r['t_dv2_days']:.1f} d), TOF {r['tof_days']:.2f} d, {r['source']}; "
                  f"stage miss {r['miss_km']:.3f} km, flown here {miss:.3f} km", flush=True)
    return pd.DataFrame(out)


def main(argv=None) -> int:
    from threadpoolctl import threadpool_limits

    ap = parser(__doc__)
    ap.add_argument("--rows", nargs="+", default=[], help="designation:L-point:departure_index (substring match)")
    ap.add_argument("--fly", nargs="+", default=[],
                    help="designation:L-point:departure_index: fly the stage's designs here instead of searching")
    ap.add_argument("--sample", type=int, default=0,
                    help="also the first N of the one-impulse search's seeded infeasible sample (its pick() defaults)")
    ap.add_argument("--sample-of", type=int, default=I.DEFAULT_SAMPLE,
                    help="the size of that sample (the one-impulse search's --sample); N <= it")
    ap.add_argument("--seed", type=int, default=I.DEFAULT_SEED, help="the sample's seed (the one-impulse search's)")
    ap.add_argument("--directions", type=int, default=200)
    ap.add_argument("--magnitudes", type=float, nargs="+", default=[5, 10, 20, 30, 45, 60, 80, 100])
    ap.add_argument("--starts", type=int, default=12, help="closest coarse trajectories re-targeted per candidate")
    ap.add_argument("--fractions", type=float, nargs="+", default=[0.3, 0.5, 0.7])
    ap.add_argument("--ceiling-ms", type=float, default=100.0)
    ap.add_argument("--tof-max-days", type=float, default=150.0)
    ap.add_argument("--miss-max-km", type=float, default=1.0)
    ap.add_argument("--out", type=Path, default=None, help="CSV of one row per candidate")
    a = ap.parse_args(argv)
    inputs = I.run_inputs(a.results, "independent_two_impulse")
    if inputs is None:
        return 2
    cr, dep, eph = inputs
    u = I.Units(GM_SUN, GM_EMB)
    if a.fly:
        d = fly_stage_rows(cr, dep, eph, u, a.fly)
        if a.out:
            write_csv_atomic(d, a.out)
        return 0
    mu_stage = float(load_config(a.config)["cr3bp"]["mu"])     # the stage's mu (the run's configuration)
    search = Search(I.fibonacci_sphere(a.directions), a.magnitudes, a.starts, tuple(a.fractions), a.ceiling_ms,
                    a.tof_max_days, a.miss_max_km)
    if not a.rows and not a.sample:
        raise SystemExit("give --rows, --sample N, or both")
    parts = []
    for spec in a.rows:
        sel = candidate_rows(cr, spec)
        if sel.empty:
            raise SystemExit(f"--rows {spec!r}: no such candidate in the impulsive CR3BP rows of {a.results}")
        parts.append(sel.assign(why=f"row {spec}"))
    if a.sample:
        if a.sample > a.sample_of:
            raise SystemExit(f"--sample {a.sample} is larger than the one-impulse sample it is taken from "
                             f"(--sample-of {a.sample_of})")
        one = I.pick(cr, I.DEFAULT_PAIRS, a.sample_of, I.DEFAULT_FEASIBLE_ASTEROIDS, a.seed)
        parts.append(one[one["why"] == "infeasible sample"].head(a.sample))
    cands = pd.concat(parts).drop_duplicates(list(PLAN_KEYS)).reset_index(drop=True)
    if cands.empty:
        raise SystemExit(f"no candidate to search in {a.results}")
    rows = []
    t_all = time.perf_counter()
    with threadpool_limits(1):
        for n, (_, c) in enumerate(cands.iterrows(), start=1):
            lp, k = c["lpoint"], int(c["departure_index"])
            key = (c["designation"], float(c["ca_tdb_jd"]))
            d = dep.loc[(lp, int(k))]
            leg = Leg(d[I.DEP].to_numpy(dtype=float), I.track_of(eph, key, u), u, a.tof_max_days)
            t0 = time.perf_counter()
            r = solve_candidate(leg, search)
            if r["feasible"]:
                r["stage_model_miss_km"] = I.stage_model_miss(d, r, u, I.eph_blocks(eph, key), mu_stage)
            stage_ok = bool(c["feasible"]) or bool(c.get("ceiling_feasible", False))
            rows.append({"designation": key[0], "ca_tdb_jd": key[1], "lpoint": lp, "departure_index": int(k),
                         "why": c["why"], "stage_feasible": bool(c["feasible"]), "stage_ceiling_feasible": stage_ok,
                         "stage_dv_ms": float(c["dv_total_ms"]) if stage_ok else np.nan,
                         **{f"ind_{q}": v for q, v in r.items()}, "wall_s": time.perf_counter() - t0})
            print(f"[{n}/{len(cands)} {time.perf_counter() - t_all:.0f} s] {key[0]} {lp} dep {k} ({c['why']}): stage "
                  f"{'%.2f m/s' % c['dv_total_ms'] if stage_ok else 'infeasible'}; independent two-impulse "
                  + (f"{r['dv_ms']:.2f} m/s ({r['dv1_ms']:.2f} + {r['dv2_ms']:.2f} at {r['t_dv2_days']:.1f} d), "
                     f"{r['tof_days']:.2f} d, miss {r['miss_km']:.3f} km (flown by the stage: "
                     f"{r['stage_model_miss_km']:.3f} km)" if r["feasible"] else
                     "none within the limits" + (f" (closest: {r['dv_ms']:.1f} m/s, miss {r['miss_km']:.0f} km)"
                                                 if "dv_ms" in r else ""))
                  + f" [{r['n_tried']} of {r['n_starts']} starts to SLSQP, {time.perf_counter() - t0:.0f} s]",
                  flush=True)
            if a.out:      # after every candidate (whole file replaced), so an interrupted search keeps what it found
                write_csv_atomic(pd.DataFrame(rows), a.out)
    d = pd.DataFrame(rows)
    ind, st = d["ind_feasible"].astype(bool), d["stage_ceiling_feasible"].astype(bool)
    both = d[ind & st]
    print(f"\n{len(d)} candidates: independent two-impulse feasible {int(ind.sum())}, stage {int(st.sum())}; "
          f"feasible here and not in the stage: {int((ind & ~st).sum())}; in the stage and not here: "
          f"{int((st & ~ind).sum())}" + (f"; dV here - stage on {len(both)} both feasible: median "
                                         f"{(both['ind_dv_ms'] - both['stage_dv_ms']).median():+.2f}, min "
                                         f"{(both['ind_dv_ms'] - both['stage_dv_ms']).min():+.2f} m/s" if len(both) else ""))
    for _, r in d[ind & ~st].iterrows():
        print(f"  missed by the stage: {r['designation']} {r['lpoint']} dep {r['departure_index']} "
              f"{r['ind_dv_ms']:.2f} m/s, {r['ind_tof_days']:.1f} d (flown by the stage: miss "
              f"{r['ind_stage_model_miss_km']:.3f} km)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
