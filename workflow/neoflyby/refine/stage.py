"""Refinement-stage tables: intermediate (multi-impulse) and quasi-impulsive rows from impulsive rows.

Intermediate rows: both of the study's approaches are run - (a) the
per-impulse shadowing corrector, (b) the Appendix-2 minimum-energy
solution - and the cheaper converged one is kept (``approach``; both dVs in
``dv_a_ms`` / ``dv_b_ms``, NaN where one failed).

Both models. Key and result columns as the impulsive artifacts; controls
are stored as list columns so every solution can be re-propagated:
intermediate - ``imp_t_days`` (after departure), ``imp_dv_{x,y,z}_ms``
(propagation-frame axes: synodic for the CR3BP, ECLIPJ2000 for the
ephemeris model); quasi-impulsive - ``arc_t_days``, ``arc_dur_min``,
``arc_T_{x,y,z}_mN``, with ``m_final_kg``. Departure state as in the
impulsive artifacts (CR3BP: the departures artifact; ephemeris: ``dep_*``).
"""

from __future__ import annotations

import logging
from dataclasses import replace

import numpy as np
import pandas as pd

from ..dynamics import dop853, models, thrust
from ..rowmemo import RowMemo, row_part
from ..runlog import Progress
from ..flyby_problem import DesignModel
from . import quasi_impulsive as qi
from ..design_rows import KEY, finish_rows

log = logging.getLogger("neoflyby")


def _setup_rows(row, dm: DesignModel, dep, eph_block, p):
    """The refinement context of one impulsive row: its :class:`~neoflyby.flyby_problem.FlybyProblem` in model
    units (time origin, departure state, reference impulses, encounter target, scales) as the dict the
    duty-cycled correctors take."""
    d = dep.loc[(row["lpoint"], int(row["departure_index"]))]
    pr = dm.problem(row, pd.Series(d, index=d.index), eph_block)
    design = pr.impulses()
    P, Va = pr.target(pr.reference()["t_enc"])
    flight = qi.Flight(pr.dynamics, pr.ctx, pr.t0, pr.s0, design.tf, P, 1e-12, pr.atol)
    return dict(flight=flight, flight_thrust=replace(flight, ctx=pr.thrust_context(p["isp_s"])), reference=design,
                Va_model=Va, dv_unit=pr.dv_unit, time_unit_s=pr.T_s, L=pr.L, V_kms=pr.V_kms)


def design_part(row: pd.Series) -> dict:
    """A design row's content as a row-memo key part (:func:`neoflyby.rowmemo.row_part`): without the filter's
    verdict columns (``feasible``, ``reason``, ``ceiling_feasible``), the TOF level that selected it and wall
    timers, so that a changed budget or TOF limit serves every row whose design it did not change."""
    return row_part(row, exclude=("ceiling_feasible", "tof_level_days"))


def feasible_with_context(rows: pd.DataFrame, eph: pd.DataFrame, departures: pd.DataFrame):
    """The feasible rows, the ephemeris blocks by (designation, ca_tdb_jd) and the departures indexed by
    (lpoint, departure_index) - what every refinement loop starts from."""
    groups = dict(tuple(eph.groupby(["designation", "ca_tdb_jd"], sort=False)))
    return rows[rows["feasible"]], groups, departures.set_index(["lpoint", "departure_index"])


def multi_impulse(imp: pd.DataFrame, dm: DesignModel, departures: pd.DataFrame, eph: pd.DataFrame, p: dict,
                  memo: RowMemo | None = None) -> pd.DataFrame:
    """Intermediate-model rows for the feasible impulsive rows of the model ``dm``; ``memo`` serves rows whose
    impulsive design, departure point and asteroid track it has seen (:func:`design_part`)."""
    feas, groups, dep = feasible_with_context(imp, eph, departures)
    memo = memo or RowMemo(None, f"multi_impulse_{dm.name}", {})
    mrows = []
    prog = Progress(log, len(feas), f"{dm.name} refinements")
    for _, r in feas.iterrows():
        block = groups[(r["designation"], r["ca_tdb_jd"])]
        d = dep.loc[(r["lpoint"], int(r["departure_index"]))]
        mrows.append(memo.get((design_part(r), pd.Series(d, index=d.index), block),
                              lambda r=r, block=block: _multi_row(r, dm, dep, block, p)))
        prog.update()
    return _refine_finish(mrows)


