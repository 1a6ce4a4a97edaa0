"""Low-thrust stage rows (01 section 5): suboptimal guess, collocation, validation; both models.

For every feasible impulsive row: the problem is posed from the same
departure state and epoch convention as the impulsive artifact (CR3BP:
the departure point of the departures artifact, epoch free; ephemeris: the
row's inertial departure state ``dep_*`` at ``departure_tdb_jd``), with the
impulsive solution's directions, TOF and encounter as the corrector's first
guess and its impulse sizes as the GA seeds.

Propellant: the search flies down to m_dry = m0 exp(-dV_ceiling / (Isp g0)), the
propellant that gives ``search_dv_ceiling_ms`` (80 m/s) at the BET-100's Isp
(2300 s) on 4 kg; the budget ``dv_budget_ms`` (at most the ceiling) is a filter
over its rows (:func:`apply_budget`, issue 32 point 2): a row is the cheapest
design the ceiling's search finds, kept when its dV is within the budget. The
flown trajectory depends on the propellant loaded only through the bound
m >= m_dry (m0 is the wet mass either way), and the collocation minimises the
propellant, so a design of the ceiling's search within the budget is a valid
design under the budget. The search path itself does depend on m_dry (the GA's
arc-duration box (m0 - m_dry) / (mdot T), the collocation's mass bound), so a
search with the ceiling set to a lower budget can end elsewhere - as the
impulsive searches to their ceiling do. A budget change below the ceiling
recomputes no row (the memo's key holds the ceiling, not the budget), and a run
from empty with that budget gives the same rows.

Columns, besides the contract (``feasible``/``dv_total_ms``/... describe the
row's design after validation: the cheaper of the collocation and the validated guess, below): ``subopt_*``
for step 1 (feasible,
variant ``fixed``/``linear``, dv, m_final, thrust-on days, arcs, TOF,
encounter, GA evaluations, seconds, ``subopt_first_gen_{fixed,linear}``: the generation of each GA's first
individual converged within the propellant, 1-based, 0 for none or a GA not run: the evidence for the
linear GA's exit, ``low_thrust.linear_exit_gen``, ``tests/benchmarks/lt_linear_exit.py``, and against one of
the fixed GA, ``tests/benchmarks/lt_ga_early_exit.py``), ``ipopt_iterations``, ``ipopt_status``,
``solve_wall_s`` (IPOPT wall time of the kept solve; ``*_all`` sum over the
``collocation_attempts``: the solve is retried with a sparser arc mesh, then
1.5x the intervals, when IPOPT or the trim fails, the validated profile breaks a bound, or its dV exceeds
the guess's by more than ``collocation_accept_over_guess_ms`` (an attempt within that margin above the guess
ends the retries); the cheapest validated attempt within the bounds is kept, ``collocation_attempt_used``,
its dV ``collocation_dv_ms``; ``ipopt_status`` is IPOPT's own status of the kept, else the last, solve: a
solve IPOPT finished can still fail the trim). The row's design is the cheaper of that attempt and the
validated guess (:func:`keeps_guess`; ``source`` "collocation" or "suboptimal guess", then
``collocation_attempt_used`` 0 and ``guess_kept_because`` says why): the optimal control problem of
section 5 relaxes the guess's (free direction and throttle instead of fixed-direction full-thrust arcs),
so its optimum is at most the guess's dV, and a collocation that ends above its own feasible guess has not
reached it (in the rows of the full run at 5fe0601: 9 CR3BP and 9 ephemeris rows by 0.1-41.6 m/s, and 9
where the guess was feasible and no attempt gave a design); the stage does not report the dearer design.
``bangbang_share`` (share of collocation
points with throttle <= 1 % or >= 99 %; of the piece ends for a kept guess), ``collocation_miss_km`` (forward
propagation of the interpolated controls before the trim),
``trim_iterations``; profiles as list columns ``{sub,opt}_seg_t0_days``,
``{sub,opt}_seg_t1_days`` (after departure), ``{sub,opt}_seg_T0_{x,y,z}_uN``,
``{sub,opt}_seg_T1_{x,y,z}_uN`` (propagation-frame axes).
"""

