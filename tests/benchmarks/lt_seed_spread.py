"""How much the low-thrust stage's rows move with the GA's seed alone: the noise floor of a row comparison.

The suboptimal guess (01 section 5) is a small GA (``low_thrust.ga_pop`` x ``ga_gen``) whose path is
chaotic: a row near the propellant limit (a guess within a few tenths of m/s of ``dv_budget_ms``) or with
several guess families is found by some seeds and not by others, at dV that differ by several m/s. Before a
change to the stage is judged by the rows it gains, loses or moves against a previous run, this script says
how much the *same* code moves them when only ``low_thrust.seed`` changes (by +0, +1, ... ``--seeds``).

    python tests/benchmarks/lt_seed_spread.py --results RESULTS --model cr3bp --seeds 6 \\
        --row "2019 CC5:L1:3" --row "(349068) 2006 YT13:L1:1"

Run it for each code version to compare: for an older commit, a ``git worktree`` of it with
``PYTHONPATH=WORKTREE/workflow`` and that version's configuration, ``--config WORKTREE/config/config.yaml`` (an
older schema refuses keys it does not know); the default is ``config/config.yaml``.
Prints per row the validated dV (m/s) of each seed, ``-`` where the row is infeasible, and how many seeds
find it. Rows: ``designation:lpoint:departure_index`` of a feasible impulsive row of RESULTS.
"""

from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):   # one BLAS thread, as the rule
    os.environ.setdefault(_v, "1")
import argparse
import logging
from pathlib import Path


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--results", type=Path, default=Path("results"))
    ap.add_argument("--config", type=Path, default=Path("config/config.yaml"))
    ap.add_argument("--model", choices=("cr3bp", "ephemeris"), default="cr3bp")
    ap.add_argument("--seeds", type=int, default=6, help="seed offsets 0 .. N-1 added to low_thrust.seed")
    ap.add_argument("--row", action="append", required=True, help="designation:lpoint:departure_index")
    a = ap.parse_args()
    logging.getLogger("neoflyby").setLevel(logging.WARNING)

    from bench_low_thrust import stage_inputs
    from neoflyby.flyby_problem import DesignModel
    from neoflyby.refine import low_thrust_stage as lts

    cfg, imp, dep, eph = stage_inputs(a.results, a.config, a.model)
    print(f"{a.model}, {lts.__file__}: validated dV (m/s) for low_thrust.seed + 0 .. {a.seeds - 1}")
    for spec in a.row:
        try:
            des, lp, di = spec.rsplit(":", 2)
            di = int(di)
        except ValueError:
            raise SystemExit(f"--row {spec!r}: expected designation:lpoint:departure_index")
        r = imp[(imp["designation"] == des) & (imp["lpoint"] == lp) & (imp["departure_index"] == di)]
        if len(r) != 1:
            raise SystemExit(f"--row {spec!r}: {len(r)} feasible rows of that key in {a.results}")
        got = []
        for k in range(a.seeds):
            p = {**cfg["low_thrust"]}
            p["seed"] = p["seed"] + k
            dm = DesignModel.of(a.model, cfg["cr3bp"]["mu"], cfg["cr3bp"]["length_unit_km"], dict(cfg["ephemeris_model"]))
            o = lts.low_thrust_rows(r, dm, dep, eph[eph["designation"] == des], p, p["seed"])
            got.append(float(o["dv_total_ms"].iloc[0]) if bool(o["feasible"].iloc[0]) else None)
        n = sum(g is not None for g in got)
        print(f"  {des} {lp} {di}: " + " ".join("-" if g is None else f"{g:.2f}" for g in got)
              + f"   ({n} of {a.seeds} seeds feasible)", flush=True)


if __name__ == "__main__":
    main()
