"""Reproduction table: every headline number of the three studies beside this run's own (issue: reproduction).

The studies' values, sections, comparison rules and diagnosed findings are
data (``workflow/report/reproduction.yaml``); this module computes "ours"
from a run's artifacts (Parquet/CSV under ``results/``), one function per
key in :data:`MEASURES`, and classifies each row:

- ``agrees``: our number is within the row's ``agree_within`` (absolute, in
  the row's unit, or ``"NN %"`` relative) of ``study_number``;
- ``differs``: it is not - the row's ``finding`` (if diagnosed) says why and
  ``diagnosis`` names the command that shows it;
- ``not built``: an artifact the measure needs is missing from the run.

Rows without a ``study_number`` (ranges, qualitative statements) are
``compare`` and are read against their text. Units: as in each item's text
(m/s, km, days, kg, mm).
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable

import numpy as np
import pandas as pd
import yaml

SPEC = Path(__file__).resolve().parents[2] / "report" / "reproduction.yaml"


class Missing(Exception):
    """An artifact a measure needs is not part of the run (the message is its path in the registry)."""

    def __init__(self, key: str):
        from ..artifacts import UnknownArtifact, path

        try:
            where = path(key)
        except UnknownArtifact:
            where = key
        super().__init__(where)


def _pq(inp: dict, key: str) -> pd.DataFrame:
    from ..io import read_parquet

    if key not in inp or not Path(inp[key]).exists():
        raise Missing(key)
    return read_parquet(inp[key])


def _meta(inp: dict, key: str) -> dict:
    from ..io import read_meta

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


def _lt_vs_imp(model):
    def f(inp, cfg):
        d = _dv_diff(inp, model, "dv_lt_optimal_ms", "dv_impulsive_ms")
        return (f"{np.percentile(d, 5):+.1f} .. {np.percentile(d, 95):+.1f} m/s (median {d.median():+.1f}, "
                f"min {d.min():+.1f}, max {d.max():+.1f}, {len(d)} rows)"), None
    return f


def _lt_sub_over_opt(inp, cfg):
    parts = []
    for model in ("cr3bp", "ephemeris"):
        d = _dv_diff(inp, model, "dv_lt_subopt_ms", "dv_lt_optimal_ms")
        parts.append(f"{model}: {100 * float((d < 10).mean()):.0f} % below 10 m/s (median {d.median():+.1f}, "
                     f"{len(d)} rows)")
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


def _scenario(name):
    def f(inp, cfg):
        sc = _pq(inp, "navigation_scenarios")
        s = sc[sc["scenario"] == name]
        if s.empty:
            raise Missing(f"scenario {name}")
        acc = float(cfg.get("navigation", {}).get("accurate_km", 100.0))
        pairs = s.groupby(["designation", "lpoint"])
        head = int(pairs["best_sma_3sigma_km"].min().lt(acc).sum())
        bud = int(s[s["outcome"].isin(["all", "min", "max"])].drop_duplicates(["designation", "lpoint"]).shape[0])
        return f"{head} ({bud} within budget)", head
    return f


SHORT_ARC = ("2017 XC62", "2014 HK129", "2018 CC14")


def _ground_short_arc(inp, cfg):
    g = _pq(inp, "ground_campaign")
    parts = []
    for des in SHORT_ARC:
        r = g[g["designation"].str.contains(des, regex=False)]
        if r.empty:
            parts.append(f"{des}: not analysed")
            continue
        b = r.sort_values("sigma3_after_km").iloc[0]
        parts.append(f"{des} ({b['lpoint']}): {b['sigma3_before_km']:.0f} -> {b['sigma3_after_km']:.0f} km"
                     + ("" if b["observable"] else " (not observable before departure)"))
    return "; ".join(parts), None


def _tour_len(inp, cfg):
    s = _pq(inp, "sequences")
    vc = s["n_asteroids"].value_counts().sort_index()
    return f"{int(s['n_asteroids'].max())} (sequences by size: {', '.join(f'{k}: {v}' for k, v in vc.items())})", \
        int(s["n_asteroids"].max())


def _ref_tour(inp, cfg):
    facts = _meta(inp, "reference_tour").get("facts", {})
    if not facts:
        raise Missing("reference_tour facts")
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
    from ..mass.stage import isr_row

    r = isr_row(isr, 2.0 * float(cfg.get("mass", {}).get("flyby", {}).get("flyby_km", 1.0)))
    return f"{r['isr_sigma_mm']:.3f} mm at {r['range_km']:g} km ({r['jitter_ps']:g} ps jitter, {r['bin_ps']:g} ps bins)", \
        float(r["isr_sigma_mm"])


def _ranging_reach(inp, cfg):
    mx = _pq(inp, "lidar_max_range")
    e = mx[mx["energy_uj"] == mx["energy_uj"].max()]
    parts = [f"P_det {r.p_detect_level:g}: {r.max_range_km:g} km" for r in e.itertuples()]
    return f"at {e['energy_uj'].iat[0]:g} uJ: " + ", ".join(parts), None


def _floor(case):
    def f(inp, cfg):
        ms = _pq(inp, "mass_summary")
        if "model_side" not in ms.columns:
            ms = ms.assign(model_side="noise_free")
        parts, eq16 = [], []
        for side, g in ms[ms["case"] == case].groupby("model_side"):
            per = []
            for des, h in g.groupby("designation"):
                ok = h[h["measurable"]]
                low = float(ok["true_mass_kg"].min()) if len(ok) else np.nan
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
    "nav_cases_analysed": _nav_cases,
    "nav_accurate_two_tcm": _nav_accurate,
    "nav_two_vs_one_tcm": _nav_ratio,
    "nav_scenario_vlim7": _scenario("vlim7"),
    "nav_scenario_vlim15": _scenario("vlim15"),
    "nav_scenario_dv90": _scenario("dv90"),
    "nav_scenario_dv100": _scenario("dv100"),
    "nav_scenario_doppler": _scenario("doppler"),
    "ground_short_arc": _ground_short_arc,
    "tour_max_length": _tour_len,
    "tour_max_length_filtered": _tour_len,
    "reference_tour_dv": _ref_tour,
    "isr_noise": _isr,
    "ranging_reach": _ranging_reach,
    "mass_floor_nominal": _floor("nominal"),
    "mass_floor_most_likely": _floor("most_likely"),
}


def _within(ours: float, study: float, rule) -> bool:
    if isinstance(rule, str) and rule.strip().endswith("%"):
        return abs(ours - study) <= abs(study) * float(rule.strip()[:-1]) / 100.0
    return abs(ours - study) <= float(rule)


def load_spec(path: Path = SPEC) -> list[dict]:
    rows = yaml.safe_load(Path(path).read_text())
    unknown = [r["key"] for r in rows if r["key"] not in MEASURES]
    if unknown:
        raise ValueError(f"{path}: keys without a measure in neoflyby.report.reproduction.MEASURES: {unknown}")
    return rows


def table(inp: dict, cfg: dict, spec: list[dict] | None = None) -> pd.DataFrame:
    """One row per headline number: study, section, item, study value, ours, status, finding, diagnosis."""
    rows = []
    for r in spec if spec is not None else load_spec():
        try:
            ours, num = MEASURES[r["key"]](inp, cfg)
            if num is not None and r.get("study_number") is not None and np.isfinite(num):
                status = "agrees" if _within(num, float(r["study_number"]), r.get("agree_within", 0)) else "differs"
            else:
                status = "compare"
        except Missing as e:
            ours, status = f"not built ({e})", "not built"
        rows.append({"study": r["study"], "section": r["section"], "item": r["item"], "study_value": r["study_value"],
                     "ours": ours, "status": status, "finding": r.get("finding", ""), "diagnosis": r["diagnosis"]})
    return pd.DataFrame(rows)