from __future__ import annotations

import logging

import numpy as np
import pandas as pd

from .. import timescales as ts
from ..dynamics import thrust
from ..flyby_problem import DesignModel
from ..seeds import row_seed
from ..rowmemo import RowMemo
from ..runlog import Progress
from . import collocation as col
from . import low_thrust as lt
from .stage import design_part, feasible_with_context
from ..design_rows import KEY, finish_rows

log = logging.getLogger("neoflyby")


def search_ceiling_ms(p: dict) -> float:
    """The propellant of the search as a dV (m/s): ``search_dv_ceiling_ms`` (settings of runs before that key:
    the budget)."""
    return float(p.get("search_dv_ceiling_ms", p["dv_budget_ms"]))


def m_dry_kg(p: dict, dv_ms: float | None = None) -> float:
    """Dry mass (kg) left after ``dv_ms`` (m/s; default the search ceiling) at ``isp_s`` from ``mass_kg``."""
    dv = search_ceiling_ms(p) if dv_ms is None else float(dv_ms)
    return float(p["mass_kg"] * np.exp(-dv / (p["isp_s"] * thrust.G0)))


def memo_settings(p: dict, model: str | None = None) -> dict:
    """The low-thrust settings that change a row of ``model`` (the memo's key): all but the shard count and
    the budget, with the search ceiling spelt out; with ``model``, the two generation keys replaced by the
    model's own count (:func:`ga_generations`), so a change of the other model's count recomputes no row."""
    out = {k: v for k, v in p.items() if k not in ("n_batches", "dv_budget_ms")}
    out["search_dv_ceiling_ms"] = search_ceiling_ms(p)
    if model is not None:
        out = {k: v for k, v in out.items() if k not in ("ga_gen", "ga_gen_cr3bp")}
        out["ga_generations"] = ga_generations(p, model)
    return out


def apply_budget(df: pd.DataFrame, p: dict) -> pd.DataFrame:
    """The rows under the propellant budget ``dv_budget_ms`` (m/s): a row feasible at the search ceiling whose
    validated dV is above the budget becomes infeasible with that reason, and a suboptimal guess above it is
    not ``subopt_feasible``; ``m_dry_kg`` is the budget's dry mass. Rows are changed in a copy; the search's
    verdicts stay in ``ceiling_feasible`` and ``subopt_ceiling_feasible``."""
    budget, ceil = float(p["dv_budget_ms"]), search_ceiling_ms(p)
    if budget > ceil + 1e-9:
        raise ValueError(f"low_thrust.dv_budget_ms = {budget:g} m/s is above the search ceiling "
                         f"low_thrust.search_dv_ceiling_ms = {ceil:g} m/s")
    out = df.copy()
    ok = out["feasible"].astype(bool).to_numpy()
    out["ceiling_feasible"] = ok
    if "dv_total_ms" in out.columns:
        over = ok & (out["dv_total_ms"].to_numpy(dtype=float) > budget + 1e-9)
        out.loc[over, "feasible"] = False
        out.loc[over, "reason"] = [f"dV {v:.2f} m/s above the propellant budget low_thrust.dv_budget_ms = "
                                   f"{budget:g}" for v in out.loc[over, "dv_total_ms"]]
    if "subopt_feasible" in out.columns:
        sub = out["subopt_feasible"].fillna(False).astype(bool).to_numpy()
        out["subopt_ceiling_feasible"] = sub
        if "subopt_dv_ms" in out.columns:
            sub_over = sub & (out["subopt_dv_ms"].to_numpy(dtype=float) > budget + 1e-9)
            out.loc[sub_over, "subopt_feasible"] = False
    out["m_dry_kg"] = m_dry_kg(p, budget)
    return out


