"""Design quality of a run against the frozen best-known reference (issue 32 point 1; study 01 section 4.1).

    python tests/benchmarks/design_quality.py RESULTS_DIR [--reference tests/benchmarks/reference]
        [--dv-max M] [--tof-max D] [--stages cr3bp ephemeris low_thrust_cr3bp low_thrust_ephemeris] [--list N]

For each design stage the reference holds (``cr3bp.parquet``, ``ephemeris.parquet``,
``low_thrust_{cr3bp,ephemeris}.parquet``, built by ``design_reference.py``), the run's artifact
(``impulsive/cr3bp.parquet``, ``impulsive/ephemeris.parquet``, ``refine/low_thrust_{model}.parquet``) is read
and judged on the reference's sample only:

* the budget: ``dv_max_ms`` and ``tof_max_days`` of the run's stage (``neoflyby.io.read_meta(path)["config"]``:
  its top level, where a table selected from search rows states them, else its ``settings``; low thrust:
  ``dv_budget_ms`` and ``tof_max_days``), or ``--dv-max`` / ``--tof-max``;
* the reference's feasible rows: per candidate the cheapest design of the reference's (dV, TOF) Pareto front
  with dV <= dv_max and TOF <= tof_max (ephemeris model: from the departure epoch of the reference's best
  CR3BP design under the same budget, study 01 section 4.1: t_dep = t_enc - TOF_CR3BP);
* the run's feasible rows: ``feasible`` and within the same budget (a run that searches to a ceiling may
  store feasible rows above it);
* recall (share of the reference's feasible rows the run has feasible), the (designation, lpoint) pairs
  feasible in the reference and not in the run, the rows lost;
* on rows feasible in both: the dV gap ours - reference (median, p95, max; m/s), the share within
  max(0.5 m/s, 2 % of the reference), the TOF difference ours - reference (median, max |.|; days); rows
  with ours < reference - 0.01 m/s and rows feasible in the run but not in the reference are findings
  (the reference is to be updated, with the reason in the commit);
* the verdict of issue 32 point 1: PASS when no pair is lost, recall >= 99 %, dV <= reference +
  max(0.5 m/s, 2 %) on >= 95 % of the rows feasible in both, and the median gap <= 0.2 m/s.

Units: m/s for dV, days for TOF, TDB Julian dates for epochs. The exit code is 0 whatever the verdicts;
2 when an input is missing or unreadable (the message names the file; the other stages are still judged), and
when the reference's files differ from its ``MANIFEST.json`` (then nothing is judged).
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]

KEY = ["designation", "ca_tdb_jd", "lpoint", "departure_index"]   # neoflyby.impulsive.stage.KEY
PAIR = ["designation", "lpoint"]
DV_TOL_MS = 1e-9          # the stage's tolerance on dV <= dv_max (m/s)
TOF_TOL_DAYS = 1e-6       # the stage's tolerance on TOF <= tof_max (days)
EPOCH_TOL_DAYS = 1e-6     # equal departure epochs (days)
FINDING_MS = 0.01         # ours < reference - this is a finding (m/s)
RECALL_MIN = 0.99
WITHIN_SHARE_MIN = 0.95
WITHIN_ABS_MS, WITHIN_REL = 0.5, 0.02
MEDIAN_GAP_MAX_MS = 0.2
REF_DV_CEILING_MS, REF_TOF_CEILING_DAYS = 100.0, 150.0   # the reference's search ceiling (design_reference.py)


class InputError(RuntimeError):
    """An input file is missing or unreadable (the message names it)."""


@dataclass(frozen=True)
class Stage:
    name: str            # short name (--stages)
    title: str
    artifact: str        # neoflyby.artifacts registry name of the run's table (its path comes from there)
    reference: str       # file name in the reference directory
    dv_key: str          # the stage's budget key in its provenance settings


STAGES = (
    Stage("cr3bp", "impulsive, CR3BP", "impulsive_cr3bp", "cr3bp.parquet", "dv_max_ms"),
    Stage("ephemeris", "impulsive, ephemeris model", "impulsive_ephemeris", "ephemeris.parquet", "dv_max_ms"),
    Stage("low_thrust_cr3bp", "low thrust, CR3BP", "low_thrust_cr3bp", "low_thrust_cr3bp.parquet", "dv_budget_ms"),
    Stage("low_thrust_ephemeris", "low thrust, ephemeris model", "low_thrust_ephemeris",
          "low_thrust_ephemeris.parquet", "dv_budget_ms"),
)


# ------------------------------------------------------------------------------------------------- input
def run_dir(results: str | Path) -> Path:
    """The run directory of ``results`` (a run's ``results/`` folder, or the directory that holds it)."""
    p = Path(results).resolve()
    if (p / "results").is_dir():
        return p
    if p.name == "results":
        return p.parent
    raise InputError(f"{p}: neither a run's results/ folder nor a directory holding one")


def stage_file(results, stage: Stage) -> Path:
    """The run's artifact of ``stage``, its path from the ``neoflyby.artifacts`` registry."""
    if str(REPO / "workflow") not in sys.path:
        sys.path.insert(0, str(REPO / "workflow"))
    from neoflyby import artifacts

    return run_dir(results) / artifacts.path(stage.artifact)


def read_table(path: Path, what: str) -> pd.DataFrame:
    if not Path(path).exists():
        raise InputError(f"{path}: missing ({what})")
    try:
        return pd.read_parquet(path)
    except Exception as e:      # noqa: BLE001 - any reader failure is reported with the file's name
        raise InputError(f"{path}: unreadable Parquet ({type(e).__name__}: {e})") from e


def run_search_inputs(run: Path) -> tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame]:
    """(CR3BP search rows of every TOF level, halo departure points, asteroid ephemerides) of the finished run
    ``run``; an :class:`InputError` names a missing or unreadable file."""
    res = Path(run) / "results"
    return (read_table(res / "impulsive" / "cr3bp_search.parquet", "the run's CR3BP search rows"),
            read_table(res / "cr3bp" / "departures.parquet", "halo departure points"),
            read_table(res / "ingest" / "ephemerides.parquet", "asteroid ephemerides"))


