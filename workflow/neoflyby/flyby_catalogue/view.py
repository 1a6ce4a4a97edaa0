"""The flyby catalogue of a finished run, one row per feasible design, with everything the run knows about it.

Read by ``neoflyby flybys`` / ``neoflyby show`` and the report's catalogue and per-asteroid pages. Rows are
the feasible impulsive designs of both models (``impulsive/cr3bp.parquet``, ``impulsive/ephemeris.parquet``;
key designation, encounter, L-point, departure point, model) joined with, where the run has them:

* the thrusting refinements of the same model (``refine/quasi_impulsive_<model>.parquet``: quasi-impulsive
  dV; ``refine/low_thrust_<model>.parquet``: optimal and sub-optimal low-thrust dV);
* the navigation class of the departure (``navigation/montecarlo.parquet``, two-TCM strategy, simulated for
  the cheapest and the dearest departure of each flyby, study 02 §4): ``accurate`` (B-plane 3-sigma
  semi-major axis below ``accurate_km`` and at most ``max_over_budget_share`` of the runs over the TCM
  budget — the thresholds of the run, read from the artifact's provenance), ``precise, over budget``,
  ``inaccurate``, ``not visible`` (no six-hour detection at the camera's limiting magnitude), or ``not
  simulated`` (a departure between the two).

Units: dV m/s, TOF days, speeds km/s, epochs TDB Julian dates and UTC strings.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from ..artifacts import PLAN_KEYS, locate, path
from ..io import read_meta, read_parquet

KEY = list(PLAN_KEYS)               # one flyby candidate (the registry's key)
MODELS = ("cr3bp", "ephemeris")
REQUIRED = ("impulsive_cr3bp",)          # artifact registry names (neoflyby.artifacts)
COLUMNS = ["designation", "encounter_utc", "year", "lpoint", "departure_index", "model", "dv_ms", "tof_days",
           "v_flyby_kms", "departure_utc", "quasi_impulsive_dv_ms", "low_thrust_dv_ms", "low_thrust_subopt_dv_ms",
           "navigation", "bplane_sma_3sigma_km", "ca_tdb_jd", "encounter_tdb_jd", "diameter_m", "H"]


class RunIncomplete(Exception):
    """The results directory is missing or lacks an artifact the view needs."""


def _read(root: Path, name: str, columns=None, **wc) -> pd.DataFrame | None:
    """The artifact ``name`` (registry name) of the run at ``root``, or None when it is not there."""
    p = locate(root, name, **wc)
    return read_parquet(p, columns) if p.is_file() else None


def check_run(root: Path) -> None:
    root = Path(root)
    if not root.is_dir():
        raise RunIncomplete(f"{root}: no results directory (run the pipeline first: see the README)")
    missing = [path(r) for r in REQUIRED if not locate(root, r).is_file()]
    if missing:
        raise RunIncomplete(f"{root}: the run is incomplete, {', '.join(missing)} missing (finish it with "
                            f"'neoflyby resume')")


def navigation_classes(mc: pd.DataFrame | None, meta: dict | None) -> pd.DataFrame:
    """(designation, ca_tdb_jd, lpoint, departure_index) -> navigation class and B-plane 3-sigma (km)."""
    cols = KEY + ["navigation", "bplane_sma_3sigma_km"]
    if mc is None or not len(mc):
        return pd.DataFrame(columns=cols)
    cfg = (meta or {}).get("config", {})
    acc, share = float(cfg.get("accurate_km", 100.0)), float(cfg.get("max_over_budget_share", 0.01))
    out = []
    for k, g in mc.groupby(KEY, sort=False):
        two = g[(g["strategy"] == "two_tcm") & g["visible"].astype(bool)]
        if not g["visible"].astype(bool).any():
            cls, sma = "not visible", np.nan
        elif not len(two):
            cls, sma = "not visible", np.nan
        else:
            r = two.iloc[0]
            sma = float(r["bplane_sma_3sigma_km"])
            if sma < acc and float(r["over_budget_share"]) <= share:
                cls = "accurate"
            elif sma < acc:
                cls = "precise, over budget"
            else:
                cls = "inaccurate"
        out.append(dict(zip(KEY, k), navigation=cls, bplane_sma_3sigma_km=sma))
    return pd.DataFrame(out, columns=cols)


def impulsive_tables(root: Path, dv_max: float | None = None, tof_max: float | None = None) -> tuple[dict, list]:
    """The impulsive design tables of both models under a dV budget ``dv_max`` (m/s) and a TOF limit
    ``tof_max`` (days), and notes on what they leave out. None (or the run's own values) reads the run's
    tables; other values are answered from the search artifacts, which reach the search ceiling
    (``impulsive/{cr3bp,ephemeris}_search.parquet``, issue 32 point 2) - with no rerun. The ephemeris-model
    search covers the CR3BP designs of the run's TOF level only, so another level is answered in the CR3BP
    alone (a note says which rerun gives the rest)."""
    cr_path = locate(root, "impulsive_cr3bp")
    cfg = read_meta(cr_path).get("config", {}) if cr_path.is_file() else {}
    run_dv, run_tof = cfg.get("dv_max_ms"), cfg.get("tof_max_days")
    dv = run_dv if dv_max is None else float(dv_max)
    tof = run_tof if tof_max is None else float(tof_max)
    notes = []
    if run_dv is None or (dv <= run_dv and tof == run_tof):
        # within the run's own budget and limit its tables hold every row (select() filters a smaller budget)
        return {m: _read(root, f"impulsive_{m}") for m in MODELS}, notes
    search = _read(root, "impulsive_cr3bp_search")
    if search is None:
        raise RunIncomplete(f"{root}: {path('impulsive_cr3bp_search')} is missing; the budget and TOF limit of this "
                            f"run ({run_dv:g} m/s, {run_tof:g} d) are the only ones it can answer")
    ceiling = float(search["tof_level_days"].max())
    ceil_dv = float((read_meta(locate(root, "impulsive_cr3bp_search")).get("config", {}).get("settings", {})
                     .get("search_dv_ceiling_ms", dv)))
    if dv > ceil_dv + 1e-9:
        raise RunIncomplete(f"dV {dv:g} m/s is above the run's search ceiling {ceil_dv:g} m/s "
                            "(impulsive.search_dv_ceiling_ms): rerun with a higher ceiling")
    from ..impulsive import stage      # local on purpose: the stage (numba) only for another budget or limit

    try:
        cr = stage.select_designs(search, dv, tof)
        same_level = stage.select_level(search["tof_level_days"].unique(), tof) == \
            stage.select_level(search["tof_level_days"].unique(), run_tof)
    except ValueError as e:
        raise RunIncomplete(str(e)) from None
    out = {"cr3bp": cr, "ephemeris": None}
    eph = _read(root, "impulsive_ephemeris_search")
    if eph is not None and same_level:
        out["ephemeris"] = stage.select_ephemeris(eph, cr, dv, tof)
    elif eph is not None:
        notes.append(f"ephemeris-model designs at the TOF level of {tof:g} d need a rerun: snakemake --config "
                     f"'impulsive={{tof_max_days: {tof:g}}}' (no CR3BP search reruns; the row memo serves every row "
                     "downstream whose design did not change)")
    if dv > run_dv:
        notes.append(f"refinement and navigation columns only for designs within the run's budget {run_dv:g} m/s")
    if tof < ceiling and tof != run_tof:
        notes.append(f"TOF limit {tof:g} d answered at the searched level "
                     f"{stage.select_level(search['tof_level_days'].unique(), tof):g} d")
    return out, notes


def flyby_rows(results: str | Path, dv_max: float | None = None, tof_max: float | None = None,
               notes: list | None = None) -> pd.DataFrame:
    """Every feasible design of the run (see the module docstring), sorted by encounter, asteroid, L-point,
    departure point, model; under another budget ``dv_max`` (m/s, up to the search ceiling) or TOF limit
    ``tof_max`` (days) from the search artifacts (:func:`impulsive_tables`; what that leaves out is appended
    to ``notes``). Raises RunIncomplete naming what is missing."""
    root = Path(results)
    check_run(root)
    tables, why = impulsive_tables(root, dv_max, tof_max)
    if notes is not None:
        notes.extend(why)
    tg = _read(root, "targets", ["designation", "ca_tdb_jd", "diameter_m", "H"])
    mc = _read(root, "navigation_baseline")
    nav = navigation_classes(mc, read_meta(locate(root, "navigation_baseline")) if mc is not None else None)
    parts = []
    for model in MODELS:
        imp = tables[model]
        if imp is None:
            continue
        f = imp[imp["feasible"].astype(bool)].copy()
        f = f.rename(columns={"dv_total_ms": "dv_ms"})
        f["model"] = model
        qi = _read(root, "quasi_impulsive_{model}", model=model)
        if qi is not None:
            q = qi[qi["feasible"].astype(bool)][KEY + ["dv_total_ms"]].rename(columns={"dv_total_ms": "quasi_impulsive_dv_ms"})
            f = f.merge(q, on=KEY, how="left")
        lt = _read(root, "low_thrust_{model}", model=model)
        if lt is not None:
            lcols = KEY + ["dv_total_ms"] + (["subopt_dv_ms"] if "subopt_dv_ms" in lt.columns else [])
            lq = lt[lt["feasible"].astype(bool)][lcols].rename(
                columns={"dv_total_ms": "low_thrust_dv_ms", "subopt_dv_ms": "low_thrust_subopt_dv_ms"})
            f = f.merge(lq, on=KEY, how="left")
        parts.append(f)
    df = pd.concat(parts, ignore_index=True)
    if df.empty:                # no feasible design in the run (report.stage.empty_run_reason says why)
        return pd.DataFrame({c: pd.Series(dtype=object) for c in COLUMNS})
    df = df.merge(nav, on=KEY, how="left")
    df["navigation"] = df["navigation"].fillna("not simulated" if mc is not None else "not run")
    if tg is not None:
        df = df.merge(tg.drop_duplicates(["designation", "ca_tdb_jd"]), on=["designation", "ca_tdb_jd"], how="left")
    df["year"] = df["encounter_utc"].astype(str).str[:4].astype(int)
    for c in COLUMNS:
        if c not in df.columns:
            df[c] = np.nan
    return df[COLUMNS].sort_values(["ca_tdb_jd", "designation", "lpoint", "departure_index", "model"]) \
        .reset_index(drop=True)


def select(df: pd.DataFrame, lpoint: str | None = None, year: int | None = None, dv_max: float | None = None,
           model: str | None = None, asteroid: str | None = None) -> pd.DataFrame:
    """Rows matching every given filter (``asteroid``: a designation, name or number, case-insensitive, as
    the catalogue's ``select``)."""
    m = pd.Series(True, index=df.index)
    if lpoint:
        m &= df["lpoint"] == lpoint
    if year is not None:
        m &= df["year"] == int(year)
    if dv_max is not None:
        m &= df["dv_ms"] <= float(dv_max)
    if model:
        m &= df["model"] == model
    if asteroid:
        m &= matches(df["designation"], asteroid)
    return df[m].reset_index(drop=True)


def matches(designations: pd.Series, query: str) -> pd.Series:
    """Designations naming the asteroid ``query``: ``(99942) Apophis`` matches ``99942``, ``Apophis``,
    ``(99942) Apophis`` and ``apophis``; ``2017 XC62`` matches itself."""
    q = str(query).strip().lower()
    d = designations.astype(str).str.lower()
    num = d.str.extract(r"^\((\d+)\)\s*(.*)$")
    return (d == q) | (num[0] == q.strip("()")) | (num[1] == q)