def build_problem(row, dm: DesignModel, dep, eph_block, p: dict):
    """(low-thrust Problem, reference dict) for one impulsive row of the model ``dm``, from its
    :class:`~neoflyby.flyby_problem.FlybyProblem`; ``p`` the ``low_thrust`` settings."""
    d = dep.loc[(row["lpoint"], int(row["departure_index"]))]
    fp = dm.problem(row, pd.Series(d, index=d.index), eph_block)
    pr = lt.Problem.from_problem(fp, p["isp_s"], p["mass_kg"], m_dry_kg(p), p["thrust_max_un"] * 1e-6,
                                 p["tof_max_days"], p["miss_max_km"] * 0.1, sweep_piece_days=p["sweep_piece_days"],
                                 stall_iters=p["corrector_stall_iters"])
    ax = "syn" if fp.is_cr3bp else "in"
    dirs = [np.array([row[f"dv{k}_{ax}_{c}_ms"] for c in "xyz"]) for k in (1, 2)]
    ref = dict(L=fp.L, time_unit_s=fp.T_s, V_kms=fp.V_kms, tof0=fp.days(row["tof_days"]), t_enc0=pr.t_enc0)
    if row["n_impulses"] < 2 or not np.linalg.norm(dirs[1]) > 0:
        dirs = dirs[:1]
    ref["dirs"] = dirs
    ref["dv1_ms"] = float(row.get("dv1_ms", np.linalg.norm(dirs[0])))
    ref["dv2_ms"] = float(row.get("dv2_ms", 0.0)) if row["n_impulses"] == 2 else 0.0
    ref["t_dv2_days"] = float(row["t_dv2_days"]) if row["n_impulses"] == 2 else 0.0
    return pr, ref


def _profile_columns(prefix, pr: lt.Problem, seg: lt.Segments, time_unit_s):
    days = time_unit_s / 86400.0
    cols = {f"{prefix}_seg_t0_days": list((seg.t0 - pr.t0) * days), f"{prefix}_seg_t1_days": list((seg.t1 - pr.t0) * days)}
    for k, c in enumerate("xyz"):
        cols[f"{prefix}_seg_T0_{c}_uN"] = list(seg.T0[:, k] * 1e6)
        cols[f"{prefix}_seg_T1_{c}_uN"] = list(seg.T1[:, k] * 1e6)
    return cols


def segments_from_row(row, prefix: str, pr: lt.Problem, time_unit_s: float) -> lt.Segments:
    """The stored profile of a row back in model units (inverse of the list columns)."""
    f = 86400.0 / time_unit_s
    t0 = pr.t0 + np.asarray(row[f"{prefix}_seg_t0_days"], float) * f
    t1 = pr.t0 + np.asarray(row[f"{prefix}_seg_t1_days"], float) * f
    T0 = np.column_stack([np.asarray(row[f"{prefix}_seg_T0_{c}_uN"], float) for c in "xyz"]).reshape(-1, 3) * 1e-6
    T1 = np.column_stack([np.asarray(row[f"{prefix}_seg_T1_{c}_uN"], float) for c in "xyz"]).reshape(-1, 3) * 1e-6
    return lt.Segments(t0, t1, T0, T1)


def _evaluate(pr, seg, tf, t_enc, ref, p):
    """Independent re-propagation of a stored profile: miss, flyby speed, mass, dV."""
    y, _ = lt.fly(pr, seg, tf)
    P, Va = pr.target(t_enc)
    miss_km = float(np.linalg.norm(y[:3] - P) * ref["L"])
    v_kms = float(np.linalg.norm(y[3:6] - Va) * ref["V_kms"])
    dv = float(p["isp_s"] * thrust.G0 * np.log(pr.m0_kg / y[6]))
    return miss_km, v_kms, float(y[6]), dv


# the columns of the suboptimal guess and of the collocation, which a row that failed before them lacks
_SEG = [f"{k}_seg_{c}" for k in ("sub", "opt") for c in
        ("t0_days", "t1_days", "T0_x_uN", "T1_x_uN", "T0_y_uN", "T1_y_uN", "T0_z_uN", "T1_z_uN")]