def run_config(run: Path, config: Path | None = None) -> dict:
    """The validated configuration ``config``, or the run's own ``config/config.yaml`` without it; an
    :class:`InputError` names a missing file."""
    import yaml
    from neoflyby.config import validate_config

    path = Path(config) if config is not None else Path(run) / "config" / "config.yaml"
    if not path.is_file():
        raise InputError(f"{path}: missing (give --config, or a run directory with config/)")
    return validate_config(yaml.safe_load(path.read_text()))


def search_again(cands: pd.DataFrame, dep: pd.DataFrame, eph: pd.DataFrame, cfg: dict) -> tuple[pd.DataFrame, float]:
    """Today's CR3BP stage (``neoflyby.impulsive.stage.design_cr3bp``, no reach screen) on the candidates
    ``cands`` (key columns) with the impulsive search settings of the validated config ``cfg`` (its dV budget
    and TOF limit are filters, not search settings): (search rows of every TOF level, CPU seconds)."""
    import time

    from neoflyby.impulsive import stage
    from neoflyby.ingest.rulectx import window_tdb_jd

    p = {k: v for k, v in cfg["impulsive"].items() if k not in ("dv_max_ms", "tof_max_days")}
    t = time.process_time()
    rows = stage.design_cr3bp(cands, dep, eph[eph["designation"].isin(set(cands["designation"]))], p,
                              cfg["cr3bp"]["mu"], cfg["cr3bp"]["length_unit_km"],
                              window_tdb_jd(cfg["window"]["start_utc"], cfg["window"]["end_utc"]))
    return rows, time.process_time() - t