def _multi_row(r, dm: DesignModel, dep, block, p) -> dict:
    """The intermediate-model row of one impulsive row (both approaches, the cheaper converged one kept)."""
    S = _setup_rows(r, dm, dep, block, p)
    split = qi.Split(p["impulse_cap_ms"] * S["dv_unit"], p["spacing_min"] * 60.0 / S["time_unit_s"], 0.1 / S["L"],
                     time_unit_s=S["time_unit_s"])
    base = {k: r[k] for k in KEY}
    base.update({"departure_tdb_jd": r["departure_tdb_jd"], "encounter_tdb_jd": r["encounter_tdb_jd"],
                 "tof_days": r["tof_days"], "dv_impulsive_ms": r["dv_total_ms"]})
    cands = {}
    for name in ("b_min_energy", "a_shadowing"):
        try:
            solve = qi.intermediate if name == "b_min_energy" else qi.shadowing
            ok_, imps_, miss_, info_ = solve(S["flight"], S["reference"], split)
        except (RuntimeError, np.linalg.LinAlgError):
            ok_ = False
        if ok_:
            cands[name] = (imps_, info_, float(np.linalg.norm(imps_.dv, axis=1).sum() / S["dv_unit"]))
    dv_by = {f"dv_{n.split('_')[0]}_ms": (cands[n][2] if n in cands else np.nan)
             for n in ("a_shadowing", "b_min_energy")}
    if not cands:
        return {**base, **dv_by, "feasible": False, "reason": "intermediate model did not converge"}
    approach = min(cands, key=lambda n: cands[n][2])
    imps, info, _ = cands[approach]
    mags = np.linalg.norm(imps.dv, axis=1) / S["dv_unit"]
    sf, _ = qi.fly_impulses(S["flight"], imps, want_stm=False)
    miss_km = float(np.linalg.norm(sf[:3] - S["flight"].P) * S["L"])
    t_rel_days = (imps.t - S["flight"].t0) * S["time_unit_s"] / 86400.0
    mrow = {**base, "feasible": miss_km < p["miss_max_km"], "reason": "" if miss_km < p["miss_max_km"] else
            f"re-propagated miss {miss_km:.3g} km", "dv_total_ms": float(mags.sum()), "dv1_ms": float(mags[imps.group == 1].sum()),
            "dv2_ms": float(mags[imps.group == 2].sum()), "n_impulses": int(mags.size),
            "extra_impulses": info["extra_impulses"], "continuation": info.get("continuation", False),
            "miss_km": miss_km,
            "approach": approach, **dv_by,
            "v_flyby_kms": float(np.linalg.norm(sf[3:] - S["Va_model"]) * S["V_kms"]),
            "imp_t_days": list(t_rel_days), "imp_group": list(imps.group.astype(int)),
            **{f"imp_dv_{c}_ms": list(imps.dv[:, k] / S["dv_unit"]) for k, c in enumerate("xyz")}}
    return mrow


def quasi_impulsive_rows(multi: pd.DataFrame, imp: pd.DataFrame, dm: DesignModel, departures: pd.DataFrame,
                         eph: pd.DataFrame, p: dict, memo: RowMemo | None = None) -> pd.DataFrame:
    """Quasi-impulsive rows from the feasible intermediate-model rows (stored impulses); ``memo`` serves rows
    whose intermediate and impulsive designs, departure point and asteroid track it has seen."""
    feas, groups, dep = feasible_with_context(multi, eph, departures)
    ref = imp.set_index(KEY)
    memo = memo or RowMemo(None, f"quasi_impulsive_{dm.name}", {})
    qrows = []
    prog = Progress(log, len(feas), f"{dm.name} quasi-impulsive")
    for _, m in feas.iterrows():
        r = ref.loc[tuple(m[k] for k in KEY)]
        r = pd.Series(r, index=r.index)
        for k in KEY:
            r[k] = m[k]
        block = groups[(m["designation"], m["ca_tdb_jd"])]
        d = dep.loc[(m["lpoint"], int(m["departure_index"]))]
        qrows.append(memo.get((design_part(m), design_part(r), pd.Series(d, index=d.index), block),
                              lambda m=m, r=r, block=block: _quasi_row(m, r, dm, dep, block, p)))
        prog.update()
    return _refine_finish(qrows)