RESULT_COLS = ("subopt_dv_ms", "subopt_m_final_kg", "subopt_thrust_on_days", "subopt_n_arcs", "subopt_tof_days",
               "subopt_miss_km", "subopt_iterations", "ipopt_iterations_all", "solve_all_wall_s",
               "collocation_attempts", "ipopt_iterations", "ipopt_status", "solve_wall_s", "collocation_intervals",
               "collocation_attempt_used", "collocation_dv_ms", "guess_kept_because", "bangbang_share", "collocation_miss_km",
               "trim_iterations", "m_final_kg", "thrust_on_days", "n_arcs", "peak_thrust_un", *_SEG)


def low_thrust_rows(imp: pd.DataFrame, dm: DesignModel, departures: pd.DataFrame, eph: pd.DataFrame, p: dict,
                    seed: int, memo: RowMemo | None = None) -> pd.DataFrame:
    """Low-thrust rows for the feasible impulsive rows of the model ``dm``. ``memo`` (:class:`neoflyby.rowmemo.RowMemo`)
    serves a row whose impulsive design (not its filter verdict), departure point and asteroid track it has
    seen with the same settings and code."""
    feas, groups, dep = feasible_with_context(imp, eph, departures)
    memo = memo or RowMemo(None, f"low_thrust_{dm.name}", {})
    rows = []
    prog = Progress(log, len(feas), f"{dm.name} low thrust")
    for _, r in feas.iterrows():
        block = groups[(r["designation"], r["ca_tdb_jd"])]
        d = dep.loc[(r["lpoint"], int(r["departure_index"]))]
        rows.append(memo.get((design_part(r), pd.Series(d, index=d.index), block),
                             lambda r=r, block=block: _one(r, dm, dep, block, p, seed)))
        prog.update()
    df = pd.DataFrame(rows)
    if df.empty:
        return df
    for c in RESULT_COLS:      # a table of failed rows only still has every column (NaN, segments [])
        if c not in df.columns:
            df[c] = np.nan
    for c in df.columns:
        if "_seg_" in c:
            df[c] = [v if isinstance(v, list) else [] for v in df[c]]
    return apply_budget(finish_rows(df.to_dict("records")), p)


