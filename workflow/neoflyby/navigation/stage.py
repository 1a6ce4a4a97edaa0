"""Navigation stage tables: analysed cases, ground campaign, Monte Carlo per strategy, sensitivity scenarios.

Analysed asteroids (02 section 2): feasible ephemeris-model impulsive rows
with dV <= ``dv_max_analysed_ms`` (75 m/s, so >= 5 m/s are left for TCMs),
per (asteroid encounter, L-point) the departure points of the smallest
(``min_dv``) and largest (``max_dv``) nominal dV, kept when the asteroid is
visible from the spacecraft more than ``min_visible_h`` (6 h) before the
flyby at the scenario's V_lim. Per-case seeds derive from ``seed`` and the
case key (deterministic).
"""

from __future__ import annotations

import logging
import time as _time
from dataclasses import dataclass

import numpy as np
import pandas as pd

from .. import timescales as ts
from ..interpolation import hermite
from ..dynamics import nbody
from ..rowmemo import RowMemo, row_part
from ..runlog import Progress
from . import ground as gr
from . import knowledge
from . import montecarlo as mc
from . import reference
from . import schedule as sch

from ..seeds import derive
from ..dynamics.nbody import sample_orbit

# the per-case knowledge of the flyby miss just before and at the first asteroid observation (knowledge.detection_fall)
DETECTION_COLS = ("rel_3s_before_detection_km", "rel_3s_at_detection_km")
# the columns of a Monte Carlo table without any case (no feasible ephemeris-model flyby in the run)
# every column of the Monte Carlo tables (the rows of _case_rows and outcome): an empty batch writes them all;
# tests/test_workflow.py checks them against a full run's tables
BASELINE_EMPTY_COLS = ["designation", "ca_tdb_jd", "lpoint", "case", "departure_index", "dv_nominal_ms", "vlim",
                       "dv_budget_ms", "visible_h", "planet_obs_share", "retarget_dv_ms", "n_obs", "n_tcm1_candidates",
                       "n_tcm2_candidates", *DETECTION_COLS, "strategy", "visible", *mc.SUMMARY_COLS, "sim_wall_s",
                       "case_wall_s"]
SCENARIO_EMPTY_COLS = ["scenario", "designation", "ca_tdb_jd", "lpoint", "outcome", "best_sma_3sigma_km",
                       "min_over_budget_share", "cases_visible"]

log = logging.getLogger("neoflyby")
CASE_KEY = ["designation", "ca_tdb_jd", "lpoint", "case"]


def analysed_cases(imp: pd.DataFrame, p: dict) -> pd.DataFrame:
    f = imp[imp["feasible"] & (imp["dv_total_ms"] <= p["dv_max_analysed_ms"])]
    rows = []
    for (des, ca, lp), g in f.groupby(["designation", "ca_tdb_jd", "lpoint"], sort=True):
        g = g.sort_values("dv_total_ms")
        rows.append(g.iloc[0].to_dict() | {"case": "min_dv"})
        if len(g) > 1:
            rows.append(g.iloc[-1].to_dict() | {"case": "max_dv"})
    return pd.DataFrame(rows)


def _last_obs_jd(s) -> float | None:
    try:
        d = pd.Timestamp(str(s))
    except (ValueError, TypeError):
        return None
    return float((d - pd.Timestamp("2000-01-01T12:00:00")).total_seconds() / 86400.0 + 2451545.0)


def _asteroid_at(eph_block, t_s):
    e = eph_block.sort_values("tdb_jd")
    tt = ts.jd_to_et(e["tdb_jd"].to_numpy())
    S = e[["x_km", "y_km", "z_km", "vx_kms", "vy_kms", "vz_kms"]].to_numpy()
    P, V = hermite(tt, np.ascontiguousarray(S[:, :3]), np.ascontiguousarray(S[:, 3:]), t_s)
    return np.concatenate([P, V])


