"""Evidence on an early exit of the low-thrust guess's linear-direction GA (01 section 5; issue 32 point 4).

The suboptimal guess runs a fixed-direction GA and, where it finds nothing, a linear-direction GA of the same
budget (``low_thrust.suboptimal``). An exit after generation k (``ga_search(exit_gen=k)``) stops a GA that has
no individual converged within the propellant by then, and leaves a GA that has one untouched (same
evaluations, same best). So its effect on a finished run's rows follows from the rows alone, without a rerun:
a row whose guess came from the linear GA with its first feasible individual after generation k
(``subopt_first_gen_linear`` > k) loses its design; every other row keeps its verdict and design (a row
without a guess changes only its GA evaluations and guess wall time).

Part 1 (no rerun) prints per model: the linear GAs the run ran and found a guess in, the generation of their
first feasible individual, and per k the run's feasible rows lost, those of them feasible in the design
reference within the budget, and the design-quality verdict of the run's rows with those rows removed (``design_quality.judge``
against the frozen reference, the run's budget and TOF limit).

Part 2 (``--measure N``, a rerun): the linear GA of N rows per model whose guess the run did not find (every
``len // N``-th of them in key order) is run again with the stage's settings, seeds and inputs
(``low_thrust.ga_search``, ``linear=True``, seed + 1 as ``suboptimal`` does); it must again find nothing (it
is the run's GA). Its trace holds the CPU seconds spent by the end of each generation, so the share an exit
after k would save is measured per row; with the linear GA's CPU over the row's guess wall time
(``subopt_wall_s``) on the same rows, it gives an estimate of the CPU the exit saves on the whole run.

    python tests/benchmarks/lt_linear_exit.py RUN_DIR --reference tests/benchmarks/reference
        [--model cr3bp ephemeris] [--exit 2 3 4 6 8 12] [--measure 6]

This reruns the stage's own GA: a consistency check, not an independent one. Units: CPU and wall seconds,
m/s, generations (1-based, the initial population is generation 1).
"""

from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")
import neoflyby  # noqa: E402,F401  first: it pins the CPU kernels before numpy loads (neoflyby._cpu_kernels)
import argparse  # noqa: E402
import logging  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
import design_quality as dq  # noqa: E402
from bench_low_thrust import guess_inputs, stage_inputs  # noqa: E402

KEY = ["designation", "ca_tdb_jd", "lpoint", "departure_index"]


def _name(r) -> str:
    return f"{r['designation']} {r['lpoint']} {int(r['departure_index'])}"


def rows_lost(rows: pd.DataFrame, k: int) -> pd.DataFrame:
    """The feasible rows whose guess an exit of the linear GA after generation ``k`` would remove."""
    lin = rows[rows["subopt_variant"].eq("linear") & rows["feasible"].astype(bool)]
    return lin[lin["subopt_first_gen_linear"].astype(int) > k]


def without(rows: pd.DataFrame, lost: pd.DataFrame) -> pd.DataFrame:
    """A copy of ``rows`` with the ``lost`` rows infeasible."""
    out = rows.copy()
    gone = out[KEY].merge(lost[KEY].assign(_lost=True), on=KEY, how="left")["_lost"].fillna(False).to_numpy(bool)
    out.loc[gone, "feasible"] = False
    return out


def part1(run: Path, reference: Path, model: str, exits) -> pd.DataFrame:
    from neoflyby.refine import low_thrust_stage as lts

    rows = pd.read_parquet(run / "results" / "refine" / f"low_thrust_{model}.parquet")
    cfg = dq.run_config(run)
    p = cfg["low_thrust"]
    budget = (float(p["dv_budget_ms"]), float(p["tof_max_days"]))
    ref = dq.read_table(reference / f"low_thrust_{model}.parquet", f"low-thrust {model} reference")
    sample = ref[KEY].drop_duplicates()
    best = dq.reference_best(ref, *budget)
    ran = rows["subopt_variant"].isin(["", "linear"]) & rows["subopt_evaluations"].notna()
    found = rows[rows["subopt_variant"].eq("linear")]
    print(f"\n{model}: {len(rows)} rows; the linear GA ran on {int(ran.sum())} (the fixed GA found nothing), found "
          f"a guess on {len(found)}, of which {int(found['feasible'].astype(bool).sum())} are feasible rows")
    g = found["subopt_first_gen_linear"].astype(int)
    print("  first feasible generation of the linear successes: " +
          ", ".join(f"{_name(r)} g{int(r['subopt_first_gen_linear'])} ({r['dv_total_ms']:.2f} m/s)"
                    if np.isfinite(r.get("dv_total_ms", np.nan)) else f"{_name(r)} g{int(r['subopt_first_gen_linear'])}"
                    for _, r in found.sort_values("subopt_first_gen_linear").iterrows()))
    if len(g):
        print(f"  (largest {g.max()}, of {lts.ga_generations(p, model)} generations)")
    j0 = dq.judge(best, dq.run_feasible(rows, sample, *budget))
    print(f"  {'exit':>5} {'lost':>5} {'in ref':>6} {'recall':>9} {'pairs':>5} {'median':>8} {'p95':>8} {'within':>8}"
          f"  verdict")
    print(f"  {'none':>5} {0:5d} {0:6d} {j0['n_both']:>4}/{j0['n_ref']:<4} {len(j0['lost_pairs']):5d} "
          f"{j0['gap_median']:+8.3f} {j0['gap_p95']:+8.3f} {100 * j0['within_share']:7.1f}%  {dq.verdict(j0)[0]}")
    for k in exits:
        lost = rows_lost(rows, k)
        in_ref = lost.merge(best[KEY], on=KEY, how="inner")
        j = dq.judge(best, dq.run_feasible(without(rows, lost), sample, *budget))
        print(f"  {k:5d} {len(lost):5d} {len(in_ref):6d} {j['n_both']:>4}/{j['n_ref']:<4} {len(j['lost_pairs']):5d} "
              f"{j['gap_median']:+8.3f} {j['gap_p95']:+8.3f} {100 * j['within_share']:7.1f}%  {dq.verdict(j)[0]}"
              + (f"  lost: {', '.join(_name(r) for _, r in lost.iterrows())}" if len(lost) else ""))
    return rows


