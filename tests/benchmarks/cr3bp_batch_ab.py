"""One batch of the CR3BP search (rule ``impulsive_cr3bp_batch``) rerun on a finished run's inputs, for an A/B timing
of two checkouts on exactly what a batch job computes (issue 32 point 4): the batch's candidates
(``stage.cr3bp_batch``: every n-th in key order, the reach screen's verdicts of the run), their departure points
and asteroid tracks, the run's ``impulsive`` settings, no row memo. Prints the CPU and wall seconds of
``stage.design_cr3bp`` (the kernels loaded by a first candidate before the clock starts, its grid flights
dropped again) and the candidates feasible at the ceiling's TOF level; with ``--out`` it writes the rows (one
per candidate and TOF level) so that two checkouts can be compared row by row with ``row_diff.py OLD NEW``
(every column but the wall timers; the key includes ``tof_level_days``).

    PYTHONPATH=CHECKOUT/workflow python tests/benchmarks/cr3bp_batch_ab.py RUN_DIR --batch 7 [--out rows.parquet]

Run each checkout in turn, or both at once on the two cores with nothing else running (each is one process).
Units: seconds.
"""
from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")
import argparse
import logging
import sys
import time
from pathlib import Path

import yaml


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run", type=Path, help="a finished run (results/, config/config.yaml)")
    ap.add_argument("--batch", type=int, default=0)
    ap.add_argument("--config", type=Path, default=None, help="default: the run's config/config.yaml")
    ap.add_argument("--out", type=Path, default=None)
    a = ap.parse_args(argv)
    import neoflyby
    from neoflyby import artifacts
    from neoflyby.config import validate_config
    from neoflyby.design_rows import ephemeris_blocks
    from neoflyby.impulsive import stage
    from neoflyby.ingest.rulectx import window_tdb_jd
    from neoflyby.io import read_parquet, write_parquet

    logging.getLogger("neoflyby").setLevel(logging.WARNING)
    cfg = validate_config(yaml.safe_load((a.config or a.run / "config" / "config.yaml").read_text()))
    p = cfg["impulsive"]

    def table(name):
        return read_parquet(a.run / artifacts.path(name))

    part = stage.cr3bp_batch(table("candidates"), table("impulsive_reach"), int(p["n_batches"]), a.batch)
    dep = table("departures")
    eph = ephemeris_blocks(table("ephemerides"), part)
    mu, L = cfg["cr3bp"]["mu"], cfg["cr3bp"]["length_unit_km"]
    w = window_tdb_jd(cfg["window"]["start_utc"], cfg["window"]["end_utc"])
    searched = part[~part["screened"]]
    stage.design_cr3bp(searched.iloc[:1], dep, eph, dict(p), mu, L, w)      # load the kernels
    from neoflyby.impulsive import search
    getattr(search, "_GRID_FLIGHTS", {}).clear()                            # the first candidate's flights too
    t0, c0 = time.perf_counter(), time.process_time()
    out = stage.design_cr3bp(part, dep, eph, dict(p), mu, L, w)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    print(f"{neoflyby.__file__}: batch {a.batch}/{p['n_batches']}: {len(part)} candidates ({len(searched)} searched): "
          f"{cpu:.1f} s CPU, {wall:.1f} s wall; {len(out)} rows (candidates x TOF levels), "
          f"{int(out.loc[out['tof_level_days'] == out['tof_level_days'].max(), 'feasible'].sum())} candidates "
          f"feasible at the ceiling's level")
    if a.out:
        write_parquet(out, a.out, {"artifact": "impulsive_cr3bp_search", "batch": a.batch})
        print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