def _quasi_row(m, r, dm: DesignModel, dep, block, p) -> dict:
    """The quasi-impulsive row of one intermediate-model row ``m`` (its impulsive row ``r``)."""
    S = _setup_rows(r, dm, dep, block, p)
    fl = S["flight_thrust"]
    tol = 0.1 / S["L"]
    base = {k: m[k] for k in KEY}
    base.update({"departure_tdb_jd": m["departure_tdb_jd"], "encounter_tdb_jd": m["encounter_tdb_jd"],
                 "tof_days": m["tof_days"], "dv_impulsive_ms": m["dv_impulsive_ms"]})
    t_model = fl.t0 + np.asarray(m["imp_t_days"], dtype=float) * 86400.0 / S["time_unit_s"]
    dv_model = np.column_stack([np.asarray(m[f"imp_dv_{c}_ms"], dtype=float) for c in "xyz"]) * S["dv_unit"]
    imps = qi.Impulses(t_model, dv_model, np.asarray(m["imp_group"], dtype=int))
    mags = np.linalg.norm(dv_model, axis=1) / S["dv_unit"]
    okq, arcs, missq, itq = qi.quasi_impulsive(fl, imps, p["mass_kg"], p["thrust_max_mn"] * 1e-3,
                                               p["arc_min"] * 60.0 / S["time_unit_s"], tol)
    if not okq:
        return {**base, "feasible": False, "reason": f"quasi-impulsive corrector did not converge "
                                                f"(miss {missq * S['L']:.3g} km)"}
    # independent re-propagation of the stored arcs (state only)
    y = np.concatenate([fl.s0, [p["mass_kg"]], np.zeros(3)])
    t = fl.t0
    coast = models.CR3BP_THRUST if fl.cr3bp else models.NBODY_THRUST
    atol10 = qi._atol(fl.cr3bp, 10)
    for ts_i, dur, T in zip(arcs["t_start"], arcs["duration"], arcs["thrust_n"]):
        y[7:10] = 0.0
        y, _, _ = dop853.propagate(coast, fl.ctx, t, y, ts_i, 1e-12, atol10, abs(ts_i - t) + 1e-30, 5_000_000)
        y = y.copy()
        y[7:10] = T
        y, _, _ = dop853.propagate(coast, fl.ctx, ts_i, y, ts_i + dur, 1e-12, atol10, dur + 1e-30, 5_000_000)
        y = y.copy()
        t = ts_i + dur
    y[7:10] = 0.0
    y, _, _ = dop853.propagate(coast, fl.ctx, t, y, fl.tf, 1e-12, atol10, abs(fl.tf - t) + 1e-30, 5_000_000)
    miss_q = float(np.linalg.norm(y[:3] - fl.P) * S["L"])
    Tmag = np.linalg.norm(arcs["thrust_n"], axis=1)
    dur_s = arcs["duration"] * S["time_unit_s"]
    dv_q = float(p["isp_s"] * thrust.G0 * np.log(p["mass_kg"] / y[6]))
    return {**base, "feasible": miss_q < p["miss_max_km"], "reason": "" if miss_q < p["miss_max_km"] else
            f"re-propagated miss {miss_q:.3g} km", "dv_total_ms": dv_q, "n_arcs": int(Tmag.size),
            "thrust_on_days": float(dur_s.sum() / 86400.0), "m_final_kg": float(y[6]), "miss_km": miss_q,
            "v_flyby_kms": float(np.linalg.norm(y[3:6] - S["Va_model"]) * S["V_kms"]),
            "dv_intermediate_ms": float(mags.sum()), "corrector_iterations": int(itq),
            "arc_t_days": list((arcs["t_start"] - fl.t0) * S["time_unit_s"] / 86400.0),
            "arc_dur_min": list(dur_s / 60.0),
            **{f"arc_T_{c}_mN": list(arcs["thrust_n"][:, k] * 1e3) for k, c in enumerate("xyz")}}


def _refine_finish(rows):
    """The refinement rows in the design-row column order; no row (no feasible impulsive design): the table
    still carries the design columns and ``dv_impulsive_ms``."""
    df = pd.DataFrame(rows)
    if df.empty:
        return finish_rows([], also=("dv_impulsive_ms",))
    for c in df.columns:
        if c.startswith(("imp_", "arc_")):
            df[c] = [v if isinstance(v, list) else [] for v in df[c]]
    for c in ("dv_total_ms", "miss_km", "v_flyby_kms", "dv1_ms", "dv2_ms", "t_dv2_days"):
        if c not in df.columns:
            df[c] = np.nan
    return finish_rows(df.to_dict("records"))