def _cov_at_encounter(cov_row, phi_to_tf: np.ndarray) -> np.ndarray:
    C = np.array([[cov_row[f"cov_{i}{j}"] for j in range(6)] for i in range(6)], dtype=float)
    return phi_to_tf @ C @ phi_to_tf.T


def ground_rows(cases: pd.DataFrame, catalog: pd.DataFrame, cov: pd.DataFrame, eph: pd.DataFrame, p: dict,
                pn: dict):
    """One campaign per (asteroid encounter, L-point), before the earliest departure of its cases.

    Returns (table, {(designation, ca_tdb_jd, lpoint): post-campaign covariance at each case's encounter epoch
    function}) - the covariance is mapped to a case's own flyby epoch by the STM. No case: the table of
    :func:`empty_ground`, with every column."""
    ctx = nbody.make_context(bodies=pn["bodies"], gr=pn["gr"])
    cat = catalog.drop_duplicates("designation").set_index("designation")
    covi = cov.set_index(["designation", "ca_tdb_jd"])
    groups = dict(tuple(eph.groupby(["designation", "ca_tdb_jd"], sort=False)))
    rows, post = [], {}
    for (des, ca, lp), g in cases.groupby(["designation", "ca_tdb_jd", "lpoint"], sort=True):
        c = covi.loc[(des, ca)]
        t_cov = float(ts.jd_to_et(c["epoch_tdb_jd"]))
        blk = groups[(des, ca)]
        state_c = _asteroid_at(blk, t_cov)
        P_c = np.array([[c[f"cov_{i}{j}"] for j in range(6)] for i in range(6)], dtype=float)
        t_dep = float(ts.jd_to_et(g["departure_tdb_jd"].min()))
        k = cat.loc[des]
        G = float(k["G"]) if np.isfinite(k["G"]) else 0.15
        known = gr.Known(float(k["H"]), G, float(k["arc_days"]), _last_obs_jd(k["last_obs"]))
        res = gr.campaign(ctx, state_c, t_cov, t_dep, P_c, known, pn["ground"], not_before_tdb_jd=float(k["epoch_tdb_jd"]))
        post[(des, ca, lp)] = (t_cov, state_c, res["P_after"])
        extra = {"post_epoch_tdb_jd": float(c["epoch_tdb_jd"]),
                 **{f"post_state_{i}": float(state_c[i]) for i in range(6)},
                 **{f"post_cov_{i}{j}": float(res["P_after"][i, j]) for i in range(6) for j in range(6)}}
        rows.append(extra | {"designation": des, "ca_tdb_jd": ca, "lpoint": lp, "observable": res["observable"],
                     "arc_before_days": res["arc_before_days"], "arc_after_days": res["arc_after_days"],
                     "sigma3_before_km": res["sigma3_before_km"], "sigma3_after_km": res["sigma3_after_km"],
                     "window_start_tdb_jd": res["window_start_tdb_jd"], "n_campaign_obs": res["n_campaign_obs"],
                     "v_min_before_departure": res["v_min_before_departure"], "departure_tdb_jd": g["departure_tdb_jd"].min()})
    return (pd.DataFrame(rows) if rows else empty_ground()), post


GROUND_COLS = ["designation", "ca_tdb_jd", "lpoint", "observable", "arc_before_days", "arc_after_days",
               "sigma3_before_km", "sigma3_after_km", "window_start_tdb_jd", "n_campaign_obs",
               "v_min_before_departure", "departure_tdb_jd", "post_epoch_tdb_jd",
               *[f"post_state_{i}" for i in range(6)], *[f"post_cov_{i}{j}" for i in range(6) for j in range(6)]]


def empty_ground() -> pd.DataFrame:
    """The ground-campaign table without a case (no analysed flyby), with every column of :func:`ground_rows`."""
    return pd.DataFrame({c: pd.Series(dtype=object if c in ("designation", "lpoint") else
                                      bool if c == "observable" else float) for c in GROUND_COLS})


