"""Reproduction table: every headline number of the three studies beside this run's own (issue: reproduction).

The studies' values, sections, comparison rules and diagnosed findings are
data (``workflow/neoflyby/data/reproduction.yaml``); this module computes "ours"
from a run's artifacts (Parquet/CSV under ``results/``), one function per
key in :data:`MEASURES`, and classifies each row:

- ``agrees``: our number is within the row's ``agree_within`` (absolute, in
  the row's unit, or ``"NN %"`` relative) of ``study_number``;
- ``differs``: it is not - the row's ``finding`` (if diagnosed) says why and
  ``diagnosis`` names the command that shows it;
- ``not built``: an artifact the measure needs is missing from the run.

Rows without a ``study_number`` (ranges, qualitative statements) are
``compare`` and are read against their text. ``agree_within`` may also be
``"<="`` / ``">="`` for a study bound ("within 3 m/s": ours must not exceed
it). Every row states its ``criterion`` (how ours is compared, by the study's
own criterion where the study has one; where the project's differs both are
computed) and its ``check`` (:data:`CHECKS`: whether its diagnosis is
independent of the stage, re-runs the stage's own code, or only reads the
artifacts); :func:`load_spec` refuses a row without them. Units: as in each
item's text (m/s, km, days, kg, mm).
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable

import numpy as np
import pandas as pd
import yaml

from .. import data
from ..artifacts import UnknownArtifact, path
from ..io import read_meta, read_parquet
from ..mass.stage import isr_row, mass_floor
from ..timescales import utc_to_tdb_jd

SPEC = data.path("reproduction.yaml")


class Missing(Exception):
    """An artifact a measure needs is not part of the run (the message is its path in the registry)."""

    def __init__(self, key: str):
        try:
            where = path(key)
        except UnknownArtifact:
            where = key
        super().__init__(where)


def _pq(inp: dict, key: str) -> pd.DataFrame:
    if key not in inp or not Path(inp[key]).exists():
        raise Missing(key)
    return read_parquet(inp[key])


def _meta(inp: dict, key: str) -> dict:
    if key not in inp or not Path(inp[key]).exists():
        raise Missing(key)
    return read_meta(inp[key])


def _near_manifold(inp, cfg):
    c = _pq(inp, "candidates")
    per = {lp: int(g["designation"].nunique()) for lp, g in c.groupby("lpoint")}
    n = int(c["designation"].nunique())
    return f"{n} ({', '.join(f'{k}: {v}' for k, v in sorted(per.items()))})", n


def _reachable_pairs(inp, cfg):
    c = _pq(inp, "impulsive_cr3bp")
    f = c[c["feasible"]]
    n = int(len(f.drop_duplicates(["designation", "lpoint"])))
    return f"{n} pairs ({f['designation'].nunique()} asteroids, {len(f)} rows)", n


def _survivors(inp):
    cr = _pq(inp, "impulsive_cr3bp")
    ep = _pq(inp, "impulsive_ephemeris")
    n_cr = int(cr["feasible"].sum())
    ok = ep[ep["feasible"]]
    return n_cr, ok


def _survival(inp, cfg):
    n_cr, ok = _survivors(inp)
    share = 100.0 * len(ok) / n_cr if n_cr else np.nan
    return f"{share:.0f} % ({len(ok)} of {n_cr} rows)", share


def _dv15(inp, cfg):
    _, ok = _survivors(inp)
    d = (ok["dv_total_ms"] - ok["dv_total_cr3bp_ms"]).abs()
    share = 100.0 * float((d <= 15.0).mean()) if len(ok) else np.nan
    return f"{share:.0f} % (median |dV difference| {d.median():.1f} m/s)", share


def _tof02(inp, cfg):
    _, ok = _survivors(inp)
    d = (ok["tof_days"] - ok["tof_cr3bp_days"]).abs()
    share = 100.0 * float((d <= 0.2).mean()) if len(ok) else np.nan
    return f"{share:.0f} % within 0.2 d (median {d.median():.3f} d, max {d.max():.2f} d)", share


def _per_departure(inp, model):
    """refine/per_departure.csv rows of one model: dV of every thrusting model per candidate key (m/s)."""
    if "per_departure_csv" not in inp or not Path(inp["per_departure_csv"]).exists():
        raise Missing("per_departure_csv")
    t = pd.read_csv(inp["per_departure_csv"])
    return t[t["model"] == model]


def _dv_diff(inp, model: str, col: str, ref: str) -> pd.Series:
    """dV of ``col`` minus dV of ``ref`` (m/s) on the rows of per_departure.csv where both exist."""
    t = _per_departure(inp, model)
    d = (t[col] - t[ref]).dropna()
    if d.empty:
        raise Missing(f"{col} {model} rows")
    return d


def _quasi(model):
    def f(inp, cfg):
        d = _dv_diff(inp, model, "dv_quasi_ms", "dv_impulsive_ms")
        mx = float(d.abs().max())
        return f"max |diff| {mx:.2f} m/s, median {d.median():+.2f} m/s ({len(d)} rows)", mx
    return f


def _kept_guess(inp, model: str) -> int:
    """Optimal low-thrust rows of ``model`` whose design is the stage's validated guess (per_departure.csv's
    ``lt_optimal_by``; 0 for a run before that column)."""
    t = _per_departure(inp, model)
    return int((t["lt_optimal_by"] == "guess").sum()) if "lt_optimal_by" in t.columns else 0


def _lt_vs_imp(model):
    def f(inp, cfg):
        d = _dv_diff(inp, model, "dv_lt_optimal_ms", "dv_impulsive_ms")
        return (f"{np.percentile(d, 5):+.1f} .. {np.percentile(d, 95):+.1f} m/s (median {d.median():+.1f}, "
                f"min {d.min():+.1f}, max {d.max():+.1f}, {len(d)} rows, {_kept_guess(inp, model)} of them the "
                f"validated guess)"), None
    return f


def _lt_no_solution(inp, cfg):
    """Share of the impulsive-feasible rows without a validated optimal low-thrust design, per model (percent);
    the number: the CR3BP share."""
    parts, num = [], None
    for model in ("cr3bp", "ephemeris"):
        t = _per_departure(inp, model)
        t = t[t["dv_impulsive_ms"].notna()]
        share = 100.0 * float(t["dv_lt_optimal_ms"].isna().mean()) if len(t) else np.nan
        parts.append(f"{model}: {share:.0f} % ({int(t['dv_lt_optimal_ms'].isna().sum())} of {len(t)} rows)")
        num = share if num is None else num
    return "; ".join(parts), num


def _lt_sub_over_opt(inp, cfg):
    """Suboptimal minus optimal low-thrust dV over the rows the collocation designed (a kept guess has no gain
    to measure: it is left out and counted)."""
    parts = []
    for model in ("cr3bp", "ephemeris"):
        t = _per_departure(inp, model)
        if "lt_optimal_by" in t.columns:
            t = t[t["lt_optimal_by"] != "guess"]
        d = (t["dv_lt_subopt_ms"] - t["dv_lt_optimal_ms"]).dropna()
        if d.empty:
            raise Missing(f"collocation-designed low-thrust {model} rows")
        parts.append(f"{model}: {100 * float((d < 10).mean()):.0f} % below 10 m/s (median {d.median():+.1f}, "
                     f"{len(d)} collocation rows; {_kept_guess(inp, model)} kept guesses left out)")
    return "; ".join(parts), None


def _nav_base(inp, cfg):
    m = _pq(inp, "navigation_baseline")
    nv = cfg.get("navigation", {})
    two = m[(m["strategy"] == "two_tcm") & m["visible"].astype(bool)]
    return m, two, float(nv.get("accurate_km", 100.0)), float(nv.get("max_over_budget_share", 0.01))


def _nav_cases(inp, cfg):
    m, two, _, _ = _nav_base(inp, cfg)
    pairs = m.drop_duplicates(["designation", "lpoint"])
    vis = two.drop_duplicates(["designation", "lpoint"])
    return f"{len(vis)} visible of {len(pairs)} analysed ({vis['designation'].nunique()} asteroids)", len(vis)


def _nav_accurate(inp, cfg):
    _, two, acc, share = _nav_base(inp, cfg)
    g = two.groupby(["designation", "lpoint"])
    head = int(g["bplane_sma_3sigma_km"].min().lt(acc).sum())
    ok = two[(two["bplane_sma_3sigma_km"] < acc) & (two["over_budget_share"] <= share)]
    bud = int(len(ok.drop_duplicates(["designation", "lpoint"])))
    return f"{head} ({bud} within budget)", head


def _nav_ratio(inp, cfg):
    m, _, _, _ = _nav_base(inp, cfg)
    v = m[m["visible"].astype(bool)]
    p = v.pivot_table(index=["designation", "lpoint", "case"], columns="strategy", values="bplane_sma_3sigma_km")
    if "one_tcm" not in p or "two_tcm" not in p:
        raise Missing("montecarlo strategies")
    r = (p["one_tcm"] / p["two_tcm"]).dropna()
    return f"median {r.median():.1f}x over {len(r)} cases", float(r.median())


def _nav_p997(inp, cfg):
    """Share of the visible (case, strategy) rows whose 99.7th percentile B-plane miss is within 5 % of the
    3-sigma semi-major axis (percent), with the median ratio."""
    m, _, _, _ = _nav_base(inp, cfg)
    v = m[m["visible"].astype(bool)]
    r = (v["miss_p997_km"] / v["bplane_sma_3sigma_km"]).dropna()
    share = 100.0 * float(((r - 1.0).abs() <= 0.05).mean()) if len(r) else np.nan
    return (f"{share:.0f} % of {len(r)} (case, strategy) rows within 5 % (median ratio {r.median():.2f}, "
            f"{r.min():.2f}-{r.max():.2f})"), share


def _nav_planets(inp, cfg):
    """Share of the deep-space observation epochs with a planet seen, over the visible cases (percent)."""
    _, two, _, _ = _nav_base(inp, cfg)
    s = two["planet_obs_share"].dropna()
    return f"median {100 * s.median():.0f} % (lowest {100 * s.min():.0f} %, {len(s)} cases)", 100.0 * float(s.min())


def _nav_detection_fall(inp, cfg):
    """Median over the visible analysed cases of the fall of the B-plane 3-sigma relative estimation error at
    the first asteroid observation (the knowledge just before it over the knowledge at it; the Monte Carlo
    table's per-case facts, from the linear model's covariances)."""
    m, two, _, _ = _nav_base(inp, cfg)
    if "rel_3s_at_detection_km" not in m.columns:
        raise Missing("navigation_baseline columns rel_3s_before_detection_km, rel_3s_at_detection_km")
    c = two.drop_duplicates(["designation", "ca_tdb_jd", "lpoint", "case"])
    f = (c["rel_3s_before_detection_km"] / c["rel_3s_at_detection_km"]).replace([np.inf, -np.inf], np.nan).dropna()
    if not len(f):
        return "no visible case with an asteroid observation", None
    return (f"median {f.median():.1f}x (p10 {f.quantile(0.1):.1f}x, p90 {f.quantile(0.9):.0f}x) over {len(f)} cases; "
            f"{int((f >= 10).sum())} fall 10x or more (before: median {c['rel_3s_before_detection_km'].median():,.0f} km, "
            f"at: {c['rel_3s_at_detection_km'].median():,.0f} km)"), float(f.median())


def _nav_tcm2(inp, cfg):
    """Median executed TCM2 of the accurate two-TCM cases (m/s): the largest over the budget-respecting ones,
    and over all accurate ones."""
    _, two, acc, share = _nav_base(inp, cfg)
    a = two[two["bplane_sma_3sigma_km"] < acc]
    ok = a[a["over_budget_share"] <= share]
    return (f"budget-respecting accurate cases ({len(ok)}): median TCM2 {ok['tcm2_dv_median_ms'].median():.1f}, "
            f"largest {ok['tcm2_dv_median_ms'].max():.1f} m/s; all accurate cases ({len(a)}): up to "
            f"{a['tcm2_dv_median_ms'].max():.0f} m/s"), (float(ok["tcm2_dv_median_ms"].max()) if len(ok) else None)


def _nav_tcm1_timing(inp, cfg):
    """Accurate (asteroid, L-point) pairs per TCM1 timing strategy: the study's criterion, budget-respecting in
    brackets."""
    m, _, acc, share = _nav_base(inp, cfg)
    v = m[m["visible"].astype(bool)]
    parts = []
    for st in ("two_tcm", "tcm1_threshold", "tcm1_prescheduled", "one_tcm"):
        g = v[v["strategy"] == st]
        if g.empty:
            continue
        a = g[g["bplane_sma_3sigma_km"] < acc].drop_duplicates(["designation", "lpoint"])
        b = g[(g["bplane_sma_3sigma_km"] < acc) & (g["over_budget_share"] <= share)].drop_duplicates(
            ["designation", "lpoint"])
        parts.append(f"{st} {len(a)} ({len(b)})")
    return ", ".join(parts), None


def _scenario(name):
    def f(inp, cfg):
        sc = _pq(inp, "navigation_scenarios")
        s = sc[sc["scenario"] == name]
        if s.empty:
            raise Missing(f"scenario {name}")
        head, bud = _scenario_counts(s, float(cfg.get("navigation", {}).get("accurate_km", 100.0)))
        return f"{head} ({bud} within budget)", head
    return f


def _scenario_counts(s: pd.DataFrame, acc: float) -> tuple[int, int]:
    """(pairs accurate by the study's criterion, accurate and budget-respecting) of one scenario's outcomes."""
    head = int(s.groupby(["designation", "lpoint"])["best_sma_3sigma_km"].min().lt(acc).sum())
    bud = int(s[s["outcome"].isin(["all", "min", "max"])].drop_duplicates(["designation", "lpoint"]).shape[0])
    return head, bud


def _thruster(inp, cfg):
    """The dV budget a less accurate thruster needs (02 Table 2, section 5.3): per thruster accuracy and budget
    of the thruster scenarios the accurate pairs (study's criterion, budget-respecting in brackets); the number
    is, for the first accuracy, the smallest budget whose count by the study's criterion reaches the baseline
    scenario's (the run's accuracy and budget), infinite when no budget tried does."""
    sc = _pq(inp, "navigation_scenarios")
    nv = cfg.get("navigation", {})
    acc = float(nv.get("accurate_km", 100.0))
    scn = nv.get("scenarios", {})
    pcts, budgets = list(scn.get("thruster_pct", [])), sorted(scn.get("thruster_dv_budget_ms", []))
    base = sc[sc["scenario"] == f"vlim{nv.get('vlim', 11):g}"]
    if not pcts or not budgets or base.empty:
        raise Missing("thruster scenarios (navigation.scenarios.thruster_pct and thruster_dv_budget_ms)")
    b_head, b_bud = _scenario_counts(base, acc)
    texts, first = [], None
    for pct in pcts:
        parts, reach = [], None
        for b in budgets:
            s = sc[sc["scenario"] == f"thruster{pct:g}_dv{b:g}"]
            if s.empty:
                raise Missing(f"scenario thruster{pct:g}_dv{b:g}")
            head, bud = _scenario_counts(s, acc)
            parts.append(f"{b:g} m/s {head} ({bud})")
            if reach is None and head >= b_head:
                reach = float(b)
        texts.append(f"{pct:g} % thruster: {', '.join(parts)}; reached at "
                     + (f"{reach:g} m/s" if reach is not None else "no budget tried"))
        first = (reach if reach is not None else float("inf")) if first is None else first
    return (f"{'; '.join(texts)}; baseline {nv.get('dv_magnitude_pct', 1):g} % at {nv.get('dv_budget_ms', 80):g} "
            f"m/s: {b_head} ({b_bud})"), first


# the study's short-arc asteroids and the encounter its navigation analysis flies (UTC date; None: the only one)
SHORT_ARC = {"2017 XC62": None, "2014 HK129": None, "2018 CC14": "2024-04-04"}


def _ground_short_arc(inp, cfg):
    """A priori -> post-campaign 3-sigma at the flyby for the study's encounter of each short-arc asteroid (every
    L-point of that encounter; not the best of the asteroid's encounters)."""
    g = _pq(inp, "ground_campaign")
    parts = []
    for des, date in SHORT_ARC.items():
        r = g[_named(g["designation"], des)]
        if date is not None and len(r):
            jd = float(utc_to_tdb_jd(date))
            near = r.loc[(r["ca_tdb_jd"] - jd).abs() <= 5.0]
            r = near
        if r.empty:
            parts.append(f"{des}{' ' + date if date else ''}: not analysed")
            continue
        for b in r.sort_values("lpoint").itertuples():
            parts.append(f"{des}{' ' + date if date else ''} ({b.lpoint}): {b.sigma3_before_km:.0f} -> "
                         f"{b.sigma3_after_km:.0f} km" + ("" if b.observable else " (not observable before departure)"))
    return "; ".join(parts), None


def _tour_len(inp, cfg):
    s = _pq(inp, "sequences")
    vc = s["n_asteroids"].value_counts().sort_index()
    return f"{int(s['n_asteroids'].max())} (sequences by size: {', '.join(f'{k}: {v}' for k, v in vc.items())})", \
        int(s["n_asteroids"].max())


def _io_census(inp, cfg):
    """Number of initial orbits of the census (rp, ra grid x argp grid; a circular orbit once)."""
    io = _pq(inp, "initial_orbits")
    pairs = io.drop_duplicates(["rp_au", "ra_au"])
    circ = int(np.isclose(pairs["rp_au"], pairs["ra_au"]).sum())
    nc = io[~np.isclose(io["rp_au"], io["ra_au"])]
    per = f"{int(nc.groupby(['rp_au', 'ra_au']).size().max())} argp" if len(nc) else "no argp"
    return (f"{len(io)} ({len(pairs)} (rp, ra) pairs: {len(pairs) - circ} non-circular x {per} + {circ} circular)"), \
        float(len(io))


def _io_top(inp, cfg):
    """(rp, ra) combinations whose best argp has more than 3000 asteroids with MOID < 0.01 au."""
    io = _pq(inp, "initial_orbits")
    g = io.groupby(["rp_au", "ra_au"])["n_moid_lt_001"].max().sort_values(ascending=False)
    top = g[g > 3000]
    lst = ", ".join(f"({rp:g}, {ra:g}) {int(n)}" for (rp, ra), n in top.head(6).items())
    return f"{len(top)} combinations above 3000; the most populated: {lst}", float(len(top))


def _ref_tour(inp, cfg):
    facts = _meta(inp, "reference_tour").get("facts", {})
    if not facts:
        raise Missing("reference_tour facts")
    if not facts.get("validated", True):
        return f"no validated reference tour ({facts.get('status', '?')})", None
    dv = facts.get("dv_total_kms")
    n = len(facts.get("members", [])) or facts.get("n_asteroids")
    imp = facts.get("dv_impulsive_kms") or facts.get("impulsive_dv_kms")
    txt = f"{dv:.2f} km/s in all (low thrust, Earth C3 = 0 to the last of {n} flybys)"
    if imp is not None:
        txt += f"; impulsive estimate of the flyby legs {imp:.2f} km/s"
    miss = facts.get("validation_miss_km")
    if miss:
        txt += f"; the stored controls re-fly every junction and flyby within {1e3 * max(miss):.1f} m"
    return txt, None


def _isr(inp, cfg):
    isr = _pq(inp, "lidar_isr")
    r = isr_row(isr, 2.0 * float(cfg.get("mass", {}).get("flyby", {}).get("flyby_km", 1.0)))
    return f"{r['isr_sigma_mm']:.3f} mm at {r['range_km']:g} km ({r['jitter_ps']:g} ps jitter, {r['bin_ps']:g} ps bins)", \
        float(r["isr_sigma_mm"])


def _csv(inp: dict, key: str) -> pd.DataFrame:
    if key not in inp or not Path(inp[key]).exists():
        raise Missing(key)
    return pd.read_csv(inp[key])


def _named(designations: pd.Series, name: str) -> pd.Series:
    """Rows whose designation is ``name`` or its numbered form ``(N) name`` (not a longer designation that
    merely contains it, such as 2005 WD1 for 2005 WD)."""
    d = designations.astype(str)
    return (d == name) | d.str.endswith(") " + name)


def _feasible_cr3bp(inp) -> pd.DataFrame:
    c = _pq(inp, "impulsive_cr3bp")
    return c[c["feasible"].astype(bool)]


def _likelihood(inp, cfg):
    """Mean over calendar years of the yearly flyby likelihood (01 section 7.2), per model, L-point and window;
    the number: the CR3BP model's one-year likelihood, mean of L1 and L2 (percent)."""
    t = _csv(inp, "likelihood_csv")
    m = t[t["start_year"] == -1]
    parts = []
    for model, g in m.groupby("model"):
        per = []
        for w, h in g.groupby("window_years"):
            per.append(f"{w} yr " + "/".join(f"{100 * x:.0f}" for x in h.sort_values("lpoint")["likelihood"]))
        parts.append(f"{model} (L1/L2 %): " + ", ".join(per))
    one = m[(m["model"] == "cr3bp") & (m["window_years"] == 1)]["likelihood"]
    return "; ".join(parts), (100.0 * float(one.mean()) if len(one) else None)


def _long_tof_share(inp, cfg):
    """Share of the reachable (asteroid, L-point) pairs whose every feasible CR3BP design has TOF >= 125 d."""
    f = _feasible_cr3bp(inp)
    mt = f.groupby(["designation", "lpoint"])["tof_days"].min()
    share = 100.0 * float((mt >= 125.0).mean()) if len(mt) else np.nan
    return f"{share:.0f} % ({int((mt >= 125.0).sum())} of {len(mt)} pairs need TOF >= 125 d)", share


def _asteroid_2011ga(inp, cfg):
    """2011 GA's feasible CR3BP departure points, dV and TOF ranges (01 section 6)."""
    f = _feasible_cr3bp(inp)
    g = f[_named(f["designation"], "2011 GA")]
    if not len(g):
        return "not reachable", 0.0
    n_dep = (cfg.get("departures") or {}).get("n_points", "?")
    parts = [f"{lp}: {h['departure_index'].nunique()} of {n_dep} departure points, "
             f"{h['dv_total_ms'].min():.1f}-{h['dv_total_ms'].max():.1f} m/s, "
             f"{h['tof_days'].min():.1f}-{h['tof_days'].max():.1f} d" for lp, h in g.groupby("lpoint")]
    return "; ".join(parts), float(g.groupby("lpoint")["departure_index"].nunique().max())


def _encounter_distances(inp, cfg):
    """Largest Earth close-approach distance of the reachable encounters (au)."""
    f = _feasible_cr3bp(inp)
    ca = _pq(inp, "close_approaches")[["designation", "ca_tdb_jd", "ca_dist_au"]]
    k = ["designation", "ca_tdb_jd"]
    e = f.merge(ca.drop_duplicates(k), on=k, how="left")
    if e["ca_dist_au"].isna().any():
        raise Missing("close_approaches rows of feasible encounters")
    return f"up to {e['ca_dist_au'].max():.4f} au ({e.drop_duplicates(k).shape[0]} encounters)", float(e["ca_dist_au"].max())


def _manifold_distances(inp, cfg):
    """Largest distance to the approximated manifolds (prune's min_dist_au) of the feasible CR3BP rows (au)."""
    f = _feasible_cr3bp(inp)
    cand = _pq(inp, "candidates")[["designation", "ca_tdb_jd", "lpoint", "departure_index", "min_dist_au"]]
    m = f.merge(cand, on=["designation", "ca_tdb_jd", "lpoint", "departure_index"], how="left")
    if m["min_dist_au"].isna().any():
        raise Missing("candidates rows of feasible designs")
    return f"up to {m['min_dist_au'].max():.4f} au ({len(m)} feasible rows)", float(m["min_dist_au"].max())


def _flyby_speeds(inp, cfg):
    f = _feasible_cr3bp(inp)
    return f"{f['v_flyby_kms'].min():.1f}-{f['v_flyby_kms'].max():.1f} km/s ({len(f)} feasible rows)", None


def _quasi_most(inp, cfg):
    """Share of rows whose quasi-impulsive dV is within 1.5 m/s (CR3BP) and 2.5 m/s (ephemeris) of the impulsive."""
    parts, num = [], None
    for model, thr in (("cr3bp", 1.5), ("ephemeris", 2.5)):
        d = _dv_diff(inp, model, "dv_quasi_ms", "dv_impulsive_ms")
        share = 100.0 * float((d.abs() <= thr).mean())
        parts.append(f"{model}: {share:.0f} % within {thr:g} m/s ({len(d)} rows)")
        num = share if num is None else min(num, share)
    return "; ".join(parts), num


def _ephemeris_dv_range(inp, cfg):
    """Range of ephemeris-model minus CR3BP dV on the surviving rows (m/s); the number: the largest |difference|."""
    _, ok = _survivors(inp)
    d = ok["dv_total_ms"] - ok["dv_total_cr3bp_ms"]
    return f"{d.min():+.1f} .. {d.max():+.1f} m/s ({len(d)} rows)", float(d.abs().max())


def _phasing(inp, cfg):
    """Phase drift along the halo orbit per year (deg) and the phasing cost per unit d beta (m/s)."""
    t = _csv(inp, "phasing_csv")
    parts = [f"{r.lpoint}: {r.phase_drift_deg_per_year:.2f} deg/yr at {r.cost_per_dbeta_ms:g} m/s per unit d beta"
             for r in t.itertuples()]
    return "; ".join(parts), float(t["phase_drift_deg_per_year"].mean())


RANGING_STATED = (125.0, 0.98)     # study 03 section 5.3.1: pulse energy (uJ) and detection probability of its reach


def _ranging_reach(inp, cfg):
    """Largest range (km) with P_det >= 0.98 at 125 uJ (the study's one stated reach), from the stage's
    max-range table; the text adds every level at that energy."""
    mx = _pq(inp, "lidar_max_range")
    e_uj, lvl = RANGING_STATED
    e = mx[np.isclose(mx["energy_uj"], e_uj)]
    if e.empty:
        raise Missing(f"lidar_max_range rows at {e_uj:g} uJ")
    parts = [f"P_det {r.p_detect_level:g}: {r.max_range_km:g} km" for r in e.itertuples()]
    at = e[np.isclose(e["p_detect_level"], lvl)]["max_range_km"]
    return f"at {e_uj:g} uJ: " + ", ".join(parts), (float(at.iat[0]) if len(at) else None)


def _floor(case):
    def f(inp, cfg):
        ms = _pq(inp, "mass_summary")
        if "model_side" not in ms.columns:
            ms = ms.assign(model_side="noise_free")
        parts, eq16 = [], []
        for side, g in ms[ms["case"] == case].groupby("model_side"):
            per = []
            for des, h in g.groupby("designation"):
                low = mass_floor(h["true_mass_kg"], h["measurable"])
                if side == "eq16" and np.isfinite(low):
                    eq16.append(low)
                per.append(f"{des} {low:.0e}" if np.isfinite(low) else f"{des} none")
            v = g["v_rel_kms"]
            d = g["flyby_km"]
            parts.append(f"{side}: " + ", ".join(per) + f" kg ({d.min():.1f}-{d.max():.1f} km, "
                         f"{v.min():.1f}-{v.max():.1f} km/s)")
        return "; ".join(parts), (float(np.median(eq16)) if eq16 else None)
    return f


MEASURES: dict[str, Callable] = {
    "near_manifold_asteroids": _near_manifold,
    "cr3bp_reachable_pairs": _reachable_pairs,
    "ephemeris_survival": _survival,
    "ephemeris_dv_within_15": _dv15,
    "ephemeris_tof_within_02": _tof02,
    "quasi_vs_impulsive_cr3bp": _quasi("cr3bp"),
    "quasi_vs_impulsive_ephemeris": _quasi("ephemeris"),
    "lt_optimal_vs_impulsive_cr3bp": _lt_vs_imp("cr3bp"),
    "lt_optimal_vs_impulsive_ephemeris": _lt_vs_imp("ephemeris"),
    "lt_suboptimal_over_optimal": _lt_sub_over_opt,
    "lt_no_solution_share": _lt_no_solution,
    "nav_cases_analysed": _nav_cases,
    "nav_accurate_two_tcm": _nav_accurate,
    "nav_two_vs_one_tcm": _nav_ratio,
    "nav_p997_within_5pct": _nav_p997,
    "nav_planet_visibility": _nav_planets,
    "nav_tcm2_executed": _nav_tcm2,
    "nav_detection_fall": _nav_detection_fall,
    "nav_tcm1_timing": _nav_tcm1_timing,
    "nav_scenario_vlim7": _scenario("vlim7"),
    "nav_scenario_vlim15": _scenario("vlim15"),
    "nav_scenario_dv90": _scenario("dv90"),
    "nav_scenario_dv100": _scenario("dv100"),
    "nav_scenario_doppler": _scenario("doppler"),
    "nav_thruster_accuracy": _thruster,
    "ground_short_arc": _ground_short_arc,
    "tour_max_length": _tour_len,
    "tour_max_length_filtered": _tour_len,
    "reference_tour_dv": _ref_tour,
    "tour_io_census": _io_census,
    "tour_io_top": _io_top,
    "isr_noise": _isr,
    "ranging_reach": _ranging_reach,
    "mass_floor_nominal": _floor("nominal"),
    "mass_floor_most_likely": _floor("most_likely"),
    "flyby_likelihood": _likelihood,
    "long_tof_share": _long_tof_share,
    "asteroid_2011ga": _asteroid_2011ga,
    "encounter_distances": _encounter_distances,
    "encounter_manifold_distances": _manifold_distances,
    "flyby_speeds": _flyby_speeds,
    "quasi_most_within": _quasi_most,
    "ephemeris_dv_range": _ephemeris_dv_range,
    "phasing_drift": _phasing,
}


CHECKS = {
    "independent": "the diagnosis shares no code with the stage (another model, integrator or method)",
    "consistency": "the diagnosis re-runs the stage's own code or model (more budget, another setting or reading)",
    "artifact": "read from the run's artifacts; no diagnosis beyond them",
}


def _within(ours: float, study: float, rule) -> bool:
    """``rule``: an absolute tolerance, ``"NN %"`` (relative), or ``"<="`` / ``">="`` for a study bound ("within
    3 m/s", "up to 0.065 au": ours must not exceed it)."""
    if isinstance(rule, str) and rule.strip() in ("<=", ">="):
        return ours <= study if rule.strip() == "<=" else ours >= study
    if isinstance(rule, str) and rule.strip().endswith("%"):
        return abs(ours - study) <= abs(study) * float(rule.strip()[:-1]) / 100.0
    return abs(ours - study) <= float(rule)


def load_spec(path: Path = SPEC) -> list[dict]:
    rows = yaml.safe_load(Path(path).read_text())
    unknown = [r["key"] for r in rows if r["key"] not in MEASURES]
    if unknown:
        raise ValueError(f"{path}: keys without a measure in neoflyby.report.reproduction.MEASURES: {unknown}")
    for r in rows:
        if not str(r.get("criterion", "")).strip():
            raise ValueError(f"{path}: row {r['key']!r} has no 'criterion' (how ours is compared with the study's)")
        if r.get("check") not in CHECKS:
            raise ValueError(f"{path}: row {r['key']!r}: 'check' must be one of {sorted(CHECKS)}, got {r.get('check')!r}")
    return rows


def table(inp: dict, cfg: dict, spec: list[dict] | None = None, empty: str | None = None) -> pd.DataFrame:
    """One row per headline number: study, section, item, study value, ours, status, finding, diagnosis.
    ``empty``: why the run has no flyby (:func:`neoflyby.report.stage.empty_run_reason`); only then does a
    measure that cannot be computed on the empty tables give the status "no data" instead of an error."""
    rows = []
    for r in spec if spec is not None else load_spec():
        try:
            ours, num = MEASURES[r["key"]](inp, cfg)
            # an infinite number is a bound never reached (it differs); NaN means nothing to compare
            if num is not None and r.get("study_number") is not None and not np.isnan(num):
                status = "agrees" if _within(num, float(r["study_number"]), r.get("agree_within", 0)) else "differs"
            else:
                status = "compare"
        except Missing as e:
            ours, status = f"not built ({e})", "not built"
        except (KeyError, ValueError, IndexError, ZeroDivisionError):
            # only the flyby studies' rows (01, 02) lose their data with the population; a failing measure in a
            # run with flybys, or of study 03 (tours, mass: whole-catalogue stages), is a defect, never hidden
            if not empty or str(r["study"]) not in ("01", "02"):
                raise
            ours, status = f"no data ({empty})", "no data"
        rows.append({"study": r["study"], "section": r["section"], "item": r["item"], "study_value": r["study_value"],
                     "ours": ours, "status": status, "criterion": r.get("criterion", ""),
                     "finding": r.get("finding", ""), "diagnosis": r["diagnosis"], "check": r.get("check", "")})
    return pd.DataFrame(rows)