def part2(run: Path, model: str, rows: pd.DataFrame, n: int, exits) -> None:
    from neoflyby.flyby_problem import DesignModel
    from neoflyby.refine import low_thrust as lt
    from neoflyby.refine import low_thrust_stage as lts
    from neoflyby.refine.stage import feasible_with_context
    from neoflyby.seeds import row_seed

    cfg, feas, dep, eph = stage_inputs(run / "results", run / "config" / "config.yaml", model)
    p = dict(cfg["low_thrust"])
    gens = lts.ga_generations(p, model)
    nothing = rows[rows["subopt_variant"].eq("") & rows["subopt_evaluations"].notna()].sort_values(KEY)
    if nothing.empty or n <= 0:
        return
    sel = nothing.iloc[:: max(1, len(nothing) // n)].head(n)
    dm = DesignModel.of(model, cfg["cr3bp"]["mu"], cfg["cr3bp"]["length_unit_km"], dict(cfg["ephemeris_model"]))
    feas, groups, depi = feasible_with_context(feas, eph, dep)
    shares, ratios = {k: [] for k in exits}, []
    print(f"  rerun of the linear GA on {len(sel)} of the {len(nothing)} rows without a guess:")
    for _, k in sel.iterrows():
        r, pr, seeds, start = guess_inputs(feas, k, dm, depi, groups, p)
        best, _, _, trace = lt.ga_search(pr, start, seeds, p["ga_pop"], gens, row_seed(p["seed"], r) + 1, linear=True)
        if best is not None:
            raise SystemExit(f"{_name(k)}: the rerun linear GA found a guess, the run's did not: not the run's GA")
        cpu = np.asarray(trace["cpu_s"], float)
        ratios.append(cpu[-1] / float(k["subopt_wall_s"]))
        for e in exits:
            shares[e].append(1.0 - cpu[min(e, len(cpu)) - 1] / cpu[-1])
        print(f"    {_name(k)}: linear GA {cpu[-1]:.1f} s CPU, the row's guess {float(k['subopt_wall_s']):.1f} s wall; "
              "saved by an exit after " + ", ".join(f"g{e} {100 * shares[e][-1]:.0f} %" for e in exits), flush=True)
    total = float(nothing["subopt_wall_s"].sum())
    ratio = float(np.median(ratios))
    print(f"  the run's guess wall time on its {len(nothing)} rows without a guess: {total:.0f} s; linear GA share "
          f"there (median of the sample) {ratio:.2f}")
    for e in exits:
        print(f"    exit after g{e}: saves a median {100 * np.median(shares[e]):.0f} % of the linear GA, about "
              f"{total * ratio * np.median(shares[e]):.0f} s on the run")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run", type=Path, help="a finished run (results/, config/config.yaml)")
    ap.add_argument("--reference", type=Path, required=True, help="the frozen design reference")
    ap.add_argument("--model", nargs="+", choices=("cr3bp", "ephemeris"), default=["cr3bp", "ephemeris"])
    ap.add_argument("--exit", type=int, nargs="+", default=[2, 3, 4, 6, 8, 12], help="generations k to judge")
    ap.add_argument("--measure", type=int, default=0, help="rows per model whose linear GA is rerun and timed")
    a = ap.parse_args(argv)
    logging.getLogger("neoflyby").setLevel(logging.WARNING)
    print(dq.reference_identity(a.reference))
    for model in a.model:
        rows = part1(a.run, a.reference, model, a.exit)
        part2(a.run, model, rows, a.measure, a.exit)
    return 0


if __name__ == "__main__":
    sys.exit(main())