def bundle_inputs(inputs: Path, designations=None) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(departure points, asteroid ephemeris blocks - of ``designations`` only when given) of the reference's
    inputs bundle ``inputs``; its ephemerides are untracked, so a missing file is an :class:`InputError` that
    says how to recover it from git."""
    fe = Path(inputs) / "results" / "ingest" / "ephemerides.parquet"
    if not fe.exists():
        raise InputError(f"{fe} is missing (untracked); recover it with git show "
                         f"4b2e1e7:tests/benchmarks/reference/inputs/results/ingest/ephemerides.parquet > {fe}")
    dep = read_table(Path(inputs) / "results" / "cr3bp" / "departures.parquet", "halo departure points")
    eph = read_table(fe, "asteroid ephemerides")
    return dep, (eph if designations is None else eph[eph["designation"].isin(set(designations))])


def provenance_config(path: Path) -> dict:
    """The ``config`` of the artifact's neoflyby provenance (``neoflyby.io.read_meta``), {} when absent."""
    import pyarrow.parquet as pq

    try:
        md = pq.read_schema(path).metadata or {}
    except Exception as e:      # noqa: BLE001
        raise InputError(f"{path}: unreadable Parquet metadata ({type(e).__name__}: {e})") from e
    raw = md.get(b"neoflyby")
    return (json.loads(raw) if raw else {}).get("config") or {}


def config_value(cfg: dict, key: str):
    """``key`` of a provenance config: at its top level (a table selected from search rows by the budget
    states it there), else in its ``settings`` (the stage's section), else in ``search.settings``."""
    for d in (cfg, cfg.get("settings"), (cfg.get("search") or {}).get("settings")):
        if isinstance(d, dict) and d.get(key) is not None:
            return d[key]
    return None


def run_budget(path: Path, stage: Stage, dv_max=None, tof_max=None) -> tuple[float, float, str]:
    """(dv_max m/s, tof_max days, where they came from) of the run's stage: the command line where given,
    else the artifact's provenance config (``dv_key`` and ``tof_max_days``, :func:`config_value`)."""
    cfg = provenance_config(path)
    dv = dv_max if dv_max is not None else config_value(cfg, stage.dv_key)
    tof = tof_max if tof_max is not None else config_value(cfg, "tof_max_days")
    if dv is None or tof is None:
        raise InputError(f"{path}: provenance config lacks {stage.dv_key!r} or 'tof_max_days' (top level or "
                         f"settings); give --dv-max and --tof-max")
    src = "command line" if dv_max is not None and tof_max is not None else \
        ("provenance" if dv_max is None and tof_max is None else "provenance and command line")
    return float(dv), float(tof), src


# ---------------------------------------------------------------------------------------------- filters
def within_budget(df: pd.DataFrame, dv_max_ms: float, tof_max_days: float) -> pd.Series:
    """Rows with dV <= ``dv_max_ms`` (m/s) and TOF <= ``tof_max_days`` (days), the stage's tolerances."""
    return (df["dv_total_ms"] <= dv_max_ms + DV_TOL_MS) & (df["tof_days"] <= tof_max_days + TOF_TOL_DAYS)


def reference_best(ref: pd.DataFrame, dv_max_ms: float, tof_max_days: float) -> pd.DataFrame:
    """The reference's feasible rows under the budget: per candidate (key, and ``cr3bp_departure_tdb_jd``
    when present) the cheapest found front design with dV <= dv_max and TOF <= tof_max (m/s, days)."""
    f = ref[ref["found"].astype(bool)] if "found" in ref.columns else ref
    f = f[within_budget(f, dv_max_ms, tof_max_days)]
    by = KEY + (["cr3bp_departure_tdb_jd"] if "cr3bp_departure_tdb_jd" in f.columns else [])
    return f.sort_values(by + ["dv_total_ms", "tof_days"]).drop_duplicates(by).reset_index(drop=True)