def post_from_table(ground: pd.DataFrame) -> dict:
    """The (epoch s, state, post-campaign covariance) entries of :func:`ground_rows` from its artifact."""
    out = {}
    for _, g in ground.iterrows():
        P = np.array([[g[f"post_cov_{i}{j}"] for j in range(6)] for i in range(6)], dtype=float)
        out[(g["designation"], g["ca_tdb_jd"], g["lpoint"])] = (
            float(ts.jd_to_et(g["post_epoch_tdb_jd"])), np.array([g[f"post_state_{i}"] for i in range(6)]), P)
    return out


def groups_of_batch(cases: pd.DataFrame, n_batches: int, batch: int) -> pd.DataFrame:
    """The cases whose (asteroid encounter, L-point) group falls in ``batch`` (groups dealt round-robin)."""
    keys = sorted({(r.designation, float(r.ca_tdb_jd), r.lpoint) for r in cases.itertuples()})
    mine = {k for i, k in enumerate(keys) if i % n_batches == batch}
    m = [(r.designation, float(r.ca_tdb_jd), r.lpoint) in mine for r in cases.itertuples()]
    return cases[np.array(m, bool)] if len(cases) else cases


def case_model(row, eph_block, post_entry, pn: dict, vlim: float, doppler_days=None, cache: dict | None = None):
    """Reference, schedule and linear model of one case.

    ``cache`` (a dict the caller keeps across calls, e.g. over the sensitivity scenarios of one batch): the
    reference trajectory with its STMs and the asteroid covariance at the flyby depend on the case only, not
    on V_lim, Doppler or the dV budget; with a cache they are built once per case and reused (the same
    deterministic function of the same inputs, so the results are unchanged). The key is the case (CASE_KEY,
    departure, TOF), so one cache serves one batch's cases and inputs. A reference takes up to 4.9 MB (a 150-day
    case on the 30-min grid; 34 cases of a full-run batch: at most 170 MB). The schedule and the model are rebuilt
    per call: a model takes 1.3 times its reference, and one per (V_lim, Doppler) would hold 6 per case."""
    key = tuple(row[c] for c in CASE_KEY) + (float(row["departure_tdb_jd"]), float(row["tof_days"]))
    if cache is not None and key in cache:
        ref, P_tf = cache[key]
    else:
        ref, P_tf = _reference_and_covariance(row, eph_block, post_entry, pn)
        if cache is not None:
            cache[key] = (ref, P_tf)
    H = float(row["H"])
    G = float(row["G"]) if np.isfinite(row.get("G", np.nan)) else 0.15
    s = sch.build(ref, H, G, pn, vlim, doppler_days)
    return ref, s, mc.Model(ref, s, pn, P_tf)


def _reference_and_covariance(row, eph_block, post_entry, pn: dict):
    """The reference trajectory of a case (STMs on the ``grid_min`` grid, ECLIPJ2000, km, km/s, TDB seconds)
    and the post-campaign asteroid covariance (6 x 6, km, km/s) mapped to its flyby epoch."""
    t0 = float(ts.jd_to_et(row["departure_tdb_jd"]))
    tf = t0 + float(row["tof_days"]) * 86400.0
    n = int(np.ceil((tf - t0) / (pn["grid_min"] * 60.0)))
    grid = np.linspace(t0, tf, n + 1)
    ref = reference.build(row, eph_block, grid, pn["bodies"], pn["gr"])
    t_cov, state_c, P_after = post_entry
    # covariance at this case's flyby epoch (the campaign's is at the catalogue encounter epoch)
    ctx = nbody.make_context(bodies=pn["bodies"], gr=pn["gr"])
    Y = sample_orbit(ctx, t_cov, state_c, np.array([tf]), stm=True)[0]
    P_tf = _cov_at_encounter({f"cov_{i}{j}": P_after[i, j] for i in range(6) for j in range(6)},
                             Y[6:].reshape(6, 6))
    return ref, P_tf


