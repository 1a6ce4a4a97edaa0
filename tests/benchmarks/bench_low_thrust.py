"""Benchmark: the low-thrust stage (rule ``low_thrust_batch``) on a sample of a finished run's feasible
impulsive rows, one core.

Takes every ``--stride``-th feasible row of ``results/impulsive/{model}.parquet`` (in the batches' key order),
runs the stage's row function on them as the rule does (same settings, seeds and departure states) and
prints the wall and CPU time of the whole (CPU time is the figure to compare when the machine is shared) and
the wall time of the suboptimal GA and of the collocation. ``--out FILE`` writes the
rows, so two code versions can be compared with ``neoflyby diff``, which ignores the ``*_wall_s`` columns: a
speed-up that changes nothing must give identical rows. A first row is run before the clock starts, so compilation is not timed.

    python tests/benchmarks/bench_low_thrust.py --results results --model ephemeris --stride 10 [--out rows.parquet]
"""

from __future__ import annotations

import os

# one BLAS thread, as in the pipeline's one-thread design jobs (Snakemake sets these to the job's threads):
# a multi-threaded BLAS sums in another order, so the rows would differ from the run's in the last bits, and
# its spinning threads would add CPU time that the rule does not spend
for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")
import argparse
import logging
import time
from pathlib import Path

import yaml


def stage_inputs(results: Path, config: Path, model: str):
    """What the rule ``low_thrust_batch`` reads, from a finished run's ``results/`` folder (paths from the
    ``neoflyby.artifacts`` registry): (validated configuration, the model's feasible impulsive rows in the
    batches' key order, departures, ephemerides)."""
    from neoflyby import artifacts
    from neoflyby.config import validate_config
    from neoflyby.impulsive import stage
    from neoflyby.io import read_parquet

    run = Path(results).resolve().parent

    def table(name):
        return read_parquet(run / artifacts.path(name))

    cfg = validate_config(yaml.safe_load(Path(config).read_text()))
    imp = table(f"impulsive_{model}")
    feas = imp[imp["feasible"]].sort_values(stage.KEY).reset_index(drop=True)
    return cfg, feas, table("departures"), table("ephemerides")


def guess_inputs(feas, key_row, dm, dep_i, groups, p: dict):
    """(impulsive row, low-thrust Problem, GA seeds in days, :class:`~neoflyby.refine.low_thrust.Start`) of the
    stage's guess for the row of ``feas`` (the context of ``refine.stage.feasible_with_context``) whose key is
    ``key_row``'s, as ``low_thrust_stage._one`` builds them; exits naming the key unless exactly one row has it."""
    from neoflyby.refine import low_thrust as lt
    from neoflyby.refine import low_thrust_stage as lts

    same = feas
    for c in ("designation", "ca_tdb_jd", "lpoint", "departure_index"):
        same = same[same[c] == key_row[c]]
    if len(same) != 1:
        raise SystemExit(f"{key_row['designation']} {key_row['lpoint']} dep {int(key_row['departure_index'])}: "
                         f"{len(same)} impulsive rows of the key in the run's table, expected 1")
    r = same.iloc[0]
    pr, ref = lts.build_problem(r, dm, dep_i, groups[(r["designation"], r["ca_tdb_jd"])], p)
    seeds = lt.seeds_from_impulsive(pr, ref["dv1_ms"], ref["dv2_ms"], ref["t_dv2_days"])
    return r, pr, seeds, lt.Start(ref["dirs"], ref["tof0"], ref["t_enc0"])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--results", type=Path, default=Path("results"))
    ap.add_argument("--config", type=Path, default=Path("config/config.yaml"))
    ap.add_argument("--model", choices=("cr3bp", "ephemeris"), default="ephemeris")
    ap.add_argument("--stride", type=int, default=10)
    ap.add_argument("--out", type=Path, default=None)
    a = ap.parse_args()
    logging.getLogger("neoflyby").setLevel(logging.WARNING)

    from neoflyby.io import write_parquet
    from neoflyby.flyby_problem import DesignModel
    from neoflyby.refine import low_thrust_stage as lts

    cfg, feas, dep, eph = stage_inputs(a.results, a.config, a.model)
    part = feas.iloc[:: a.stride].reset_index(drop=True)
    eph = eph[eph["designation"].isin(set(part["designation"]))]
    p = dict(cfg["low_thrust"])
    args = (DesignModel.of(a.model, cfg["cr3bp"]["mu"], cfg["cr3bp"]["length_unit_km"], dict(cfg["ephemeris_model"])),
            dep, eph, p, p["seed"])
    lts.low_thrust_rows(part.iloc[:1], *args)                     # compile
    t0, c0 = time.perf_counter(), time.process_time()
    out = lts.low_thrust_rows(part, *args)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    print(f"{a.model}: {len(part)} of {len(feas)} feasible impulsive rows (stride {a.stride}): {wall:.1f} s wall, "
          f"{cpu:.1f} s CPU; "
          f"GA {out['subopt_wall_s'].sum():.1f} s, collocation {out['solve_all_wall_s'].fillna(0).sum():.1f} s; "
          f"feasible {int(out['feasible'].sum())}, suboptimal guess {int(out['subopt_feasible'].sum())}")
    if a.out:
        write_parquet(out, a.out, {"artifact": f"low_thrust_{a.model}", "stride": a.stride})
        print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