def reference_best_ephemeris(ref_eph: pd.DataFrame, ref_cr: pd.DataFrame | None, dv_max_ms: float,
                             tof_max_days: float) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The ephemeris reference's feasible rows under the budget, each from the departure epoch of the
    reference's best CR3BP design under the same budget (study 01 section 4.1). Returns (rows, unjudged):
    ``unjudged`` are the candidates whose CR3BP best has no ephemeris problem in the reference (a TOF limit
    the reference did not solve for). Rows built from a run's CR3BP designs (``cr3bp_source`` "run") or a
    reference without a CR3BP table are matched by key alone."""
    by_key = ref_cr is None or "cr3bp_departure_tdb_jd" not in ref_eph.columns or \
        ("cr3bp_source" in ref_eph.columns and (ref_eph["cr3bp_source"] == "run").all())
    best = reference_best(ref_eph, dv_max_ms, tof_max_days)
    if by_key:
        best = best.sort_values(KEY + ["dv_total_ms"]).drop_duplicates(KEY).reset_index(drop=True)
        return best, best.iloc[:0][KEY]
    cr = reference_best(ref_cr, dv_max_ms, tof_max_days)[KEY + ["departure_tdb_jd"]]
    cr = cr.merge(ref_eph[KEY].drop_duplicates(), on=KEY, how="inner")   # candidates of the ephemeris sample
    m = best.merge(cr.rename(columns={"departure_tdb_jd": "_dep"}), on=KEY, how="inner")
    m = m[(m["cr3bp_departure_tdb_jd"] - m["_dep"]).abs() <= EPOCH_TOL_DAYS].drop(columns="_dep")
    problems = ref_eph[KEY + ["cr3bp_departure_tdb_jd"]].drop_duplicates().merge(cr, on=KEY, how="inner")
    solved = problems[(problems["cr3bp_departure_tdb_jd"] - problems["departure_tdb_jd"]).abs()
                      <= EPOCH_TOL_DAYS][KEY].drop_duplicates()
    unjudged = cr[KEY].merge(solved.assign(_s=True), on=KEY, how="left")
    unjudged = unjudged[unjudged["_s"].isna()][KEY].reset_index(drop=True)
    return m.sort_values(KEY).reset_index(drop=True), unjudged


def run_feasible(run: pd.DataFrame, sample: pd.DataFrame, dv_max_ms: float, tof_max_days: float) -> pd.DataFrame:
    """The run's feasible rows of the sampled candidates within the budget (m/s, days)."""
    r = run[run["feasible"].astype(bool)]
    r = r[within_budget(r, dv_max_ms, tof_max_days)]
    return r.merge(sample[KEY].drop_duplicates(), on=KEY, how="inner").reset_index(drop=True)


# ----------------------------------------------------------------------------------------------- judging
def tolerance_ms(ref_dv: np.ndarray) -> np.ndarray:
    """The acceptance tolerance of a row: max(0.5 m/s, 2 % of the reference dV)."""
    return np.maximum(WITHIN_ABS_MS, WITHIN_REL * np.asarray(ref_dv, float))