def _one(r, dm: DesignModel, dep, eph_block, p, seed):
    """The low-thrust row of one impulsive row ``r`` (01 section 5): suboptimal guess, collocation, validation."""
    pr, ref = build_problem(r, dm, dep, eph_block, p)
    base = {k: r[k] for k in KEY}
    base.update({"dv_impulsive_ms": float(r["dv_total_ms"]), "tof_impulsive_days": float(r["tof_days"]),
                 "departure_tdb_jd": float(r["departure_tdb_jd"]), "m_dry_kg": pr.m_dry_kg})
    day_s = ref["time_unit_s"] / 86400.0
    ga_seed = row_seed(seed, r)
    seeds = lt.seeds_from_impulsive(pr, ref["dv1_ms"], ref["dv2_ms"], ref["t_dv2_days"])
    sol, info = lt.suboptimal(pr, lt.Start(ref["dirs"], ref["tof0"], ref["t_enc0"]), seeds, p["ga_pop"],
                              ga_generations(p, dm.name), ga_seed, allow_linear=p["linear_direction"],
                              linear_exit_gen=int(p.get("linear_exit_gen", 0)))
    base.update({"subopt_variant": info["variant"], "subopt_evaluations": info["evaluations_fixed"] +
                 info["evaluations_linear"], "subopt_wall_s": info["seconds"],
                 "subopt_first_gen_fixed": info["first_gen_fixed"], "subopt_first_gen_linear": info["first_gen_linear"]})
    if sol is None:
        return {**base, "feasible": False, "subopt_feasible": False,
                "reason": "no suboptimal low-thrust guess within the propellant and TOF limits"}
    tf = pr.t0 + sol.tof
    miss_s, v_s, m_s, dv_s = _evaluate(pr, sol.segments, tf, sol.t_enc, ref, p)
    enc_jd = sol.t_enc if pr.cr3bp else float(ts.et_to_jd(sol.t_enc))
    dep_jd = enc_jd - sol.tof * day_s if pr.cr3bp else float(r["departure_tdb_jd"])
    sub_ok = miss_s < p["miss_max_km"] and m_s >= pr.m_dry_kg
    base.update({"subopt_feasible": bool(sub_ok), "subopt_dv_ms": dv_s, "subopt_m_final_kg": m_s,
                 "subopt_thrust_on_days": sol.segments.thrust_time() * day_s, "subopt_n_arcs": len(
                     [a for a in sol.arcs if a[1] > 0]), "subopt_tof_days": sol.tof * day_s, "subopt_miss_km": miss_s,
                 "subopt_iterations": sol.iterations, "encounter_tdb_jd": enc_jd, "departure_tdb_jd": dep_jd,
                 "tof_days": sol.tof * day_s, **_profile_columns("sub", pr, sol.segments, ref["time_unit_s"])})
    if not sub_ok:
        return {**base, "feasible": False, "reason": f"suboptimal guess failed re-propagation (miss {miss_s:.3g} km)"}
    # step 2: collocation, then validation by forward propagation with the interpolated controls
    P, _ = pr.target(sol.t_enc)
    # attempts: the configured mesh, a sparser arc mesh, 1.5x the intervals (each a cached solver); the next
    # attempt runs when IPOPT fails, the trim fails, the validated profile breaks a bound, or it costs more
    # than the guess by more than collocation_accept_over_guess_ms
    n_int = p["collocation_intervals"]
    attempts = [(n_int, p["arc_mesh_share"]), (n_int, 0.2), (int(round(1.5 * n_int)), p["arc_mesh_share"])]
    iters, solve_s, best, last_reason = 0, 0.0, None, ""
    for k, (n, share) in enumerate(attempts, start=1):
        res = col.optimise(pr, sol.segments, tf, P, n_intervals=n, max_iter=p["ipopt_max_iter"], tol=p["ipopt_tol"],
                           arc_share=share)
        iters += res.iterations
        solve_s += res.solve_s
        if not res.ok:
            last_reason = f"collocation did not converge ({res.status})"
            continue
        trim = col.validate_and_trim(pr, res.segments, tf, P, tol=pr.tol)
        if not trim.ok:
            last_reason = f"validated collocation solution misses by {trim.miss_after * ref['L']:.3g} km after the trim"
            continue
        miss, v, m_f, dv = _evaluate(pr, trim.segments, tf, sol.t_enc, ref, p)
        cur = dict(dv=dv, res=res, trim=trim, miss=miss, v=v, m_f=m_f, n=n, k=k,
                   fault=_bound_fault(pr, trim.segments, miss, m_f, p))
        if best is None or (not cur["fault"], -dv) > (not best["fault"], -best["dv"]):
            best = cur
        if not cur["fault"] and dv <= dv_s + p["collocation_accept_over_guess_ms"]:
            break
    base.update({"ipopt_iterations_all": iters, "solve_all_wall_s": solve_s, "collocation_attempts": k,
                 "ipopt_status": res.status, "ipopt_iterations": res.iterations, "solve_wall_s": res.solve_s})
    if best is not None:
        res, trim = best["res"], best["trim"]
        base.update({"ipopt_iterations": res.iterations, "ipopt_status": res.status, "solve_wall_s": res.solve_s,
                     "collocation_intervals": best["n"], "collocation_dv_ms": best["dv"],
                     "collocation_miss_km": trim.miss_before * ref["L"], "trim_iterations": trim.iterations})
        last_reason = best["fault"] or last_reason
    tmax = pr.thrust_n
    if keeps_guess(dv_s, best):
        seg, miss, v, m_f, dv = sol.segments, miss_s, v_s, m_s, dv_s
        why = (f"the collocation ended {best['dv'] - dv_s:.3g} m/s above it" if best is not None and not best["fault"]
               else f"no collocation attempt gave a design ({last_reason})")
        base.update({"source": "suboptimal guess", "guess_kept_because": why, "collocation_attempt_used": 0,
                     "bangbang_share": _bangbang_share(seg, tmax)})
        fault = _bound_fault(pr, seg, miss, m_f, p)
    else:
        seg, miss, v, m_f, dv = best["trim"].segments, best["miss"], best["v"], best["m_f"], best["dv"]
        fault = best["fault"]
        base.update({"source": "collocation", "guess_kept_because": "", "collocation_attempt_used": best["k"],
                     "bangbang_share": best["res"].bangbang_share})
    return {**base, "feasible": not fault, "reason": fault, "dv_total_ms": dv, "m_final_kg": m_f,
            "miss_km": miss, "v_flyby_kms": v, "thrust_on_days": seg.thrust_time(0.01, tmax) * day_s,
            "n_arcs": len(seg.arcs(0.01, tmax)), "peak_thrust_un": _peak(seg) * 1e6,
            **_profile_columns("opt", pr, seg, ref["time_unit_s"])}


