"""The low-thrust rows of a finished run whose collocation ended above its own validated guess, flown again by
today's stage (issue 33, 01 section 5: the optimal control problem relaxes the guess's, so the row keeps the
cheaper of the two validated designs, ``low_thrust_stage.keeps_guess``).

Picks, per model, every row of the run's ``refine/low_thrust_{model}`` whose suboptimal guess was feasible to
the search ceiling and whose design was either infeasible or dearer than the guess by more than
``--over-ms``, plus ``--controls`` rows (seeded) where the collocation was cheaper; reruns
``low_thrust_stage.low_thrust_rows`` on their impulsive rows with the run's configuration, and prints the
run's and today's dV, verdict and ``source`` per row. The checks: the guess is the same (the GA and its seed
are unchanged), a row that was dearer than its guess has today the same collocation (``collocation_dv_ms`` =
the run's dV: only the choice changed), and the controls come back with the run's dV. This reruns the
stage's own code: a consistency check, not an independent one.

    python tests/benchmarks/lt_kept_guess.py RUN_DIR [--model cr3bp ephemeris] [--over-ms 0.1] [--controls 3]

Units: m/s. RUN_DIR holds ``results/`` and ``config/config.yaml`` of the finished run.
"""

from __future__ import annotations

import neoflyby  # noqa: F401  first: it pins the CPU kernels before numpy loads (neoflyby._cpu_kernels)
import argparse
import logging
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent))

KEY = ["designation", "ca_tdb_jd", "lpoint", "departure_index"]


def picks(lt_rows: pd.DataFrame, over_ms: float, controls: int, seed: int) -> pd.DataFrame:
    """The rows to fly again (``kind`` "above guess", "no design" or "control")."""
    sub = lt_rows["subopt_ceiling_feasible"].fillna(False).astype(bool)
    ok = lt_rows["ceiling_feasible"].astype(bool)
    above = sub & ok & (lt_rows["dv_total_ms"] > lt_rows["subopt_dv_ms"] + over_ms)
    none = sub & ~ok
    good = lt_rows[sub & ok & (lt_rows["dv_total_ms"] < lt_rows["subopt_dv_ms"])]
    ctrl = good.sample(min(controls, len(good)), random_state=seed) if controls else good.iloc[:0]
    return pd.concat([lt_rows[above].assign(kind="above guess"), lt_rows[none].assign(kind="no design"),
                      ctrl.assign(kind="control")])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run", type=Path, help="a finished run's directory (results/ and config/config.yaml)")
    ap.add_argument("--model", nargs="+", choices=("cr3bp", "ephemeris"), default=["cr3bp", "ephemeris"])
    ap.add_argument("--over-ms", type=float, default=0.1, help="collocation above the guess by more than this (m/s)")
    ap.add_argument("--controls", type=int, default=3, help="rows per model where the collocation was cheaper")
    ap.add_argument("--seed", type=int, default=20261224, help="seed of the control rows' sample")
    a = ap.parse_args(argv)
    logging.getLogger("neoflyby").setLevel(logging.WARNING)

    from bench_low_thrust import stage_inputs
    from neoflyby import artifacts
    from neoflyby.flyby_problem import DesignModel
    from neoflyby.io import read_parquet
    from neoflyby.refine import low_thrust_stage as lts

    cfg_file = a.run / "config" / "config.yaml"
    for f in (cfg_file, a.run / "results"):
        if not f.exists():
            raise SystemExit(f"{f}: not found (RUN_DIR must hold a finished run's results/ and config/config.yaml)")
    bad = 0
    for model in a.model:
        cfg, feas, dep, eph = stage_inputs(a.run / "results", cfg_file, model)
        old = read_parquet(a.run / artifacts.path(f"low_thrust_{model}"))
        pick = picks(old, a.over_ms, a.controls, a.seed)
        imp = feas.merge(pick[KEY + ["kind"]], on=KEY, how="inner")
        p = dict(cfg["low_thrust"])
        dm = DesignModel.of(model, cfg["cr3bp"]["mu"], cfg["cr3bp"]["length_unit_km"], dict(cfg["ephemeris_model"]))
        t0, c0 = time.perf_counter(), time.process_time()
        new = lts.low_thrust_rows(imp.drop(columns="kind"), dm, dep, eph[eph["designation"].isin(set(imp["designation"]))],
                                  p, p["seed"])
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        both = pick.merge(new, on=KEY, suffixes=("_run", ""))
        print(f"\n== {model}: {len(both)} rows flown again ({(pick['kind'] != 'control').sum()} picked, "
              f"{(pick['kind'] == 'control').sum()} controls), {wall:.0f} s wall, {cpu:.0f} s CPU ==")
        print(f"{'row':<42} {'kind':<12} {'guess':>8} {'run dV':>8} {'today':>8}  source")
        for _, r in both.sort_values(["kind", "designation"]).iterrows():
            same_guess = np.isclose(r["subopt_dv_ms_run"], r["subopt_dv_ms"], rtol=0, atol=1e-6)
            run_dv = f"{r['dv_total_ms_run']:.3f}" if r["ceiling_feasible_run"] else "none"
            today = f"{r['dv_total_ms']:.3f}" if r["ceiling_feasible"] else "none"
            print(f"{r['designation']} {r['lpoint']} dep {r['departure_index']:<3}".ljust(43)
                  + f"{r['kind']:<12} {r['subopt_dv_ms']:8.3f} {run_dv:>8} {today:>8}  {r['source']}"
                  + ("" if same_guess else f"  [guess differs: run {r['subopt_dv_ms_run']:.3f}]"))
            bad += int(not same_guess)
            if r["kind"] == "control":
                bad += int(not (r["ceiling_feasible"] and np.isclose(r["dv_total_ms"], r["dv_total_ms_run"], atol=1e-6)))
            else:     # a design at or below its guess, and for a dearer row the run's collocation reproduced
                bad += int(not (r["ceiling_feasible"] and r["dv_total_ms"] <= r["subopt_dv_ms"] + 1e-9))
                if r["kind"] == "above guess":
                    bad += int(not np.isclose(r["collocation_dv_ms"], r["dv_total_ms_run"], atol=1e-6))
        picked = both[both["kind"] != "control"]
        gain = (picked["dv_total_ms_run"] - picked["dv_total_ms"])[picked["ceiling_feasible_run"].astype(bool)]
        print(f"picked rows: {int(picked['ceiling_feasible'].sum())}/{len(picked)} designs today "
              f"({int((~picked['ceiling_feasible_run'].astype(bool)).sum())} had none); dV lower by "
              + (f"median {gain.median():.2f}, max {gain.max():.2f} m/s" if len(gain) else "-"))
    print("\nverdict:", "OK" if bad == 0 else f"{bad} row(s) not as expected (a changed guess, a changed "
          "collocation, a picked row without a design at or below its guess, or a control that moved)")
    return 0 if bad == 0 else 1


if __name__ == "__main__":
    raise SystemExit(main())