def judge(ref_best: pd.DataFrame, run_feas: pd.DataFrame) -> dict:
    """Quality figures of the run's feasible rows ``run_feas`` against the reference's ``ref_best`` (both
    restricted to the sample and the budget; columns: the key, dv_total_ms m/s, tof_days days).

    Returns n_ref, n_run, n_both, recall (None without reference rows), lost_rows, lost_pairs, gap (m/s,
    ours - reference, per row feasible in both), gap_median / gap_p95 / gap_max, within_share (share of
    the rows feasible in both with dV <= reference + max(0.5 m/s, 2 %)), tof_median / tof_max_abs (days,
    ours - reference), cheaper (rows with ours < reference - 0.01 m/s) and run_only (feasible in the run,
    not in the reference): the last two are findings."""
    ref = ref_best[KEY + ["dv_total_ms", "tof_days"]].drop_duplicates(KEY)
    run = run_feas[KEY + ["dv_total_ms", "tof_days"]].drop_duplicates(KEY)
    m = ref.merge(run, on=KEY, how="outer", suffixes=("_ref", "_run"), indicator=True)
    both = m[m["_merge"] == "both"].drop(columns="_merge").reset_index(drop=True)
    lost = m[m["_merge"] == "left_only"][KEY + ["dv_total_ms_ref", "tof_days_ref"]].reset_index(drop=True)
    run_only = m[m["_merge"] == "right_only"][KEY + ["dv_total_ms_run", "tof_days_run"]].reset_index(drop=True)
    ref_pairs = ref[PAIR].drop_duplicates()
    run_pairs = run[PAIR].drop_duplicates().assign(_r=True)
    lp = ref_pairs.merge(run_pairs, on=PAIR, how="left")
    lost_pairs = lp[lp["_r"].isna()][PAIR].sort_values(PAIR).reset_index(drop=True)
    gap = (both["dv_total_ms_run"] - both["dv_total_ms_ref"]).to_numpy(float)
    dtof = (both["tof_days_run"] - both["tof_days_ref"]).to_numpy(float)
    ok = gap <= tolerance_ms(both["dv_total_ms_ref"].to_numpy(float))
    both = both.assign(gap_ms=gap, tof_diff_days=dtof, within=ok)
    q = (lambda f: float(f(gap))) if gap.size else (lambda f: None)
    return {
        "n_ref": len(ref), "n_run": len(run), "n_both": len(both),
        "recall": len(both) / len(ref) if len(ref) else None,
        "lost_rows": lost, "lost_pairs": lost_pairs, "n_ref_pairs": len(ref_pairs), "both": both,
        "gap_median": q(np.median), "gap_p95": q(lambda g: np.quantile(g, 0.95)), "gap_max": q(np.max),
        "within_share": float(ok.mean()) if ok.size else None, "n_within": int(ok.sum()),
        "tof_median": float(np.median(dtof)) if dtof.size else None,
        "tof_max_abs": float(np.max(np.abs(dtof))) if dtof.size else None,
        "cheaper": both[gap < -FINDING_MS].reset_index(drop=True), "run_only": run_only,
    }


def verdict(j: dict) -> tuple[str, list[str]]:
    """PASS / FAIL against the acceptance of issue 32 point 1 ("n/a" without reference-feasible rows), with
    the failed criteria."""
    if not j["n_ref"]:
        return "n/a", ["no reference-feasible rows under this budget: nothing to judge"]
    why = []
    if len(j["lost_pairs"]):
        why.append(f"{len(j['lost_pairs'])} (designation, lpoint) pair(s) lost")
    if j["recall"] < RECALL_MIN:
        why.append(f"recall {100 * j['recall']:.1f} % < {100 * RECALL_MIN:.0f} %")
    if j["within_share"] is not None and j["within_share"] < WITHIN_SHARE_MIN:
        why.append(f"within-tolerance share {100 * j['within_share']:.1f} % < {100 * WITHIN_SHARE_MIN:.0f} %")
    if j["gap_median"] is not None and j["gap_median"] > MEDIAN_GAP_MAX_MS:
        why.append(f"median gap {j['gap_median']:+.3f} m/s > {MEDIAN_GAP_MAX_MS} m/s")
    return ("FAIL" if why else "PASS"), why