# navigation keys that do not change a case's rows, or that montecarlo_rows receives as arguments (they enter
# the row memo's key as parts): case selection, outcome thresholds, the ground campaign (its result is a part)
MEMO_FREE_KEYS = ("vlim", "runs", "strategies", "dv_budget_ms", "seed", "scenarios", "n_batches",
                  "dv_max_analysed_ms", "accurate_km", "large_apriori_km", "max_over_budget_share", "ground")


def memo_settings(pn: dict) -> dict:
    """The navigation settings that change a case's Monte Carlo rows besides the arguments of
    :func:`montecarlo_rows` (the row memo's settings: :data:`MEMO_FREE_KEYS` left out)."""
    return {k: v for k, v in pn.items() if k not in MEMO_FREE_KEYS}


@dataclass(frozen=True)
class Scenario:
    """One Monte Carlo set-up of the analysed cases (02 sections 4-5): the guidance ``strategies``, ``runs`` per
    strategy, the visibility limit ``vlim`` (V magnitude), the mission dV budget ``budget_ms`` (m/s; the TCMs get
    what the nominal flyby leaves, :meth:`Reference.tcm_budget_ms`), the ``seed`` the runs' seeds derive from,
    ``doppler_days`` (Doppler-only navigation for that many days; None: none) and the ``label`` (the seeds'
    derivation and the memo's key)."""

    strategies: tuple
    runs: int
    vlim: float
    budget_ms: float
    seed: int
    doppler_days: float | None = None
    label: str = "baseline"
    dv_magnitude_pct: float | None = None    # the thruster's magnitude accuracy (% 3-sigma); None: the settings'
    draws: str | None = None                 # the label the runs' seeds derive from; None: ``label``

    @classmethod
    def baseline(cls, pn: dict) -> "Scenario":
        """The baseline run of the navigation settings ``pn``: every configured strategy."""
        return cls(tuple(pn["strategies"]), pn["runs"], pn["vlim"], pn["dv_budget_ms"], pn["seed"])

    @classmethod
    def sensitivity(cls, pn: dict) -> list["Scenario"]:
        """The sensitivity scenarios of 02 (``navigation.scenarios``): each V_lim, each dV budget, the Doppler
        case and each thruster accuracy at each of its budgets, two TCMs, at the scenarios' run count."""
        sc = pn["scenarios"]
        # values as configured: the rows carry vlim and the budget with the config's types
        one = {"strategies": ("two_tcm",), "runs": sc["runs"], "seed": pn["seed"]}
        out = [cls(vlim=v, budget_ms=pn["dv_budget_ms"], label=f"vlim{v:g}", **one) for v in sc["vlim"]]
        out += [cls(vlim=pn["vlim"], budget_ms=b, label=f"dv{b:g}", **one) for b in sc["dv_budget_ms"]]
        out += [cls(vlim=pn["vlim"], budget_ms=pn["dv_budget_ms"], doppler_days=sc["doppler_days"],
                    label="doppler", **one)]
        # the thruster scenarios draw the runs of the baseline-budget V_lim scenario (common random numbers):
        # across accuracies and budgets only the setting changes, not the sampled errors
        return out + [cls(vlim=pn["vlim"], budget_ms=b, dv_magnitude_pct=pct, label=f"thruster{pct:g}_dv{b:g}",
                          draws=f"vlim{pn['vlim']:g}", **one)
                      for pct in sc.get("thruster_pct", []) for b in sc.get("thruster_dv_budget_ms", [])]

    def settings(self, pn: dict) -> dict:
        """The navigation settings ``pn`` under this scenario (its thruster accuracy in place of the settings')."""
        return pn if self.dv_magnitude_pct is None else {**pn, "dv_magnitude_pct": self.dv_magnitude_pct}

    def key(self) -> list:
        """The scenario's part of a case's memo key: the thruster accuracy and the draws' label only where the
        scenario sets them, so the key parts of the other scenarios are those of runs before them (the memo's code
        salt still changes with the navigation code)."""
        k = [list(self.strategies), int(self.runs), float(self.vlim), float(self.budget_ms), int(self.seed),
             self.doppler_days, self.label]
        return k if self.dv_magnitude_pct is None and self.draws is None else \
            k + [None if self.dv_magnitude_pct is None else float(self.dv_magnitude_pct), self.draws]


