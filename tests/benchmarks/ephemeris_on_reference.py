"""Today's ephemeris-model impulsive stage on the design reference's own problems (issue 32 point 1, the
ephemeris-model row of its table; study 01 section 4.1).

    python tests/benchmarks/ephemeris_on_reference.py --reference FROZEN_DIR [--inputs tests/benchmarks/reference/inputs]
        [--config config/config.yaml] [--limit N] [--keys KEYS.csv] [--save ROWS.parquet]

FROZEN_DIR is a (possibly provisional) freeze of the design reference (``design_reference.py freeze``):
``cr3bp.parquet`` (+ ``cr3bp_grid.parquet``) and ``ephemeris.parquet``. The problems judged are those
``design_quality.py`` judges an ephemeris stage on: per candidate, the departure epoch of the reference's
cheapest CR3BP design under the budget (``impulsive.dv_max_ms`` / ``tof_max_days`` of the configuration),
where the reference's ephemeris part has solved it. Each is designed by
``neoflyby.impulsive.stage.design_ephemeris`` with the configuration's ``impulsive`` and ``ephemeris_model``
settings, started from that reference CR3BP design (its impulses, t_dv2, TOF and departure epoch, as the
stage starts from its own CR3BP row) with the TOF bounded by the ceiling (``search_tof_ceiling_days``: the
reference searched to 150 d), and its row under the budget is judged against the reference's with
``design_quality.judge``: recall, pairs lost, the dV gap and the verdict, then every row lost or beyond the
tolerance. This re-runs the stage's own search on the reference's inputs; it measures the stage against the
reference and is not an independent check of the reference. Units: m/s, days, TDB Julian dates.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import pandas as pd
import yaml

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import design_quality as dq  # noqa: E402  (the reference's feasible rows, the tolerance and the verdict)

CR3BP_COLS = ["dv_total_ms", "dv1_ms", "dv2_ms", "n_impulses", "t_dv2_days", "tof_days", "departure_tdb_jd",
              "encounter_tdb_jd"] + [f"dv{k}_{ax}_{c}_ms" for ax in ("syn", "in") for k in (1, 2) for c in "xyz"]


def judged_problems(ref_cr: pd.DataFrame, ref_eph: pd.DataFrame, dv_max: float, tof_max: float) -> pd.DataFrame:
    """The reference CR3BP designs whose departure epochs define the judged ephemeris problems: per candidate the
    cheapest CR3BP design under the budget (m/s, days), where the ephemeris reference has that problem (its
    ``cr3bp_departure_tdb_jd`` within ``design_quality.EPOCH_TOL_DAYS``)."""
    best = dq.reference_best(ref_cr, dv_max, tof_max)
    probs = ref_eph[dq.KEY + ["cr3bp_departure_tdb_jd"]].drop_duplicates()
    m = best.merge(probs, on=dq.KEY, how="inner")
    m = m[(m["cr3bp_departure_tdb_jd"] - m["departure_tdb_jd"]).abs() <= dq.EPOCH_TOL_DAYS]
    return m.drop(columns="cr3bp_departure_tdb_jd").drop_duplicates(dq.KEY).reset_index(drop=True)


def main(argv=None) -> int:
    from neoflyby.config import validate_config
    from neoflyby.impulsive import stage

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--reference", required=True, type=Path, help="a frozen reference directory")
    ap.add_argument("--inputs", type=Path, default=HERE / "reference" / "inputs", help="the reference's inputs bundle")
    ap.add_argument("--config", type=Path, default=HERE.parents[1] / "config" / "config.yaml")
    ap.add_argument("--limit", type=int, default=0, help="at most this many problems (0: all)")
    ap.add_argument("--save", type=Path, default=None, help="write today's ephemeris rows to this Parquet")
    ap.add_argument("--keys", type=Path, default=None,
                    help="CSV with designation, lpoint, departure_index: only these of the judged problems")
    a = ap.parse_args(argv)
    cfg = validate_config(yaml.safe_load(a.config.read_text()))
    p, pe = cfg["impulsive"], cfg["ephemeris_model"]
    dv_max, tof_max = float(p["dv_max_ms"]), float(p["tof_max_days"])
    print(dq.reference_identity(a.reference))        # the reference's files checked against its MANIFEST.json
    ref_cr = pd.concat([dq.read_table(a.reference / f, f) for f in ("cr3bp.parquet", "cr3bp_grid.parquet")
                        if (a.reference / f).exists()], ignore_index=True)
    ref_eph = dq.read_table(a.reference / "ephemeris.parquet", "ephemeris-model reference")
    best, unjudged = dq.reference_best_ephemeris(ref_eph, ref_cr, dv_max, tof_max)
    todo = judged_problems(ref_cr, ref_eph, dv_max, tof_max).sort_values(dq.KEY).reset_index(drop=True)
    if a.keys is not None:
        keys = pd.read_csv(a.keys, dtype={"departure_index": int})[["designation", "lpoint", "departure_index"]]
        todo = todo.merge(keys, on=["designation", "lpoint", "departure_index"], how="inner")
    if a.limit:
        todo = todo.iloc[:a.limit]
    if a.keys is not None or a.limit:
        best = best.merge(todo[dq.KEY], on=dq.KEY, how="inner")
    try:
        dep, eph = dq.bundle_inputs(a.inputs)
    except dq.InputError as e:
        print(f"ephemeris_on_reference.py: {e}", file=sys.stderr)
        return 2
    eph = eph[eph["designation"].isin(set(todo["designation"]))]
    cr = todo[dq.KEY + CR3BP_COLS].assign(feasible=True, tof_level_days=float(p["search_tof_ceiling_days"]))
    n_built = len(ref_eph[dq.KEY + ["cr3bp_departure_tdb_jd"]].drop_duplicates())
    print(f"{len(todo)} ephemeris-model problems judged at {dv_max:g} m/s and {tof_max:g} d, of the {n_built} the "
          f"reference holds ({len(best)} reference-feasible rows; {len(unjudged)} candidates whose CR3BP best it "
          f"did not solve)", flush=True)
    t_cpu = time.process_time()
    rows = stage.design_ephemeris(cr, dep, eph, p, pe)
    cpu = time.process_time() - t_cpu
    print(f"the stage's search: {cpu:.0f} s of CPU for {len(cr)} problems ({cpu / max(1, len(cr)):.2f} s each)")
    if a.save is not None:
        rows.to_parquet(a.save)
    dq.print_brief(dq.judge(best, dq.run_feasible(rows, todo[dq.KEY], dv_max, tof_max)), "verdict",
                   list_cheaper=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