# ---------------------------------------------------------------------------------------------- report
def print_brief(j: dict, title: str, list_cheaper: bool = False, out=sys.stdout) -> None:
    """A few lines of :func:`judge`'s figures with :func:`verdict` after ``title``: recall and pairs lost, the
    gap quantiles (when rows are feasible in both), then every row lost, beyond the tolerance and - with
    ``list_cheaper`` - cheaper than the reference (m/s, days); the stage-on-reference scripts print it."""
    v, why = verdict(j)
    w = lambda s: print(s, file=out)    # noqa: E731
    w(f"{title}: {v} {'; '.join(why)}")
    w(f"  recall {j['n_both']}/{j['n_ref']} = {100 * (j['recall'] or 0):.1f} %, pairs lost "
      f"{len(j['lost_pairs'])} of {j['n_ref_pairs']} {[tuple(x) for x in j['lost_pairs'].to_numpy()]}")
    if j["n_both"]:
        w(f"  gap ours - reference (m/s): median {j['gap_median']:+.3f}, p95 {j['gap_p95']:+.3f}, max "
          f"{j['gap_max']:+.3f}; within max(0.5 m/s, 2 %): {100 * j['within_share']:.1f} %; cheaper than the "
          f"reference: {len(j['cheaper'])}; feasible only here: {len(j['run_only'])}")
    for _, r in j["lost_rows"].iterrows():
        w(f"  lost: {r['designation']} {r['lpoint']} {int(r['departure_index'])} "
          f"(reference {r['dv_total_ms_ref']:.2f} m/s, {r['tof_days_ref']:.1f} d)")
    for _, r in j["both"][~j["both"]["within"]].iterrows():
        w(f"  beyond the tolerance: {r['designation']} {r['lpoint']} {int(r['departure_index'])} "
          f"{r['dv_total_ms_run']:.2f} against {r['dv_total_ms_ref']:.2f} m/s")
    for _, r in (j["cheaper"].iterrows() if list_cheaper else ()):
        w(f"  cheaper than the reference: {r['designation']} {r['lpoint']} {int(r['departure_index'])} "
          f"{r['dv_total_ms_run']:.2f} against {r['dv_total_ms_ref']:.2f} m/s")


def _row(r) -> str:
    return f"{r['designation']} {r['lpoint']} dep {int(r['departure_index'])} (CA TDB JD {r['ca_tdb_jd']:.3f})"


def _mark(ok: bool) -> str:
    return "ok" if ok else "FAIL"


def report(stage: Stage, path: Path, budget: tuple, n_sample: int, j: dict, unjudged=None, n_list: int = 20,
           out=sys.stdout) -> str:
    """Print the figures of one stage; returns its verdict."""
    dv_max, tof_max, src = budget
    w = lambda s="": print(s, file=out)   # noqa: E731
    w(f"== {stage.title}: {path} (budget {dv_max:g} m/s, TOF {tof_max:g} d, from {src}) ==")
    if dv_max > REF_DV_CEILING_MS + DV_TOL_MS or tof_max > REF_TOF_CEILING_DAYS + TOF_TOL_DAYS:
        w(f"  WARNING: the reference was searched to {REF_DV_CEILING_MS:g} m/s and {REF_TOF_CEILING_DAYS:g} d only")
    w(f"  sample: {n_sample} candidates; reference-feasible rows {j['n_ref']} ({j['n_ref_pairs']} pairs); "
      f"run-feasible rows of the sample {j['n_run']}")
    if unjudged is not None and len(unjudged):
        w(f"  not judged: {len(unjudged)} candidate(s) whose reference CR3BP best under this budget has no "
          f"ephemeris problem in the reference")
    v, why = verdict(j)
    if j["n_ref"]:
        w(f"  recall {j['n_both']}/{j['n_ref']} = {100 * j['recall']:.1f} %   [>= {100 * RECALL_MIN:.0f} %: "
          f"{_mark(j['recall'] >= RECALL_MIN)}]")
        w(f"  pairs lost: {len(j['lost_pairs'])}   [none: {_mark(not len(j['lost_pairs']))}]")
        for _, r in j["lost_pairs"].head(n_list).iterrows():
            w(f"    {r['designation']} {r['lpoint']}")
        w(f"  rows lost (feasible in the reference, not in the run): {len(j['lost_rows'])}")
        for _, r in j["lost_rows"].head(n_list).iterrows():
            w(f"    {_row(r)}: reference {r['dv_total_ms_ref']:.3f} m/s, {r['tof_days_ref']:.2f} d")
    if j["n_both"]:
        w(f"  dV gap ours - reference on {j['n_both']} rows: median {j['gap_median']:+.3f}, p95 {j['gap_p95']:+.3f}, "
          f"max {j['gap_max']:+.3f} m/s   [median <= {MEDIAN_GAP_MAX_MS}: {_mark(j['gap_median'] <= MEDIAN_GAP_MAX_MS)}]")
        w(f"  within max({WITHIN_ABS_MS} m/s, {100 * WITHIN_REL:.0f} %) of the reference: {j['n_within']}/{j['n_both']}"
          f" = {100 * j['within_share']:.1f} %   [>= {100 * WITHIN_SHARE_MIN:.0f} %: "
          f"{_mark(j['within_share'] >= WITHIN_SHARE_MIN)}]")
        worst = j["both"][~j["both"]["within"]].sort_values("gap_ms", ascending=False)
        for _, r in worst.head(n_list).iterrows():
            w(f"    {_row(r)}: ours {r['dv_total_ms_run']:.3f}, reference {r['dv_total_ms_ref']:.3f} m/s "
              f"({r['gap_ms']:+.3f})")
        w(f"  TOF difference ours - reference: median {j['tof_median']:+.3f} d, max |.| {j['tof_max_abs']:.3f} d")
    w(f"  findings, ours < reference - {FINDING_MS} m/s: {len(j['cheaper'])}")
    for _, r in j["cheaper"].head(n_list).iterrows():
        w(f"    {_row(r)}: ours {r['dv_total_ms_run']:.3f} m/s {r['tof_days_run']:.2f} d, reference "
          f"{r['dv_total_ms_ref']:.3f} m/s {r['tof_days_ref']:.2f} d")
    w(f"  findings, feasible in the run but not in the reference: {len(j['run_only'])}")
    for _, r in j["run_only"].head(n_list).iterrows():
        w(f"    {_row(r)}: ours {r['dv_total_ms_run']:.3f} m/s, {r['tof_days_run']:.2f} d")
    w(f"  verdict: {v}" + (f" ({'; '.join(why)})" if why else ""))
    w()
    return v