def montecarlo_rows(cases, ground_post, eph, catalog, pn: dict, sc: Scenario, cache: dict | None = None,
                    memo: RowMemo | None = None):
    """Per (case, strategy) statistics rows plus per-case facts of the scenario ``sc``; ``cache``: see
    :func:`case_model`. ``memo`` (settings :func:`memo_settings`) serves a case whose design row, asteroid
    track, post-campaign covariance and scenario (:meth:`Scenario.key`) it has seen."""
    cat = catalog.drop_duplicates("designation").set_index("designation")
    groups = dict(tuple(eph.groupby(["designation", "ca_tdb_jd"], sort=False)))
    memo = memo or RowMemo(None, "navigation", {})
    out = []
    prog = Progress(log, len(cases), f"{sc.label} Monte Carlo cases")
    for _, r in cases.iterrows():
        r = dict(r)
        k = cat.loc[r["designation"]]
        r["H"], r["G"] = float(k["H"]), float(k["G"])
        block = groups[(r["designation"], r["ca_tdb_jd"])]
        post = ground_post[(r["designation"], r["ca_tdb_jd"], r["lpoint"])]
        parts = (row_part(pd.Series(r), exclude=("ceiling_feasible", "tof_level_days")), block,
                 [post[0], np.asarray(post[1]), np.asarray(post[2])], sc.key())
        out += memo.get(parts, lambda r=r, block=block, post=post: _case_rows(r, block, post, pn, sc, cache))
        prog.update()
    df = pd.DataFrame(out)
    if len(df):      # cases none of which is visible have no statistics: the columns are there, empty (NaN)
        for c in (*mc.SUMMARY_COLS, *DETECTION_COLS):
            if c not in df.columns:
                df[c] = np.nan
    return df


def _case_rows(r: dict, block, post, pn: dict, sc: Scenario, cache) -> list:
    """The rows of one case (:func:`montecarlo_rows`): one per strategy, or one 'not visible' row."""
    t_start = _time.perf_counter()
    base = {c: r[c] for c in CASE_KEY} | {"departure_index": int(r["departure_index"]),
                                          "dv_nominal_ms": float(r["dv_total_ms"]), "vlim": sc.vlim,
                                          "dv_budget_ms": sc.budget_ms}
    pn = sc.settings(pn)
    ref, s, model = case_model(pd.Series(r), block, post, pn, sc.vlim, sc.doppler_days, cache)
    base |= {"visible_h": s.visible_h, "planet_obs_share": s.planet_share, "retarget_dv_ms": ref.retarget_dv_ms,
             "n_obs": int(s.obs_idx.size), "n_tcm1_candidates": int(s.tcm1_idx.size),
             "n_tcm2_candidates": int(s.tcm2_idx.size)}
    if s.visible_h <= pn["min_visible_h"]:
        return [base | {"strategy": "", "visible": False}]
    # what the estimator knows of the flyby miss just before and at the first asteroid observation (02 section
    # 5: the relative navigation's knowledge falls at detection), from the model's covariances (no sampling)
    base |= dict(zip(DETECTION_COLS, knowledge.detection_fall(model)))
    budget_kms = ref.tcm_budget_ms(sc.budget_ms, r["dv_total_ms"]) * 1e-3
    out = []
    for st in sc.strategies:
        t1 = _time.perf_counter()
        o = mc.simulate(model, st, sc.runs, derive(sc.seed, sc.draws or sc.label, *[r[c] for c in CASE_KEY], st), budget_kms)
        out.append(base | {"strategy": st, "visible": True, **mc.summarize(o),
                           "sim_wall_s": _time.perf_counter() - t1})
    out[-1]["case_wall_s"] = _time.perf_counter() - t_start
    return out


