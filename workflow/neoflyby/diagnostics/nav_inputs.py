"""A finished run's navigation inputs for the diagnoses that rerun the stage's Monte Carlo (02 sections 4-5).

:func:`load` reads, through the artifact registry, the baseline Monte Carlo (its provenance gives the run's
navigation settings), the impulsive ephemeris-model rows (the analysed cases), the ground campaign, the
catalogue and the ephemerides of the analysed asteroids. Units as the stage's: km, km/s, m/s, TDB.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import NamedTuple

import pandas as pd

from ..artifacts import locate
from ..config import load_config
from ..io import read_meta, read_parquet
from ..navigation import stage as ns


class Inputs(NamedTuple):
    settings: dict            # the run's navigation settings (keys added since the run: today's defaults)
    baseline: pd.DataFrame    # navigation/montecarlo.parquet
    cases: pd.DataFrame       # the analysed cases (ns.analysed_cases)
    post: dict                # post-campaign covariances (ns.post_from_table)
    catalog: pd.DataFrame
    eph: pd.DataFrame         # ephemerides of the analysed asteroids only


def load(results, who: str) -> Inputs | None:
    """The navigation inputs of the run whose ``results/`` folder is ``results``; None after one line on
    stderr naming the first missing artifact (``who`` the diagnosis)."""
    r = Path(results)
    files = {k: locate(r, v) for k, v in {"mc": "navigation_baseline", "imp": "impulsive_ephemeris",
                                          "ground": "ground_campaign", "cat": "catalog", "eph": "ephemerides"}.items()}
    for f in files.values():
        if not f.is_file():
            print(f"{who}: {f} missing (a finished run's results/ is needed)", file=sys.stderr)
            return None
    # each configuration key added since the run takes today's default, which keeps the run's behaviour
    p = {**load_config()["navigation"], **dict(read_meta(files["mc"])["config"])}
    cases = ns.analysed_cases(read_parquet(files["imp"]), p)
    eph = read_parquet(files["eph"])
    return Inputs(p, read_parquet(files["mc"]), cases, ns.post_from_table(read_parquet(files["ground"])),
                  read_parquet(files["cat"]), eph[eph["designation"].isin(set(cases["designation"]))])
