"""What the impulsive rules need besides the stage's tables (01 section 4.1): the row memos keyed by the
settings that change a row, the batch's ephemeris blocks, and the verdict counts for the log and the
provenance. The rule scripts read, call :mod:`neoflyby.impulsive.stage` and write the artifact.
"""

from __future__ import annotations

import logging

import pandas as pd

from ..design_rows import batch_rows, log_reasons
from ..ingest.rulectx import window_tdb_jd
from ..rowmemo import RowMemo
from . import stage

log = logging.getLogger("neoflyby")


def cr3bp_memo(memo_dir: str, settings: dict, mu: float, length_unit_km: float, window_utc) -> RowMemo:
    """The CR3BP search's row memo: keyed by the settings but the shard count (shards change no row), the
    CR3BP constants and the window as TDB Julian dates, and the stage's code."""
    cfg = {"settings": {k: v for k, v in settings.items() if k != "n_batches"}, "mu": mu,
           "length_unit_km": length_unit_km, "window": list(window_tdb_jd(*window_utc))}
    return RowMemo(memo_dir or None, "impulsive_cr3bp", cfg, code=[stage.__file__])


def ephemeris_memo(memo_dir: str, settings: dict, model: dict) -> RowMemo:
    """The ephemeris-model search's row memo: the settings but the shard count, the n-body model, the code."""
    cfg = {"settings": {k: v for k, v in settings.items() if k != "n_batches"}, "model": dict(model)}
    return RowMemo(memo_dir or None, "impulsive_ephemeris", cfg, code=[stage.__file__])


def cr3bp_counts(out: pd.DataFrame, settings: dict) -> dict:
    """Log the verdicts at the search ceiling of a CR3BP batch; its counts for the provenance."""
    ceil = out[out["tof_level_days"] == out["tof_level_days"].max()] if len(out) else out
    n_ok = int(ceil["feasible"].sum()) if len(ceil) else 0
    log_reasons(log, ceil, "at the ceiling, infeasible")
    log.info("%d of %d candidates feasible at the ceiling (%g m/s, %g d)", n_ok, len(ceil),
             settings["search_dv_ceiling_ms"], settings["search_tof_ceiling_days"])
    return {"candidates": len(ceil), "rows": len(out), "feasible_at_ceiling": n_ok}


def ephemeris_batch(search: pd.DataFrame, settings: dict, tof_max_days: float, n_batches: int, batch: int):
    """(the batch's CR3BP rows feasible at the ceiling at the TOF level ``tof_max_days``, the same candidates'
    rows at the TOF ceiling): the ephemeris search of a level continues the ceiling level's design where its
    CR3BP design and TOF fit (:func:`neoflyby.impulsive.stage.design_ephemeris`)."""
    ceiling = settings["search_dv_ceiling_ms"]
    level = stage.select_designs(search, ceiling, tof_max_days)
    feas = level[level["ceiling_feasible"]]
    part = batch_rows(feas, n_batches, batch)
    log.info("%d CR3BP candidates feasible at the ceiling (%g m/s) at the TOF level of %g d, %d in batch %d/%d",
             len(feas), ceiling, tof_max_days, len(part), batch, n_batches)
    top = stage.select_designs(search, ceiling, settings["search_tof_ceiling_days"])
    return part, top.merge(part[stage.KEY], on=stage.KEY, how="inner", validate="one_to_one")


def ephemeris_counts(out: pd.DataFrame, settings: dict, tof_max_days: float) -> dict:
    """Log the verdicts of an ephemeris-model batch; its counts for the provenance."""
    n_up = out.attrs.pop("counts", {}).get("from_ceiling_level", 0)   # attrs would be stored in the Parquet
    if tof_max_days < settings["search_tof_ceiling_days"]:
        log.info("%d of %d rows are the ceiling level's ephemeris-model design (its CR3BP design and its TOF fit "
                 "the %g-d level); the others searched at the level", n_up, len(out), tof_max_days)
    n_ok = int(out["feasible"].sum()) if len(out) else 0
    log_reasons(log, out, "infeasible")
    log.info("%d of %d CR3BP solutions survive in the ephemeris model (at the ceiling)", n_ok, len(out))
    return {"candidates": len(out), "feasible_at_ceiling": n_ok, "from_ceiling_level": n_up}
