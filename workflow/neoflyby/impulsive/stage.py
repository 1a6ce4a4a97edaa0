"""Impulsive-design stage tables (no I/O): CR3BP and ephemeris-model rows per candidate.

Row contract (both models): designation, ca_tdb_jd, lpoint, departure_index,
feasible, reason, dv_total_ms, dv1_ms, dv2_ms, t_dv2_days (after
departure; only for n_impulses 2, and then inside (0, tof_days): see
:func:`as_flown`), tof_days, departure_tdb_jd, encounter_tdb_jd, miss_km,
v_flyby_kms; plus impulse vectors in m/s (``dv{1,2}_syn_*``: synodic axes;
``dv{1,2}_in_*``: ECLIPJ2000 axes at the impulse epoch), UTC strings,
corrector iterations, search diagnostics, and - for the ephemeris model -
the inertial departure state (km, km/s) used.

Every solution is re-propagated from its stored departure state and
impulses with a fresh propagation (not the corrector's) and compared with
the asteroid at the stored encounter epoch; only rows that pass within
``miss_max_km`` are feasible.
"""

from __future__ import annotations

import logging
import time
from dataclasses import replace

import numpy as np
import pandas as pd

from .. import timescales as ts
from ..dynamics.cr3bp import ND as ND_STATE, units
from ..sharding import batch_interleaved
from ..runlog import Progress
from ..interpolation import hermite
from . import reach, search
from ..constants import STATE_COLS
from ..flyby_problem import (FlybyProblem, ImpulsiveDesign, second_impulse_flown, synodic_track,
                             synodic_vector_to_inertial)
from ..seeds import candidate_seed
from ..rowmemo import RowMemo, row_part
# KEY, COLUMNS, SCREENED: part of this stage's interface too
from ..design_rows import COLUMNS, KEY, SCREENED, finish_rows  # noqa: F401

log = logging.getLogger("neoflyby")


def _blank(row, reason):
    rec = {k: row[k] for k in KEY}
    rec.update({"feasible": False, "reason": reason})
    return rec


def _vec_cols(prefix, v):
    return {f"{prefix}_{c}_ms": float(x) for c, x in zip("xyz", v)}


def as_flown(best: "search.Solution", t0: float) -> "search.Solution":
    """``best`` as the spacecraft flies it to the encounter (01 section 4.1, Eq. 3-4).

    The polish (:func:`search.polish`) moves t_dv2 and the TOF independently, and when |dv2| tends to
    zero it can end with the TOF shorter than t_dv2 - t0. The full run of 75dd40e had 4 such rows of 168
    feasible CR3BP rows and 1 of 155 ephemeris rows, with |dv2| <= 2.5e-7 m/s and t_dv2 up to 42 days
    after the encounter. Such a dv2 is never flown before the flyby: the trajectory, its miss and its
    encounter are those of the first impulse alone. The row then states the one-impulse trajectory
    (n_impulses 1, dv2 = 0, no t_dv2; the dropped magnitude is logged), so the total dV counts only
    flown impulses and no downstream design (multi-impulse, quasi-impulsive, low thrust) receives an
    impulse after the encounter. ``t0``: departure time in the solution's time unit (CR3BP model time,
    or ephemeris seconds TDB)."""
    if best.mag2_ms <= 0 or second_impulse_flown(t0, best.t2, best.tof, best.mag2_ms):
        return best
    log.info("second impulse of %.3g m/s at %.6g after departure, after the encounter at %.6g (time units "
             "of the model), is not flown; the row is the one-impulse trajectory", best.mag2_ms, best.t2 - t0,
             best.tof)
    return replace(best, two=False, mag2_ms=0.0, t2=t0, dv2=np.zeros(3))


def _eph_block(eph_groups, row):
    key = (row["designation"], row["ca_tdb_jd"])
    if key not in eph_groups:
        raise KeyError(f"no ephemeris for {key[0]} at TDB JD {key[1]}")
    return eph_groups[key]