# ------------------------------------------------------------------------------------------------- main
GRID_FILE = "cr3bp_grid.parquet"       # the CR3BP reference's grid-start supplement, judged with cr3bp.parquet
JUDGED_FILES = tuple(s.reference for s in STAGES) + (GRID_FILE,)


def reference_identity(reference: Path) -> str:
    """One line naming the reference judged against: its ``MANIFEST.json`` (written by ``design_reference.py
    freeze``) hash and freeze time, after every file it lists is checked against its recorded sha256
    (:class:`InputError` naming the file when one differs or is missing, and when a table this script judges
    lies there unlisted: a changed reference is not the frozen one). A directory without a manifest is a
    provisional freeze, said so - refused for the repository's own reference (``tests/benchmarks/reference``),
    whose manifest is committed."""
    from neoflyby.io import file_sha256

    mf = reference / "MANIFEST.json"
    if not mf.exists():
        if reference.resolve() == (HERE / "reference").resolve():
            raise InputError(f"{mf}: missing - the committed reference's manifest (git checkout it)")
        return f"reference {reference}: no MANIFEST.json (a provisional freeze, not the frozen reference)"
    try:
        m = json.loads(mf.read_text())
        files = m["files"]
        recs = sorted((str(k), str(v["sha256"])) for k, v in files.items())
    except (ValueError, KeyError, TypeError, AttributeError) as e:
        raise InputError(f"{mf}: unreadable manifest ({type(e).__name__}: {e})") from e
    unlisted = [n for n in JUDGED_FILES if (reference / n).exists() and n not in files]
    if unlisted:
        raise InputError(f"{reference}: {unlisted} lie beside {mf} but are not in it (not the frozen reference)")
    for name, sha in recs:
        f = reference / name
        if not f.exists():
            raise InputError(f"{f}: listed in {mf} but missing")
        if file_sha256(f) != sha:
            raise InputError(f"{f}: sha256 differs from {mf} (the reference was changed after its freeze; "
                             "re-freeze it with design_reference.py freeze, with the reason in the commit)")
    return (f"reference {reference}: MANIFEST.json sha256 {file_sha256(mf)[:16]}, frozen {m.get('frozen_utc', '?')}, "
            f"{len(files)} files checked")


