"""Evidence on a gate for the low-thrust guess's linear-direction GA (01 section 5; issue 32 point 4): rejected.

The suboptimal guess runs a fixed-direction GA and, where it finds nothing, a linear-direction GA of the same
budget (``low_thrust.suboptimal``). On the full run at ab05a5f the linear GA ran on 180 of the 560 rows (90
per model), found a guess on 13, and on the 167 where it found nothing the run's guess took 4.6-4.7 times the
CPU of the fixed GA alone (the run's guess wall time against this rerun's fixed-GA CPU): about 2,200 s of the
stage's 4,590 s of CPU went to linear GAs that found nothing. The gate measured here would run it only where
the fixed GA came close: its
smallest need (thrust-on time of a converged individual over the time the propellant allows; the last entry
of ``ga_search``'s trace; inf when no individual converged) at most a threshold.

This script reruns the fixed-direction GA (the stage's settings, seeds, departure states and asteroid tracks:
``low_thrust.ga_search`` with ``linear=False``) on every row of RUN_DIR's ``refine/low_thrust_{model}`` whose
guess was not a fixed-direction one (``subopt_variant`` "" or "linear"), checks that it again finds nothing
(it is the run's GA), and prints per row the fixed GA's need and smallest miss (over the corrector's
tolerance), whether the run's linear GA then found a guess, and per threshold the rows whose linear GA the
gate would skip, the run's guess wall time on them and the linear successes it would lose.

    python tests/benchmarks/lt_linear_gate.py RUN_DIR [--model cr3bp ephemeris] [--part K N]

Result on the ab05a5f full run (/work/run11; about 5 min of CPU per model): the linear successes' fixed-GA
need is 1.01-1.07 in the CR3BP (6 rows), but in the ephemeris model one is 1.18 (2001 SQ3 L2 8) and one
is inf (2006 SU49 L2 5: no fixed-direction individual converged at all, smallest miss 9,040 tolerances,
and the linear GA found a 63.5 m/s design). No threshold both saves the bulk (45 of the 83 ephemeris-model
rows without a guess have need inf) and keeps every linear guess, so the stage keeps the linear GA
unconditionally. This reruns the stage's own GA: a consistency check, not an independent one.

Units: need and miss dimensionless (shares of the propellant's thrust time, of the corrector's tolerance);
seconds of CPU (the rerun's fixed GA) and of wall (the run's ``subopt_wall_s``).
"""

from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")
import argparse
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_low_thrust import guess_inputs, stage_inputs  # noqa: E402  (the rule's inputs of a finished run)

THRESHOLDS = (1.1, 1.2, 1.3, 1.5, 2.0)


def fixed_ga_needs(run: Path, model: str, part: int, of: int) -> pd.DataFrame:
    """Per row without a fixed-direction guess in the run: the rerun fixed GA's last need and miss."""
    from neoflyby.flyby_problem import DesignModel
    from neoflyby.refine import low_thrust as lt
    from neoflyby.refine import low_thrust_stage as lts
    from neoflyby.refine.stage import feasible_with_context
    from neoflyby.seeds import row_seed

    cfg, feas, dep, eph = stage_inputs(run / "results", run / "config" / "config.yaml", model)
    rows = pd.read_parquet(run / "results" / "refine" / f"low_thrust_{model}.parquet")
    key = ["designation", "ca_tdb_jd", "lpoint", "departure_index"]
    sel = rows[rows["subopt_variant"].isin(["", "linear"])].sort_values(key).iloc[part::of]
    p = dict(cfg["low_thrust"])
    dm = DesignModel.of(model, cfg["cr3bp"]["mu"], cfg["cr3bp"]["length_unit_km"], dict(cfg["ephemeris_model"]))
    feas, groups, depi = feasible_with_context(feas, eph, dep)
    out = []
    for _, k in sel.iterrows():
        r, pr, seeds, start = guess_inputs(feas, k, dm, depi, groups, p)
        c0 = time.process_time()
        best, _, _, trace = lt.ga_search(pr, start, seeds, p["ga_pop"], lts.ga_generations(p, model),
                                         row_seed(p["seed"], r), linear=False)
        rec = {**{c: k[c] for c in key}, "run_variant": k["subopt_variant"], "rerun_fixed_found": best is not None,
               "need": float(trace["need"][-1]), "miss": float(trace["miss"][-1]),
               "fixed_cpu_s": time.process_time() - c0, "run_guess_wall_s": float(k["subopt_wall_s"]),
               "run_dv_ms": float(k.get("dv_total_ms", np.nan))}
        out.append(rec)
        print(f"  {rec['designation']} {rec['lpoint']} dep {int(rec['departure_index'])}: need {rec['need']:.3f}, "
              f"miss {rec['miss']:.3g} tol, linear {'found' if rec['run_variant'] == 'linear' else 'nothing'}"
              f"{' (RERUN FIXED GA FOUND ONE: not the run GA)' if rec['rerun_fixed_found'] else ''}", flush=True)
    return pd.DataFrame(out)


def summary(d: pd.DataFrame, model: str) -> None:
    lin = d[d["run_variant"] == "linear"]
    none = d[d["run_variant"] == ""]
    print(f"{model}: {len(d)} rows without a fixed-direction guess; the linear GA found {len(lin)}; "
          f"{int(d['rerun_fixed_found'].sum())} reruns differ from the run")
    print(f"  linear successes' fixed need: {', '.join(f'{v:.3f}' for v in sorted(lin['need']))}")
    print(f"  rows where nothing was found: need inf on {int(np.isinf(none['need']).sum())} of {len(none)}; the run's "
          f"guess wall time on them {none['run_guess_wall_s'].sum():.0f} s, the fixed GA's CPU here "
          f"{none['fixed_cpu_s'].sum():.0f} s (x{none['run_guess_wall_s'].sum() / max(none['fixed_cpu_s'].sum(), 1e-9):.2f})")
    print("  linear successes: " + "; ".join(f"{a} {b} {int(c)} need {n:.3f}, {v:.2f} m/s" for a, b, c, n, v in
                                             lin[["designation", "lpoint", "departure_index", "need", "run_dv_ms"]]
                                             .itertuples(index=False)))
    print("  threshold  skipped  run guess wall s  fixed CPU s  linear guesses lost")
    for g in THRESHOLDS:
        s = none[~(none["need"] <= g)]
        lost = lin[~(lin["need"] <= g)]
        print(f"  {g:9.2f}  {len(s):7d}  {s['run_guess_wall_s'].sum():16.0f}  {s['fixed_cpu_s'].sum():11.0f}  "
              f"{len(lost):3d} {', '.join(f'{a} {b} {int(c)}' for a, b, c in lost[['designation', 'lpoint', 'departure_index']].itertuples(index=False))}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run", type=Path, help="a finished run (results/, config/config.yaml)")
    ap.add_argument("--model", nargs="+", choices=("cr3bp", "ephemeris"), default=["cr3bp", "ephemeris"])
    ap.add_argument("--part", nargs=2, type=int, default=(0, 1), metavar=("K", "N"), help="every N-th row from K")
    a = ap.parse_args(argv)
    import logging
    logging.getLogger("neoflyby").setLevel(logging.WARNING)
    for model in a.model:
        summary(fixed_ga_needs(a.run, model, *a.part), model)
    return 0


if __name__ == "__main__":
    sys.exit(main())