def departure_reach(dep: pd.Series, lpoint: str, departure_index: int, p: dict, mu: float, length_unit_km: float,
                    threads: int = 1) -> reach.Reach:
    """The reach cloud of one departure point (halo state ``dep``, synodic non-dimensional) with the
    ``impulsive`` settings ``p``: the search ceiling ``search_dv_ceiling_ms`` (m/s) and
    ``search_tof_ceiling_days`` in model units (the screen serves every budget and TOF limit below them),
    the ``reach`` sizes, seeds from ``p['seed']`` and the departure key."""
    u, r = units(length_unit_km), p["reach"]
    s0 = dep[list(ND_STATE)].to_numpy(dtype=float)
    cloud = reach.Cloud(r["n_traj"], r["n_check"], r["n_t"],
                        reach.departure_seed(p["seed"], lpoint, departure_index, "cloud"),
                        reach.departure_seed(p["seed"], lpoint, departure_index, "check"))
    return reach.Reach(s0, mu, p["search_dv_ceiling_ms"] * 1e-3 / u["V_kms"], p["search_tof_ceiling_days"] / u["T_days"],
                       cloud, threads=threads)


def reach_table(cands: pd.DataFrame, departures: pd.DataFrame, eph: pd.DataFrame, p: dict, mu: float,
                length_unit_km: float, threads: int = 1) -> pd.DataFrame:
    """Reach distance of every candidate (:mod:`.reach`): one cloud per departure point that has candidates,
    one synodic track per encounter. Columns: the key, ``reach_km`` (lower bound of the track's distance from
    the cloud, km), ``reach_gap_km`` (the cloud's gap, km), ``reach_ratio`` (their ratio) and ``screened``
    (ratio above ``impulsive.reach.factor`` and the screen on). ``p``: the ``impulsive`` settings; ``threads``:
    propagation threads of the clouds (the table does not depend on it). With ``impulsive.reach.enabled``
    false no cloud is built: the reach columns are NaN (not measured) and no candidate is screened (a run
    of a few candidates, ``neoflyby target``, where the clouds cost more than the searches they save)."""
    r = p["reach"]
    if not r.get("enabled", True):      # no clouds, no screen: every candidate is searched (reach not measured)
        out = cands[KEY].drop_duplicates().copy()
        for c in ("reach_km", "reach_gap_km", "reach_ratio"):
            out[c] = np.nan
        out["screened"] = False
        return out.sort_values(KEY).reset_index(drop=True)
    groups = dict(tuple(eph.groupby(["designation", "ca_tdb_jd"], sort=False)))
    deps = departures.set_index(["lpoint", "departure_index"])
    tracks = {}
    rows = []
    prog = Progress(log, len(cands), "candidates' reach distances")
    # one departure point at a time: its cloud (about 1.2 million points and their KD tree at 4,000 x 301)
    # is dropped before the next one is built
    for (lp, i), g in cands.groupby(["lpoint", "departure_index"], sort=True):
        cl = departure_reach(deps.loc[(lp, int(i))], lp, int(i), p, mu, length_unit_km, threads)
        log.info("reach cloud %s %d: %d points, gap %.4g km", lp, int(i), len(cl.points), cl.gap * length_unit_km)
        if not (np.isfinite(cl.gap) and cl.gap > 0.0):
            raise ValueError(f"reach screen: departure point {lp} {int(i)} has gap {cl.gap!r} (expected a positive "
                             f"finite distance; impulsive.reach.n_check = {r['n_check']})")
        for _, c in g.iterrows():
            key = (c["designation"], c["ca_tdb_jd"])
            if key not in tracks:
                tracks[key] = synodic_track(_eph_block(groups, c))
            t, X, V = tracks[key]
            dist = cl.distance(t, X, V, cl.gap / 10.0)
            rows.append({**{k: c[k] for k in KEY}, "reach_km": dist * length_unit_km,
                         "reach_gap_km": cl.gap * length_unit_km, "reach_ratio": dist / cl.gap})
            prog.update()
        del cl
    out = pd.DataFrame(rows, columns=KEY + ["reach_km", "reach_gap_km", "reach_ratio"])
    # no candidate (a selection the prune stage empties): the key keeps the candidates' types, so that the
    # batches' merge on it does not meet object columns
    out = out.astype({**cands[KEY].dtypes.to_dict(), "reach_km": float, "reach_gap_km": float,
                      "reach_ratio": float})
    out["screened"] = bool(r["screen"]) & (out["reach_ratio"] > float(r["factor"]))
    return out.sort_values(KEY).reset_index(drop=True)