def evaluate(results, reference: Path, stages, dv_max=None, tof_max=None, n_list: int = 20, out=sys.stdout) -> dict:
    """Judge every stage of ``stages`` the reference holds; returns {stage name: verdict}."""
    reference = Path(reference)
    if not reference.is_dir():
        raise InputError(f"{reference}: no reference directory (build it with tests/benchmarks/design_reference.py)")
    print(reference_identity(reference), file=out)
    verdicts = {}
    ref_cr = None
    if (reference / "cr3bp.parquet").exists():
        ref_cr = read_table(reference / "cr3bp.parquet", "CR3BP reference")
        if (reference / GRID_FILE).exists():      # the grid-start supplement (design_reference cr3bp-grid)
            ref_cr = pd.concat([ref_cr, read_table(reference / GRID_FILE, "CR3BP reference, grid starts")],
                               ignore_index=True)
    for stage in STAGES:
        if stage.name not in stages:
            continue
        rf = reference / stage.reference
        if not rf.exists():
            print(f"== {stage.title}: no {rf} in the reference: not judged ==\n", file=out)
            continue
        try:
            ref = ref_cr if stage.name == "cr3bp" else read_table(rf, f"{stage.title} reference")
            path = stage_file(results, stage)
            run = read_table(path, f"the run's {stage.title} rows")
            budget = run_budget(path, stage, dv_max, tof_max)
            for col in KEY + ["dv_total_ms", "tof_days"]:
                for df, f in ((ref, rf), (run, path)):
                    if len(df) and col not in df.columns:
                        raise InputError(f"{f}: no column {col!r}")
            if "feasible" not in run.columns:
                raise InputError(f"{path}: no column 'feasible'")
        except InputError as e:       # the other stages are still judged; main() then exits with 2
            print(f"== {stage.title}: not judged: {e} ==\n", file=out)
            print(f"design_quality.py: {e}", file=sys.stderr)
            verdicts[stage.name] = "unreadable"
            continue
        sample = ref[KEY].drop_duplicates()
        unjudged = None
        if stage.name == "ephemeris":
            best, unjudged = reference_best_ephemeris(ref, ref_cr, budget[0], budget[1])
        else:
            best = reference_best(ref, budget[0], budget[1])
        feas = run_feasible(run, sample, budget[0], budget[1])
        if unjudged is not None and len(unjudged):      # candidates without a reference answer: not judged
            drop = unjudged.assign(_u=True)
            feas = feas.merge(drop, on=KEY, how="left")
            feas = feas[feas["_u"].isna()].drop(columns="_u")
        j = judge(best, feas)
        verdicts[stage.name] = report(stage, path, budget, len(sample), j, unjudged, n_list, out)
    return verdicts


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("results", help="a finished run's results/ folder (or its run directory)")
    ap.add_argument("--reference", type=Path, default=HERE / "reference")
    ap.add_argument("--dv-max", type=float, default=None, help="budget (m/s) instead of the run's provenance")
    ap.add_argument("--tof-max", type=float, default=None, help="TOF limit (days) instead of the run's provenance")
    ap.add_argument("--stages", nargs="*", default=[s.name for s in STAGES], choices=[s.name for s in STAGES])
    ap.add_argument("--list", type=int, default=20, help="rows listed per category")
    a = ap.parse_args(argv)
    try:
        v = evaluate(a.results, a.reference, a.stages, a.dv_max, a.tof_max, a.list)
    except InputError as e:
        print(f"design_quality.py: {e}", file=sys.stderr)
        return 2
    print("summary: " + (", ".join(f"{k} {x}" for k, x in v.items()) or "no stage judged"))
    return 2 if "unreadable" in v.values() else 0


if __name__ == "__main__":
    raise SystemExit(main())
