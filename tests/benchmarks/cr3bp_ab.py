"""The CR3BP search on a fixed handful of a finished run's candidates, for an A/B timing of two checkouts
(issue 32 point 4): each checkout runs this file with its own code, in turn, under a whole-process timer.

    python tests/benchmarks/cr3bp_ab.py RUN_DIR [--config CONFIG] [--n-feasible 4] [--n-empty 4] [--seed 1]

RUN_DIR is a finished run (its ``results/impulsive/cr3bp_search.parquet``, departures and ephemerides). The
impulsive settings come from ``--config`` (default: RUN_DIR's ``config/config.yaml``). Two modes: the same
``--config`` for both checkouts times a code change at fixed settings; each checkout's own
``CHECKOUT/config/config.yaml`` times the change as a user gets it, settings included (how 5fe0601 was timed
against 465d588, whose ``impulsive.grid_best`` differs). The candidates: ``--n-feasible`` seeded picks of the ones feasible at the
ceiling and ``--n-empty`` of the ones searched without a result (``stage.NOT_CONVERGED``) - the second kind
pays for the mid-course starts of ``search.grid_midcourse``. Prints the CPU seconds of the search itself
(without the imports and the kernels' loading, which a whole-process timer includes) and, per
candidate, the ceiling's dV (m/s; "-" none) so that the two checkouts' answers can be compared too. The
machine's speed drifts: compare the two checkouts pair by pair (A B A B ...), not against an old figure.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import design_quality as dq  # noqa: E402  (read_table: a missing or unreadable file named, not a traceback)

KEY = ["designation", "ca_tdb_jd", "lpoint", "departure_index"]


def main(argv=None) -> int:
    from neoflyby.config import validate_config
    from neoflyby.impulsive import stage
    from neoflyby.ingest.rulectx import window_tdb_jd

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run", type=Path)
    ap.add_argument("--n-feasible", type=int, default=4)
    ap.add_argument("--n-empty", type=int, default=4)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--config", type=Path, default=None, help="default: the run's config/config.yaml")
    a = ap.parse_args(argv)
    cfg_path = a.config or a.run / "config" / "config.yaml"
    if not cfg_path.is_file():
        print(f"cr3bp_ab.py: {cfg_path} is missing (give --config or a run directory with config/)", file=sys.stderr)
        return 2
    cfg = validate_config(yaml.safe_load(cfg_path.read_text()))
    p = {k: v for k, v in cfg["impulsive"].items() if k not in ("dv_max_ms", "tof_max_days")}
    try:
        rows = dq.read_table(a.run / "results" / "impulsive" / "cr3bp_search.parquet", "the run's CR3BP search rows")
        dep = dq.read_table(a.run / "results" / "cr3bp" / "departures.parquet", "halo departure points")
        eph = dq.read_table(a.run / "results" / "ingest" / "ephemerides.parquet", "asteroid ephemerides")
    except dq.InputError as e:
        print(f"cr3bp_ab.py: {e}", file=sys.stderr)
        return 2
    ceil = rows[np.isclose(rows["tof_level_days"].astype(float), rows["tof_level_days"].astype(float).max())]
    rng = np.random.default_rng(a.seed)
    ok = ceil[ceil["feasible"].astype(bool)]
    empty = ceil[ceil["reason"].astype(str) == stage.NOT_CONVERGED]
    pick = pd.concat([x.iloc[np.sort(rng.choice(len(x), size=min(n, len(x)), replace=False))]
                      for x, n in ((ok, a.n_feasible), (empty, a.n_empty))])[KEY].reset_index(drop=True)
    eph = eph[eph["designation"].isin(set(pick["designation"]))]
    t = time.process_time()
    out = stage.design_cr3bp(pick, dep, eph, p, cfg["cr3bp"]["mu"], cfg["cr3bp"]["length_unit_km"],
                             window_tdb_jd(cfg["window"]["start_utc"], cfg["window"]["end_utc"]))
    cpu = time.process_time() - t
    out = out[np.isclose(out["tof_level_days"].astype(float), out["tof_level_days"].astype(float).max())]
    print(f"CR3BP search: {cpu:.1f} s of CPU for {len(pick)} candidates")
    for _, r in out.iterrows():
        dv = f"{r['dv_total_ms']:.3f}" if bool(r["feasible"]) else "-"
        print(f"  {r['designation']:28s} {r['lpoint']} {int(r['departure_index']):2d}  {dv}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