REACH_COLS = ["reach_km", "reach_gap_km", "reach_ratio", "screened"]


def cr3bp_batch(cands: pd.DataFrame, reach_rows: pd.DataFrame, n_batches: int, batch: int) -> pd.DataFrame:
    """Candidates of CR3BP batch ``batch`` of ``n_batches`` with their reach columns (:func:`reach_table`):
    every ``n_batches``-th of the searched candidates and, separately, of the screened ones (both in key order,
    :func:`neoflyby.sharding.batch_interleaved`), so that every batch gets its share of the searched ones -
    a screened candidate costs nothing - and of each asteroid's, whose costs are alike. Every candidate is in
    exactly one batch; a candidate without a reach row is refused."""
    c = cands.drop(columns=[k for k in REACH_COLS if k in cands.columns]).merge(
        reach_rows[KEY + REACH_COLS], on=KEY, how="left", validate="one_to_one", indicator=True)
    missing = c[c["_merge"] != "both"]
    c = c.drop(columns="_merge")
    if len(missing):
        raise KeyError(f"reach table has no row for {len(missing)} candidates, e.g. "
                       f"{tuple(missing.iloc[0][KEY])}")
    c = c.sort_values(KEY).reset_index(drop=True)
    c["screened"] = c["screened"].astype(bool)
    parts = [g.iloc[batch_interleaved(len(g), n_batches, batch)] for g in (c[~c["screened"]], c[c["screened"]])]
    return pd.concat(parts).sort_values(KEY).reset_index(drop=True)


NOT_CONVERGED = "no converged trajectory below the search ceiling"


def tof_levels(p: dict) -> list:
    """The TOF levels of the search (days, ascending): ``impulsive.tof_levels_days`` below the ceiling, and the
    ceiling ``search_tof_ceiling_days`` itself last."""
    ceil = float(p["search_tof_ceiling_days"])
    return sorted({float(x) for x in p.get("tof_levels_days", []) if float(x) < ceil}) + [ceil]


def _cr3bp_record(c, prob: FlybyProblem, best, info, p: dict, window_tdb_jd, level_days: float,
                  extra: dict) -> dict:
    """The search row of candidate ``c`` (its CR3BP problem ``prob``) at TOF level ``level_days`` (days) from its
    cheapest design ``best`` (None: nothing converged). ``feasible`` here is the verdict at the search ceiling:
    re-propagated miss (:meth:`FlybyProblem.final_state`) below ``miss_max_km`` and departure inside the window;
    the budget and the TOF limit are applied later (:func:`select_designs`)."""
    u = units(prob.L)
    if best is None:
        rec = _blank(c, NOT_CONVERGED)
        rec.update({k: info.get(k) for k in ("n_eval", "solve_wall_s")}, **extra, tof_level_days=level_days)
        return rec
    best = as_flown(best, prob.t0)
    P, Va = hermite(prob.ast_t, prob.ast_X, prob.ast_V, best.t_enc)
    sf = prob.final_state(ImpulsiveDesign(best.dv1, best.t2, best.dv2, prob.t0 + best.tof))
    miss_km = float(np.linalg.norm(sf[:3] - P)) * prob.L
    tof_days = best.tof * u["T_days"]
    t_dep = best.t_enc - tof_days
    vrel = (sf[3:] - Va * u["T_days"]) * u["V_kms"]
    dv1_ms = best.dv1 / prob.dv_unit
    dv2_ms = best.dv2 / prob.dv_unit
    reason = ""
    if miss_km >= p["miss_max_km"]:
        reason = f"re-propagated miss {miss_km:.3g} km >= {p['miss_max_km']} km"
    elif best.total_ms > p["search_dv_ceiling_ms"] + 1e-9 or tof_days > level_days + 1e-6:
        reason = "dV or TOF above the search ceiling"
    elif not (window_tdb_jd[0] <= t_dep <= window_tdb_jd[1]):
        reason = "departure epoch outside the window"
    rec = {k: c[k] for k in KEY}
    rec.update({
        "feasible": reason == "", "reason": reason, "dv_total_ms": best.total_ms, "dv1_ms": best.mag1_ms,
        "dv2_ms": best.mag2_ms, "n_impulses": 2 if best.mag2_ms > 0 else 1,
        "t_dv2_days": (best.t2 - prob.t0) * u["T_days"] if best.mag2_ms > 0 else np.nan,
        "tof_days": tof_days, "departure_tdb_jd": t_dep, "encounter_tdb_jd": best.t_enc, "miss_km": miss_km,
        "v_flyby_kms": float(np.linalg.norm(vrel)), "dc_iterations": best.iterations, "source": best.source,
        **_vec_cols("dv1_syn", dv1_ms), **_vec_cols("dv2_syn", dv2_ms),
        **_vec_cols("dv1_in", synodic_vector_to_inertial(dv1_ms, t_dep)),
        **_vec_cols("dv2_in", synodic_vector_to_inertial(
            dv2_ms, t_dep + (best.t2 - prob.t0) * u["T_days"])),
        "ga_total_ms": info["ga_total_ms"], "one_impulse_ms": info["one_impulse_ms"],
        "polish_gain_ms": info["polish_gain_ms"], "n_eval": info["n_eval"], "solve_wall_s": info["solve_wall_s"],
        **extra, "tof_level_days": level_days,
    })
    return rec


