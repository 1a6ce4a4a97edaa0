"""The CR3BP search's mid-course polish starts above the ceiling, measured on a finished run (issue 33).

``search.grid_midcourse`` re-targets the closest grid trajectories with a second impulse where nothing else
converged; a re-targeting dearer than the ceiling but within ``search.MIDCOURSE_START_FACTOR`` times it
starts an SLSQP polish. This script picks the candidates of the run's ``impulsive/cr3bp_search`` whose
reason was "no converged trajectory below the search ceiling" (a seeded sample of ``--sample`` of them, plus
the ``--rows`` named), designs them again with today's stage at each factor of ``--factors`` (1 = the starts
dropped above the ceiling, the behaviour before), and prints per factor the CPU, the candidates feasible at
the ceiling and their dV. It runs the stage's own code: a consistency check of the choice and its cost, not
an independent one (that is ``neoflyby.diagnostics.independent_two_impulse``).

    python tests/benchmarks/midcourse_starts.py RUN_DIR [--sample 16] [--seed 7] [--factors 1 2 3]
        [--rows "2011 LJ19:L2:4"]

Units: m/s, days, CPU seconds. RUN_DIR holds ``results/`` and ``config/config.yaml`` of the finished run.
"""

from __future__ import annotations

import neoflyby  # noqa: F401  first: it pins the CPU kernels before numpy loads (neoflyby._cpu_kernels)
import argparse
import time
from pathlib import Path

import pandas as pd

KEY = ["designation", "ca_tdb_jd", "lpoint", "departure_index"]
REASON = "no converged trajectory below the search ceiling"


def main(argv=None) -> int:
    from neoflyby.config import load_config
    from neoflyby.impulsive import search, stage
    from neoflyby.ingest.rulectx import window_tdb_jd

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run", type=Path)
    ap.add_argument("--sample", type=int, default=16)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--factors", type=float, nargs="+", default=[1.0, 3.0])
    ap.add_argument("--rows", nargs="*", default=[], help='"designation:Lpoint:departure_index"')
    a = ap.parse_args(argv)
    R = a.run / "results"
    cfg = load_config(a.run / "config" / "config.yaml")
    p = dict(cfg["impulsive"])
    W = window_tdb_jd(cfg["window"]["start_utc"], cfg["window"]["end_utc"])
    rows = pd.read_parquet(R / "impulsive" / "cr3bp_search.parquet")
    ceil = rows[rows["tof_level_days"] == rows["tof_level_days"].max()]
    none = ceil[ceil["reason"] == REASON]
    pick = none.sample(min(a.sample, len(none)), random_state=a.seed)[KEY] if a.sample else none[KEY].iloc[:0]
    named = []
    for r in a.rows:
        d, lp, i = r.rsplit(":", 2)
        m = ceil[(ceil["designation"] == d) & (ceil["lpoint"] == lp) & (ceil["departure_index"] == int(i))]
        if m.empty:
            raise SystemExit(f"midcourse_starts: --rows {r!r}: no such candidate in {R / 'impulsive'}")
        named.append(m[KEY])
    cands = pd.concat([pick] + named).drop_duplicates(KEY).reset_index(drop=True)
    print(f"{len(none)} of {len(ceil)} candidates of {a.run} had {REASON!r}; designing {len(cands)} again")
    dep = pd.read_parquet(R / "cr3bp" / "departures.parquet")
    eph = pd.read_parquet(R / "ingest" / "ephemerides.parquet")
    eph = eph[eph["designation"].isin(set(cands["designation"]))]
    for f in a.factors:
        search.MIDCOURSE_START_FACTOR = float(f)
        t = time.process_time()
        out = stage.design_cr3bp(cands, dep, eph, p, cfg["cr3bp"]["mu"], cfg["cr3bp"]["length_unit_km"], W)
        cpu = time.process_time() - t
        top = out[out["tof_level_days"] == out["tof_level_days"].max()]
        ok = top[top["feasible"].astype(bool)]
        print(f"\nfactor {f:g}: {cpu:.1f} s CPU ({cpu / len(cands):.2f} s per candidate), "
              f"{len(ok)} of {len(cands)} feasible at the ceiling")
        if len(ok):
            print(ok[["designation", "lpoint", "departure_index", "dv_total_ms", "dv1_ms", "dv2_ms", "tof_days",
                      "source"]].round(3).to_string(index=False))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