def ga_generations(p: dict, model: str) -> int:
    """NSGA-II generations of the guess in ``model`` ("cr3bp" or "ephemeris"): ``ga_gen_cr3bp`` for the CR3BP
    (settings before that key: ``ga_gen``), ``ga_gen`` for the ephemeris model. Both defaults (16) are set by
    the design reference (issue 32 point 1): the collocation ends near its guess, so the guess's basin sets the
    optimum, and 8 generations failed the reference's within-tolerance bar in both models (the ephemeris model
    on the reference's 48-problem low-thrust draw; ``tests/benchmarks/lt_ga_budget.py --model cr3bp|ephemeris``)."""
    return int(p.get("ga_gen_cr3bp", p["ga_gen"])) if model == "cr3bp" else int(p["ga_gen"])


def keeps_guess(dv_guess_ms: float, best: dict | None) -> bool:
    """True when a row's design is its validated suboptimal guess (dV ``dv_guess_ms``, m/s) rather than the
    collocation's kept attempt ``best`` (``dv`` m/s, ``fault`` "" when within the bounds; None when no attempt
    validated). The row is the cheapest validated design of the two steps: the optimal control problem
    (01 section 5) relaxes the guess's (free thrust direction and throttle instead of fixed-direction
    full-thrust arcs), so a guess below the collocation's validated design is the better design of it."""
    return best is None or bool(best["fault"]) or dv_guess_ms < best["dv"]


def _bound_fault(pr: lt.Problem, seg: lt.Segments, miss_km: float, m_final_kg: float, p: dict) -> str:
    """Why a validated profile is not a design ("" when it is one): the re-propagated miss (km) at or above
    ``miss_max_km``, the final mass (kg) below the dry mass, or a peak thrust (N) above the thruster's bound."""
    # written as "not within" so that a NaN (a failed re-propagation) is a fault, as in the checks before
    if not miss_km < p["miss_max_km"]:
        return f"re-propagated miss {miss_km:.3g} km"
    if not m_final_kg >= pr.m_dry_kg:
        return "propellant bound violated"
    if not _peak(seg) <= pr.thrust_n * (1 + 1e-9):
        return "thrust bound violated"
    return ""


def _peak(seg: lt.Segments) -> float:
    """Largest thrust magnitude (N) at a piece end of a profile (0 for no piece)."""
    return float(max(np.linalg.norm(seg.T0, axis=1).max(), np.linalg.norm(seg.T1, axis=1).max())) if seg.n else 0.0


def _bangbang_share(seg: lt.Segments, tmax_n: float) -> float:
    """Share of the profile's piece ends with |T| <= 1 % or >= 99 % of ``tmax_n`` (N): the collocation's
    throttle criterion applied to a piecewise profile (1.0 for the guess's full-thrust arcs)."""
    if seg.n == 0:
        return 1.0
    g = np.concatenate([np.linalg.norm(seg.T0, axis=1), np.linalg.norm(seg.T1, axis=1)]) / tmax_n
    return float(np.mean((g <= 0.01) | (g >= 0.99)))