def design_cr3bp(cands: pd.DataFrame, departures: pd.DataFrame, eph: pd.DataFrame, p: dict, mu: float,
                 length_unit_km: float, window_tdb_jd, memo: RowMemo | None = None) -> pd.DataFrame:
    """CR3BP search rows of the candidates (01 section 4.1), one per (candidate, TOF level of
    :func:`tof_levels`), searched once to the ceiling ``search_dv_ceiling_ms`` / ``search_tof_ceiling_days``
    (:func:`neoflyby.impulsive.search.design_levels`). Candidates with reach columns (:func:`cr3bp_batch`) keep
    them in their rows, and a screened one gets infeasible rows with reason :data:`SCREENED` and no search.
    ``memo`` (:class:`neoflyby.rowmemo.RowMemo`) serves a candidate whose row, departure point and asteroid
    track it has seen with the same settings and code."""
    has_reach = "screened" in cands.columns
    levels = tof_levels(p)
    groups = dict(tuple(eph.groupby(["designation", "ca_tdb_jd"], sort=False)))
    deps = departures.set_index(["lpoint", "departure_index"])
    memo = memo or RowMemo(None, "impulsive_cr3bp", {})
    rows = []
    prog = Progress(log, len(cands), "CR3BP candidates designed")
    for _, c in cands.iterrows():
        extra = {k: float(c[k]) for k in REACH_COLS[:3]} if has_reach else {}
        if has_reach and c["screened"]:
            rows += [{**_blank(c, SCREENED), **extra, "n_eval": 0, "solve_wall_s": 0.0, "tof_level_days": lv}
                     for lv in levels]
            prog.update()
            continue
        d = deps.loc[(c["lpoint"], int(c["departure_index"]))]
        d = pd.Series(d, index=d.index)
        e = _eph_block(groups, c)

        def compute(c=c, d=d, e=e, extra=extra):
            prob = FlybyProblem.cr3bp(d, e, mu, length_unit_km)
            st = search.Setup.from_problem(prob, p["search_dv_ceiling_ms"], p["search_tof_ceiling_days"])
            found = search.design_levels(st, search.Effort.of(p), candidate_seed(p["seed"], c),
                                         tof_levels=[prob.days(lv) for lv in levels[:-1]])
            return [_cr3bp_record(c, prob, best, info, p, window_tdb_jd, lv, extra)
                    for lv, (best, info) in zip(levels, found)]

        rows += memo.get((c, d, e), compute)
        prog.update()
    return finish_rows(rows, also=["n_eval", "solve_wall_s", "tof_level_days", *(REACH_COLS[:3] if has_reach else [])])


