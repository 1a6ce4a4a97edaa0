"""The threshold TCM1 at other thresholds (issue 33, navigation: the study reads its TCM1-timing result at a
1,060-km threshold, the pipeline's ``navigation.tcm1_threshold_km`` is 5,000 km).

A **consistency check**, not an independent one: it reruns the stage's own Monte Carlo
(``neoflyby.navigation.stage.montecarlo_rows``, the same linear model, seeds and cases as the run's
``montecarlo_batch`` rules) for the ``tcm1_threshold`` strategy only, with the run's navigation settings
(the provenance of ``navigation/montecarlo.parquet``) and each threshold given, and counts the accurate
(asteroid, L-point) pairs by the study's criterion (B-plane 3-sigma semi-major axis < ``accurate_km``),
budget-respecting in brackets (over-budget share <= ``max_over_budget_share``) - the counts of the
reproduction row ``nav_tcm1_timing``. The run's own threshold is included, so the first line reproduces that
row from the run's artifact.

    python -m neoflyby.diagnostics.tcm1_threshold --results RUN/results [--thresholds-km 1060 5000] [--runs N]

Units: km (thresholds, B-plane axes), m/s (budget); times TDB inside the stage.
"""

from __future__ import annotations

import argparse
import sys

from ..navigation import stage as ns
from . import nav_inputs


def counts(rows, acc_km: float, share: float) -> tuple[int, int]:
    """(accurate pairs, accurate and budget-respecting pairs) of visible Monte Carlo rows."""
    v = rows[rows["visible"].astype(bool)]
    a = v[v["bplane_sma_3sigma_km"] < acc_km]
    b = a[a["over_budget_share"] <= share]
    return (int(a[["designation", "lpoint"]].drop_duplicates().shape[0]),
            int(b[["designation", "lpoint"]].drop_duplicates().shape[0]))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--results", required=True, help="a finished run's results/ folder")
    ap.add_argument("--thresholds-km", type=float, nargs="+", default=[1060.0])
    ap.add_argument("--runs", type=int, default=None, help="Monte Carlo runs per case (default: the run's)")
    a = ap.parse_args(argv)

    inp = nav_inputs.load(a.results, "tcm1_threshold")
    if inp is None:
        return 2
    p, mc, cases, post, cat, eph = inp
    acc, share = float(p["accurate_km"]), float(p["max_over_budget_share"])
    run_a, run_b = counts(mc[mc["strategy"] == "tcm1_threshold"], acc, share)
    print(f"run's artifact, threshold {p['tcm1_threshold_km']:g} km: {run_a} ({run_b}) accurate pairs")
    runs = int(a.runs or p["runs"])
    for thr in sorted(set([float(p["tcm1_threshold_km"])] + list(a.thresholds_km))):
        q = {**p, "tcm1_threshold_km": thr}
        sc = ns.Scenario(("tcm1_threshold",), runs, q["vlim"], q["dv_budget_ms"], q["seed"])
        rows = ns.montecarlo_rows(cases, post, eph, cat, q, sc)
        n_a, n_b = counts(rows, acc, share)
        vis = rows[rows["visible"].astype(bool)]
        print(f"threshold {thr:g} km: {n_a} ({n_b}) accurate pairs of {vis[['designation', 'lpoint']].drop_duplicates().shape[0]} "
              f"visible; median B-plane 3-sigma {vis['bplane_sma_3sigma_km'].median():.1f} km, median TCM1 "
              f"{vis['tcm1_days_before_median'].median():.2f} d before the flyby", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