def batch_table(mode: str, cases, ground: pd.DataFrame, eph, catalog, pn: dict, memo: RowMemo) -> pd.DataFrame:
    """The navigation table of one batch of cases (02 sections 4-5): ``mode`` "baseline" (every strategy, the
    baseline settings: :func:`montecarlo_rows` rows) or "scenarios" (the sensitivity scenarios of
    :meth:`Scenario.sensitivity`, each case's reference built once over them: per-scenario :func:`outcome`
    rows); an empty batch gives the table's columns without rows."""
    if not len(cases):
        return pd.DataFrame(columns=BASELINE_EMPTY_COLS if mode == "baseline" else SCENARIO_EMPTY_COLS)
    post = post_from_table(ground)
    if mode == "baseline":
        return montecarlo_rows(cases, post, eph, catalog, pn, Scenario.baseline(pn), memo=memo)
    frames, references = [], {}     # each case's reference and flyby covariance, built once over the scenarios
    for sc in Scenario.sensitivity(pn):
        rows = montecarlo_rows(cases, post, eph, catalog, pn, sc, cache=references, memo=memo)
        oc = outcome(rows, ground, pn["accurate_km"], pn["large_apriori_km"], pn["max_over_budget_share"])
        oc.insert(0, "scenario", sc.label)
        frames.append(oc)
        log.info("%s: outcomes %s", sc.label, oc["outcome"].value_counts().to_dict())
    return pd.concat(frames, ignore_index=True)


def log_baseline(out: pd.DataFrame) -> None:
    """The baseline's median B-plane 3-sigma semi-major axis per strategy, to the rule's log."""
    if len(out):
        for (st,), g in out[out["visible"].astype(bool)].groupby(["strategy"]):
            log.info("%s: median B-plane 3-sigma semi-major %.0f km over %d cases", st,
                     g["bplane_sma_3sigma_km"].median(), len(g))


def outcome(mc_rows: pd.DataFrame, ground: pd.DataFrame, accurate_km: float, large_apriori_km: float,
            max_over_budget_share: float) -> pd.DataFrame:
    """Per (asteroid encounter, L-point) outcome of one scenario from its two_tcm rows.

    A case is accurate when its B-plane 3-sigma semi-major axis is below ``accurate_km`` *and* at most
    ``max_over_budget_share`` of its runs needed more TCM dV than the budget (choice: a flyby that is precise
    only by overspending is not feasible); ``large_apriori`` marks asteroids with no accurate case whose
    post-campaign a priori 3-sigma exceeds ``large_apriori_km``."""
    rows = []
    gi = ground.set_index(["designation", "ca_tdb_jd", "lpoint"])
    for (des, ca, lp), g in mc_rows.groupby(["designation", "ca_tdb_jd", "lpoint"], sort=True):
        vis = g[g["visible"].astype(bool)]
        two = vis[vis["strategy"] == "two_tcm"]
        if "bplane_sma_3sigma_km" not in two.columns:
            two = two.assign(bplane_sma_3sigma_km=np.nan)
        if "over_budget_share" not in two.columns:
            two = two.assign(over_budget_share=np.nan)
        ok = (two["bplane_sma_3sigma_km"] < accurate_km) & (two["over_budget_share"] <= max_over_budget_share)
        acc = {c: bool(ok[two["case"] == c].any()) for c in ("min_dv", "max_dv")}
        if not len(vis):
            res = "not_visible"
        elif acc["min_dv"] and acc["max_dv"]:
            res = "all"
        elif acc["min_dv"]:
            res = "min"
        elif acc["max_dv"]:
            res = "max"
        elif gi.loc[(des, ca, lp), "sigma3_after_km"] > large_apriori_km:
            res = "large_apriori"
        else:
            res = "none"
        rows.append({"designation": des, "ca_tdb_jd": ca, "lpoint": lp, "outcome": res,
                     "best_sma_3sigma_km": float(two["bplane_sma_3sigma_km"].min()) if len(two) else np.nan,
                     "min_over_budget_share": float(two["over_budget_share"].min()) if len(two) else np.nan,
                     "cases_visible": int(len(two))})
    return pd.DataFrame(rows)