def select_level(levels, tof_max_days: float) -> float:
    """The searched TOF level that answers a TOF limit of ``tof_max_days`` (days): the longest level not above
    it. A limit between two levels is answered by the shorter one (every design is valid, the cheapest between
    the levels may be missed); a limit below the shortest level or above the ceiling is refused."""
    levels = sorted(float(x) for x in levels)
    if tof_max_days > levels[-1] + 1e-9:
        raise ValueError(f"TOF limit {tof_max_days:g} d is above the search ceiling {levels[-1]:g} d "
                         "(impulsive.search_tof_ceiling_days)")
    fit = [lv for lv in levels if lv <= tof_max_days + 1e-9]
    if not fit:
        raise ValueError(f"TOF limit {tof_max_days:g} d is below the shortest searched level {levels[0]:g} d "
                         "(impulsive.tof_levels_days)")
    return fit[-1]


def _limit_reasons(rows: pd.DataFrame, dv_max_ms: float, tof_max_days: float) -> pd.Series:
    """The filter's verdict on search rows: "" when feasible at the ceiling and within the budget and limit."""
    reason = rows["reason"].astype(object).fillna("").copy()
    ok = rows["feasible"].astype(bool)
    over_dv = ok & (rows["dv_total_ms"] > dv_max_ms + 1e-9)
    over_tof = ok & ~over_dv & (rows["tof_days"] > tof_max_days + 1e-6)
    reason[over_dv] = [f"dV {v:.2f} m/s above the budget impulsive.dv_max_ms = {dv_max_ms:g}"
                       for v in rows.loc[over_dv, "dv_total_ms"]]
    reason[over_tof] = [f"TOF {v:.1f} d above the limit impulsive.tof_max_days = {tof_max_days:g}"
                        for v in rows.loc[over_tof, "tof_days"]]
    return reason


def select_designs(search_rows: pd.DataFrame, dv_max_ms: float, tof_max_days: float) -> pd.DataFrame:
    """The design table under a dV budget (m/s) and a TOF limit (days) from the CR3BP search rows
    (:func:`design_cr3bp`): per candidate the row of the level :func:`select_level` picks, ``ceiling_feasible``
    (its verdict at the search ceiling), ``feasible`` (also within the budget and limit) and the reason.
    One row per candidate, in the search rows' order; the result does not depend on how the search was
    sharded, and a budget or limit change never reruns the search (issue 32 point 2)."""
    if not len(search_rows):
        out = search_rows.drop(columns=["tof_level_days"], errors="ignore").copy()
        out["ceiling_feasible"] = pd.Series(dtype=bool)
        return out
    level = select_level(search_rows["tof_level_days"].unique(), tof_max_days)
    out = search_rows[np.isclose(search_rows["tof_level_days"].to_numpy(dtype=float), level)].copy()
    dup = out.duplicated(KEY)
    if dup.any():
        raise ValueError(f"search rows hold {int(dup.sum())} duplicate candidates at TOF level {level:g} d, e.g. "
                         f"{tuple(out.loc[dup].iloc[0][KEY])}")
    out["ceiling_feasible"] = out["feasible"].to_numpy(dtype=bool)
    out["reason"] = _limit_reasons(out, dv_max_ms, tof_max_days).astype("string")
    out["feasible"] = (out["reason"] == "").to_numpy(dtype=bool)
    return out.reset_index(drop=True)


def select_ephemeris(search_rows: pd.DataFrame, cr3bp: pd.DataFrame, dv_max_ms: float,
                     tof_max_days: float) -> pd.DataFrame:
    """The ephemeris-model design table under a budget and a TOF limit: the ephemeris search rows
    (:func:`design_ephemeris`, one per CR3BP row feasible at the ceiling) of the candidates whose CR3BP design
    is feasible under them (``cr3bp``: :func:`select_designs`'s table, the study's order: CR3BP first), with
    ``ceiling_feasible``, ``feasible`` and the reason as :func:`select_designs`."""
    keep = cr3bp.loc[cr3bp["feasible"].astype(bool), KEY]
    if not len(search_rows):
        out = search_rows.copy()
        out["ceiling_feasible"] = pd.Series(dtype=bool)
        return out
    out = search_rows.merge(keep, on=KEY, how="inner", validate="one_to_one")
    missing = len(keep) - len(out)
    if missing:
        raise ValueError(f"{missing} CR3BP-feasible candidates have no ephemeris-model search row (the "
                         "ephemeris search designs every CR3BP row feasible at the search ceiling)")
    out["ceiling_feasible"] = out["feasible"].to_numpy(dtype=bool)
    out["reason"] = _limit_reasons(out, dv_max_ms, tof_max_days).astype("string")
    out["feasible"] = (out["reason"] == "").to_numpy(dtype=bool)
    return out.reset_index(drop=True)


