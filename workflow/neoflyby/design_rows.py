"""The design-row contract every design stage shares (study 01 sections 4.1-5): the key of a flyby candidate,
the columns of a design table and their order, and the one function that turns a stage's row dictionaries into
such a table. The impulsive (CR3BP and ephemeris-model), refinement (multi-impulse, quasi-impulsive) and
low-thrust stages write their tables through :func:`finish_rows`; none reaches into another stage for it.

Units: dV in m/s, durations in days, epochs TDB Julian dates (``*_tdb_jd``) with their UTC labels
(``*_utc``, ISO 8601), distances in km, speeds in km/s.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from . import timescales as ts
from .artifacts import PLAN_KEYS
from .sharding import batch_interleaved

KEY = list(PLAN_KEYS)               # one flyby candidate: the registry's key of every design table

COLUMNS = KEY + ["feasible", "reason", "dv_total_ms", "dv1_ms", "dv2_ms", "n_impulses", "t_dv2_days", "tof_days",
                 "departure_tdb_jd", "departure_utc", "encounter_tdb_jd", "encounter_utc", "miss_km", "v_flyby_kms",
                 "dc_iterations", "source"]


# the reason of a candidate the reach screen kept from the search (impulsive.reach; read by the report and the
# diagnoses, which need not import the stage for it)
SCREENED = "outside the sampled reachable region of its departure point (reach screen)"


def finish_rows(rows, also=()) -> pd.DataFrame:
    """The design rows as a frame in the :data:`COLUMNS` order (then the stage's own columns); ``also`` names
    stage columns an empty result must still carry (no candidate: the table keeps its schema)."""
    df = pd.DataFrame(rows)
    for c in [*COLUMNS, *also]:
        if c not in df.columns:
            df[c] = np.nan
    if df.empty:                # the key columns keep the types a table with rows has (merges stay valid)
        df = df.astype({"designation": object, "lpoint": object, "departure_index": "int64", "source": object})
    for c, src in (("departure_utc", "departure_tdb_jd"), ("encounter_utc", "encounter_tdb_jd")):
        ok = df[src].notna()
        df[c] = pd.Series([None] * len(df), dtype="string")
        if ok.any():
            df.loc[ok, c] = ts.tdb_jd_to_utc_iso(df.loc[ok, src].to_numpy(dtype=float))
    df["feasible"] = df["feasible"].astype(bool)
    df["reason"] = df["reason"].fillna("").astype("string")
    rest = [c for c in df.columns if c not in COLUMNS]
    return df[COLUMNS + rest]


def ephemeris_blocks(eph: pd.DataFrame, rows: pd.DataFrame) -> pd.DataFrame:
    """The ephemeris blocks of the asteroids of ``rows`` (no rows: no block)."""
    return eph[eph["designation"].isin(set(rows["designation"]))] if len(rows) else eph.iloc[:0]


def batch_rows(rows: pd.DataFrame, n_batches: int, batch: int) -> pd.DataFrame:
    """Batch ``batch`` of ``n_batches`` of the design rows ``rows``: in :data:`KEY` order, interleaved
    (:func:`neoflyby.sharding.batch_interleaved`), so that every batch gets its share of each asteroid's rows."""
    rows = rows.sort_values(KEY).reset_index(drop=True)
    return rows.iloc[batch_interleaved(len(rows), n_batches, batch)]


def log_reasons(log, rows: pd.DataFrame, what: str) -> None:
    """One log line per reason of the infeasible ``rows``: '<what>: n x reason'."""
    if len(rows):
        for reason, n in rows.loc[~rows["feasible"].astype(bool), "reason"].value_counts().items():
            log.info("%s: %d x %s", what, n, reason)
