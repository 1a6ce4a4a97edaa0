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
from pathlib import Path

import numpy as np
import pandas as pd

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import design_quality as dq  # noqa: E402  (the run's search inputs, named when missing; the stage rerun)

def main(argv=None) -> int:
    from neoflyby.impulsive import stage

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run", type=Path)
    ap.add_argument("--n-feasible", type=int, default=4)
    ap.add_argument("--n-empty", type=int, default=4)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--config", type=Path, default=None, help="default: the run's config/config.yaml")
    a = ap.parse_args(argv)
    try:
        cfg = dq.run_config(a.run, a.config)
        rows, dep, eph = dq.run_search_inputs(a.run)
    except dq.InputError as e:
        print(f"cr3bp_ab.py: {e}", file=sys.stderr)
        return 2
    ceil = rows[np.isclose(rows["tof_level_days"].astype(float), rows["tof_level_days"].astype(float).max())]
    rng = np.random.default_rng(a.seed)
    ok = ceil[ceil["feasible"].astype(bool)]
    empty = ceil[ceil["reason"].astype(str) == stage.NOT_CONVERGED]
    pick = pd.concat([x.iloc[np.sort(rng.choice(len(x), size=min(n, len(x)), replace=False))]
                      for x, n in ((ok, a.n_feasible), (empty, a.n_empty))])[dq.KEY].reset_index(drop=True)
    out, cpu = dq.search_again(pick, dep, eph, cfg)
    out = out[np.isclose(out["tof_level_days"].astype(float), out["tof_level_days"].astype(float).max())]
    print(f"CR3BP search: {cpu:.1f} s of CPU for {len(pick)} candidates")
    for _, r in out.iterrows():
        dv = f"{r['dv_total_ms']:.3f}" if bool(r["feasible"]) else "-"
        print(f"  {r['designation']:28s} {r['lpoint']} {int(r['departure_index']):2d}  {dv}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