def warm_design(st, c, p: dict, max_iter: int = 200):
    """Ephemeris-model solution continued from the CR3BP row ``c``: its impulses mapped to ECLIPJ2000 axes
    (the row's ``dv*_in_*`` columns), its t_dv2 and TOF, as the start of the polish (SLSQP on impulses, t_dv2
    and TOF under the flyby constraint; magnitudes free); where that fails, the mid-course re-targetings of
    the mapped dv1 (:func:`neoflyby.impulsive.search.midcourse_designs` at
    :data:`neoflyby.impulsive.search.MIDCOURSE_FRACTIONS` of the TOF and at the row's own t_dv2) and their polish; then the primer-vector second impulse where it pays
    (:func:`neoflyby.impulsive.search.primer_polished`). Returns (Solution, info), or (None, info) when
    neither the polish nor a mid-course design ends on a flyby within the dV budget (the caller then runs the
    full search). A mid-course design is accepted without the GA search even where the GA might find a
    cheaper one: on the design reference's 103 judged problems every warm design was within max(0.5 m/s,
    2 %) of the reference (issue 32)."""
    t0 = time.perf_counter()
    two = bool(c["n_impulses"] == 2 and c["dv2_ms"] > 0)
    dv1 = np.array([c[f"dv1_in_{a}_ms"] for a in "xyz"]) * 1e-3
    dv2 = np.array([c[f"dv2_in_{a}_ms"] for a in "xyz"]) * 1e-3 if two else np.zeros(3)
    t2 = st.t0 + (float(c["t_dv2_days"]) * 86400.0 if two else 0.0)
    tof = float(c["tof_days"]) * 86400.0
    start = search.Solution(True, two, float(c["dv1_ms"]), float(c["dv2_ms"]) if two else 0.0, t2, dv1, dv2, tof,
                            st.t0 + tof, np.nan, 0, source="warm")
    sol = search.polish(st, start, max_iter=max_iter)
    info = {"n_eval": 0, "ga_total_ms": np.nan, "one_impulse_ms": np.nan, "polish_gain_ms": 0.0,
            "solve_wall_s": time.perf_counter() - t0}
    if sol is None or not sol.ok or sol.total_ms > st.dv_max_ms:
        # the mapped impulses do not polish to a flyby: keep dv1 and TOF, re-target with a mid-course impulse
        # (at the CR3BP design's own t_dv2 from its dv2, and at 0.3, 0.5, 0.7 of the TOF), then polish those
        t2s = [st.t0 + f * tof for f in search.MIDCOURSE_FRACTIONS] + ([t2] if two else [])
        dv2s = [np.zeros(3)] * len(search.MIDCOURSE_FRACTIONS) + ([dv2] if two else [])
        mids = search.midcourse_designs(st, dv1, tof, t2s, dv2s)
        pol = [q for q in (search.polish(st, m, max_iter=max_iter) for m in mids) if q is not None and q.ok]
        for q in pol:
            q.source = "midcourse polish"
        cands = [q for q in pol + mids if q.total_ms <= st.dv_max_ms and q.tof <= st.tof_max * (1 + 1e-9)]
        info["midcourse_starts"] = len(mids)
        if not cands:
            info["solve_wall_s"] = time.perf_counter() - t0
            return None, info
        sol = min(cands, key=lambda q: q.total_ms)
    sol.source = "warm" if sol.source in ("polish", "warm") else "warm " + sol.source
    # a one-impulse continuation may be improvable by a second impulse (primer vector > 1 somewhere)
    sol = search.primer_polished(st, [sol], sol, info)
    info["solve_wall_s"] = time.perf_counter() - t0
    return sol, info


