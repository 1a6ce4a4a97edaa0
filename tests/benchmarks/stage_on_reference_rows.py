"""Today's CR3BP stage on the reference rows an older run lost or missed by more than the tolerance (issue 32
point 1, before/after on one sample).

    python tests/benchmarks/stage_on_reference_rows.py --reference FROZEN_DIR [--inputs tests/benchmarks/reference/inputs]
        [--config config/config.yaml] [--rows lost gap] [--limit N] [--keys KEYS.csv]

FROZEN_DIR is a frozen design reference (``design_reference.py freeze``: ``cr3bp.parquet`` and the grid-start
supplement ``cr3bp_grid.parquet``); ``--inputs`` the reference's inputs bundle, whose
``results/impulsive/cr3bp.parquet`` holds the run the sample was drawn from (the rows judged "before"). The
budget and the TOF limit are the configuration's ``impulsive.dv_max_ms`` / ``tof_max_days``. For every
reference-feasible row the old run lost (``lost``) or has dearer than max(0.5 m/s, 2 %) (``gap``), the
candidate is searched again by ``neoflyby.impulsive.stage.design_cr3bp`` with the configuration's search
settings (GA, one-impulse scan, polish basins, tilted and grid starts; no reach screen) and the bundle's
departure points and asteroid tracks, and its row under the budget (``stage.select_designs``) is printed beside
the reference's and the old run's: dV m/s, TOF days. The last line counts the rows today's stage finds within
the tolerance. This re-runs the stage's own search: it measures the stage against the reference, it is not an
independent check of the reference.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import pandas as pd
import yaml

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import design_quality as dq  # noqa: E402  (the reference's feasible rows and the tolerance, one definition)


def main(argv=None) -> int:
    from neoflyby.config import validate_config
    from neoflyby.impulsive import stage

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--reference", required=True, type=Path, help="a frozen reference directory")
    ap.add_argument("--inputs", type=Path, default=HERE / "reference" / "inputs", help="the reference's inputs bundle")
    ap.add_argument("--config", type=Path, default=HERE.parents[1] / "config" / "config.yaml")
    ap.add_argument("--rows", nargs="*", default=["lost", "gap"], choices=["lost", "gap", "all"],
                    help="which reference-feasible rows to search again; all: every candidate of the sample "
                         "(feasible in the reference or not), judged with design_quality's verdict")
    ap.add_argument("--save", type=Path, default=None, help="write today's rows (every TOF level) to this Parquet")
    ap.add_argument("--limit", type=int, default=0, help="at most this many rows (0: all)")
    ap.add_argument("--keys", type=Path, default=None,
                    help="CSV with designation, lpoint, departure_index: only these of the selected rows")
    a = ap.parse_args(argv)
    cfg = validate_config(yaml.safe_load(a.config.read_text()))
    dv_max, tof_max = float(cfg["impulsive"]["dv_max_ms"]), float(cfg["impulsive"]["tof_max_days"])
    print(dq.reference_identity(a.reference))        # the reference's files checked against its MANIFEST.json
    ref = pd.concat([dq.read_table(a.reference / f, f) for f in ("cr3bp.parquet", "cr3bp_grid.parquet")
                     if (a.reference / f).exists()], ignore_index=True)
    best = dq.reference_best(ref, dv_max, tof_max)
    old = dq.read_table(a.inputs / "results" / "impulsive" / "cr3bp.parquet", "the old run's CR3BP rows")
    old_f = dq.run_feasible(old, ref[dq.KEY].drop_duplicates(), dv_max, tof_max)
    m = best.merge(old_f[dq.KEY + ["dv_total_ms", "tof_days"]], on=dq.KEY, how="left", suffixes=("_ref", "_old"))
    lost = m["dv_total_ms_old"].isna()
    gap = ~lost & (m["dv_total_ms_old"] > m["dv_total_ms_ref"] + dq.tolerance_ms(m["dv_total_ms_ref"]))
    if "all" in a.rows:
        todo = ref[dq.KEY].drop_duplicates().merge(m, on=dq.KEY, how="left").sort_values(dq.KEY).reset_index(drop=True)
    else:
        todo = m[(lost & ("lost" in a.rows)) | (gap & ("gap" in a.rows))].sort_values(dq.KEY).reset_index(drop=True)
    if a.keys is not None:
        keys = pd.read_csv(a.keys, dtype={"departure_index": int})[["designation", "lpoint", "departure_index"]]
        todo = todo.merge(keys, on=["designation", "lpoint", "departure_index"], how="inner")
    if a.limit:
        todo = todo.iloc[:a.limit]
    try:
        dep, eph = dq.bundle_inputs(a.inputs)
    except dq.InputError as e:
        print(f"stage_on_reference_rows.py: {e}", file=sys.stderr)
        return 2
    print(f"{len(best)} reference-feasible rows under {dv_max:g} m/s and {tof_max:g} d; the old run lost "
          f"{int(lost.sum())} and has {int(gap.sum())} beyond the tolerance; searching {len(todo)} again", flush=True)
    cands = todo[dq.KEY]
    rows, cpu = dq.search_again(cands, dep, eph, cfg)
    print(f"the stage's search: {cpu:.0f} s of CPU for {len(cands)} candidates ({cpu / max(1, len(cands)):.2f} s each)")
    if a.save is not None:
        rows.to_parquet(a.save)
    now = stage.select_designs(rows, dv_max, tof_max)
    if "all" in a.rows:
        # judged on the searched candidates only (all of the sample unless --keys or --limit narrowed it)
        j = dq.judge(best.merge(cands, on=dq.KEY, how="inner"), dq.run_feasible(now, cands, dv_max, tof_max))
        dq.print_brief(j, "whole sample" if len(cands) == len(ref[dq.KEY].drop_duplicates()) else "searched candidates")
        return 0
    now = now[now["feasible"].astype(bool)][dq.KEY + ["dv_total_ms", "tof_days"]]
    out = todo.merge(now.rename(columns={"dv_total_ms": "dv_now", "tof_days": "tof_now"}), on=dq.KEY, how="left")
    tol = dq.tolerance_ms(out["dv_total_ms_ref"])
    out["within_now"] = out["dv_now"] <= out["dv_total_ms_ref"] + tol
    fmt = lambda x: "   -   " if pd.isna(x) else f"{x:7.2f}"     # noqa: E731
    print(f"{'asteroid':28s} {'L':2s} {'dep':3s} {'ref dV':>7s} {'ref TOF':>7s} {'old dV':>7s} {'now dV':>7s} "
          f"{'now TOF':>7s}  within")
    for _, r in out.iterrows():
        print(f"{r['designation']:28s} {r['lpoint']:2s} {int(r['departure_index']):3d} {fmt(r['dv_total_ms_ref'])} "
              f"{fmt(r['tof_days_ref'])} {fmt(r['dv_total_ms_old'])} {fmt(r['dv_now'])} {fmt(r['tof_now'])}  "
              f"{'yes' if r['within_now'] else 'no'}")
    searched = set(map(tuple, out[dq.PAIR].to_numpy()))
    pairs_ref = set(map(tuple, best[dq.PAIR].drop_duplicates().to_numpy()))
    lost_old = (pairs_ref - set(map(tuple, old_f[dq.PAIR].drop_duplicates().to_numpy()))) & searched
    still = lost_old - set(map(tuple, out.loc[out["dv_now"].notna(), dq.PAIR].to_numpy()))
    print(f"today's stage: {int(out['within_now'].sum())} of {len(out)} rows within max(0.5 m/s, 2 %) of the "
          f"reference, {int(out['dv_now'].notna().sum())} feasible; of the {len(lost_old)} (asteroid, L-point) pairs "
          f"the old run lost among the searched rows, {len(still)} still lost {sorted(still)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