def _same_design(a: pd.Series, b: pd.Series) -> bool:
    """Whether two CR3BP search rows of one candidate hold the same design: every column of
    :func:`neoflyby.rowmemo.row_part` but the TOF level and the ceiling verdict equal (NaN equal to NaN)."""
    pa_, pb_ = (row_part(x, exclude=("ceiling_feasible", "tof_level_days")) for x in (a, b))
    if pa_.keys() != pb_.keys():
        return False
    for k, va in pa_.items():
        vb = pb_[k]
        if va is vb:
            continue
        try:
            if pd.isna(va) and pd.isna(vb):
                continue
        except (TypeError, ValueError):
            pass
        if va != vb:
            return False
    return True


def design_ephemeris(cr: pd.DataFrame, departures: pd.DataFrame, eph: pd.DataFrame, p: dict, pe: dict,
                     memo: RowMemo | None = None, ceiling_rows: pd.DataFrame | None = None) -> pd.DataFrame:
    """Ephemeris-model search rows of the CR3BP rows feasible at the search ceiling (``ceiling_feasible`` of
    :func:`select_designs`; ``feasible`` for a table without it), 01 section 4.1, fixed departure epoch. The
    search reaches the dV ceiling ``search_dv_ceiling_ms`` like the CR3BP one, its TOF is bounded by the
    CR3BP row's TOF level;
    ``feasible`` is the verdict there (miss), the budget and limit are applied by :func:`select_ephemeris`.
    With ``ephemeris_model.warm_start`` the CR3BP solution is first continued by the corrector
    (:func:`warm_design`) and the GA search runs only where that fails. ``memo`` serves a row whose CR3BP
    design (not its filter verdict), TOF level, departure point and asteroid track it has seen.

    ``ceiling_rows`` (the CR3BP search rows at the ceiling level, :func:`select_designs` at the ceiling) makes
    a TOF limit below the ceiling a filter where it can be one (issue 32 point 2): for a row of a shorter level
    whose CR3BP design is the ceiling level's own (:func:`_same_design`: the cheapest design at the ceiling
    already fits the level), the ephemeris-model design of the ceiling row is computed (or served: the default
    run has it) and used when it is feasible with a TOF within the level, since it is the best design of a
    search over a superset of the level's trajectories; only otherwise (the n-body design drifts above the
    level, or fails) is the search bounded by the level run. The result is the same whether the ceiling row
    was computed before (a what-if from a finished run) or now (a run from empty with the shorter limit).
    ``counts`` in ``df.attrs``: ``from_ceiling_level`` rows taken from the ceiling row."""
    groups = dict(tuple(eph.groupby(["designation", "ca_tdb_jd"], sort=False)))
    deps = departures.set_index(["lpoint", "departure_index"])
    memo = memo or RowMemo(None, "impulsive_ephemeris", {})
    rows = []
    gate = "ceiling_feasible" if "ceiling_feasible" in cr.columns else "feasible"
    feas = cr[cr[gate].astype(bool)]
    prog = Progress(log, len(feas), "ephemeris-model candidates designed")
    ceil_of = {} if ceiling_rows is None else {tuple(r[k] for k in KEY): r for _, r in ceiling_rows.iterrows()}
    n_up = 0
    for _, c in feas.iterrows():
        d = deps.loc[(c["lpoint"], int(c["departure_index"]))]
        d = pd.Series(d, index=d.index)
        e = _eph_block(groups, c)
        level = float(c.get("tof_level_days", p["search_tof_ceiling_days"]))
        r = ceil_of.get(tuple(c[k] for k in KEY))
        if r is not None and bool(r["ceiling_feasible"]) and level < float(r["tof_level_days"]) - 1e-9 \
                and _same_design(c, r):
            up = memo.get((row_part(r, exclude=("ceiling_feasible",)), d, e),
                          lambda r=r, d=d, e=e: _ephemeris_record(r, d, e, p, pe))
            if bool(up["feasible"]) and float(up["tof_days"]) <= level + 1e-6:
                rows.append(up)
                n_up += 1
                prog.update()
                continue
        # the TOF level stays in the key: it bounds this search (a CR3BP design of 118 d can continue to 126 d
        # in the n-body model, which a 120-d limit would then refuse)
        part = row_part(c, exclude=("ceiling_feasible",))
        rows.append(memo.get((part, d, e), lambda c=c, d=d, e=e: _ephemeris_record(c, d, e, p, pe)))
        prog.update()
    out = finish_rows(rows)
    out.attrs["counts"] = {"from_ceiling_level": n_up}
    return out


def _ephemeris_record(c, d, e, p: dict, pe: dict) -> dict:
    """The ephemeris-model search row of the CR3BP row ``c`` (departure point ``d``, ephemeris block ``e``): dV
    to the ceiling, TOF bounded by the CR3BP row's TOF level (``tof_level_days``; the ceiling without one)."""
    t_dep = float(c["departure_tdb_jd"])
    tof_bound = float(c.get("tof_level_days", p["search_tof_ceiling_days"]))
    dv1_dir = np.array([c["dv1_syn_x_ms"], c["dv1_syn_y_ms"], c["dv1_syn_z_ms"]])
    prob = FlybyProblem.ephemeris(d, e, t_dep, pe["bodies"], pe["gr"], dv1_dir_syn=dv1_dir)
    st = search.Setup.from_problem(prob, p["search_dv_ceiling_ms"], tof_bound,
                                   reselect_iters=pe.get("encounter_reselect_iters", 4))
    t2_guess = (c["t_dv2_days"] if np.isfinite(c["t_dv2_days"]) else 0.5 * c["tof_days"]) * 86400.0
    seeds = [[t2_guess, c["dv1_ms"], c["dv2_ms"]]]
    best = None
    if pe.get("warm_start", False):
        best, info = warm_design(st, c, p)
    if best is None:
        best, info = search.design(st, search.Effort.of(p, pe, grid=False), candidate_seed(p["seed"] + 1, c), seeds)
    if best is None:
        rec = _blank(c, "no converged ephemeris-model trajectory below the search ceiling")
        rec.update({"departure_tdb_jd": t_dep, "n_eval": info.get("n_eval"), "solve_wall_s": info.get("solve_wall_s"),
                    "dv_total_cr3bp_ms": c["dv_total_ms"], "tof_cr3bp_days": c["tof_days"]})
        return rec
    best = as_flown(best, st.t0)
    P, Va = hermite(st.ast_t, st.ast_X, st.ast_V, best.t_enc)
    sf = prob.final_state(ImpulsiveDesign(best.dv1, best.t2, best.dv2, st.t0 + best.tof))
    miss_km = float(np.linalg.norm(sf[:3] - P))
    reason = ""
    if miss_km >= p["miss_max_km"]:
        reason = f"re-propagated miss {miss_km:.3g} km >= {p['miss_max_km']} km"
    elif best.total_ms > p["search_dv_ceiling_ms"] + 1e-9 or best.tof / 86400.0 > tof_bound + 1e-6:
        reason = "dV or TOF above the search ceiling"
    rec = {k: c[k] for k in KEY}
    rec.update({
        "feasible": reason == "", "reason": reason, "dv_total_ms": best.total_ms, "dv1_ms": best.mag1_ms,
        "dv2_ms": best.mag2_ms, "n_impulses": 2 if best.mag2_ms > 0 else 1,
        "t_dv2_days": (best.t2 - st.t0) / 86400.0 if best.mag2_ms > 0 else np.nan,
        "tof_days": best.tof / 86400.0, "departure_tdb_jd": t_dep,
        "encounter_tdb_jd": float(ts.et_to_jd(best.t_enc)), "miss_km": miss_km,
        "v_flyby_kms": float(np.linalg.norm(sf[3:] - Va)), "dc_iterations": best.iterations,
        "source": best.source, **_vec_cols("dv1_in", best.dv1 * 1e3), **_vec_cols("dv2_in", best.dv2 * 1e3),
        **{f"dep_{k}": float(v) for k, v in zip(STATE_COLS, st.s0)},
        "ga_total_ms": info["ga_total_ms"], "one_impulse_ms": info["one_impulse_ms"],
        "polish_gain_ms": info["polish_gain_ms"], "n_eval": info["n_eval"], "solve_wall_s": info["solve_wall_s"],
        "dv_total_cr3bp_ms": c["dv_total_ms"], "tof_cr3bp_days": c["tof_days"],
    })
    return rec
