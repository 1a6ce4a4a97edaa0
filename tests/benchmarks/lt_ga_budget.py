"""The low-thrust guess's GA budget judged against the design reference (issue 32 point 1, issue 33: the
collocation ends near its guess, so the guess's basin sets the optimum).

Reruns today's low-thrust stage of ``--model`` (``low_thrust_stage.low_thrust_rows``, the run's configuration) on
the run's feasible impulsive rows of the reference sample's candidates (the ephemeris model: the 48 candidates of
the reference's low-thrust draw), once per ``--gen`` value of the guess's NSGA-II generations in that model
(``low_thrust.ga_gen_cr3bp`` for the CR3BP, ``low_thrust.ga_gen`` for the ephemeris model), and judges each
result as
``design_quality.py`` judges a run (recall, pairs lost, dV gap, within-tolerance share, verdict), with the CPU
seconds of the stage. The run's own rows are judged first, as the baseline. This reruns the stage's own code:
a consistency check, not an independent one.

    python tests/benchmarks/lt_ga_budget.py RUN_DIR --reference REF_DIR [--model cr3bp|ephemeris] [--gen 16 24]

Units: m/s, days, CPU seconds. RUN_DIR holds ``results/`` and ``config/config.yaml`` of a finished run.
"""

from __future__ import annotations

import neoflyby  # noqa: F401  first: it pins the CPU kernels before numpy loads (neoflyby._cpu_kernels)
import argparse
import logging
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

KEY = ["designation", "ca_tdb_jd", "lpoint", "departure_index"]


def line(label: str, j: dict, v: str, cpu: float | None) -> str:
    return (f"{label:>14} {'' if cpu is None else f'{cpu:8.0f}':>8} {j['n_both']:>4}/{j['n_ref']:<4} "
            f"{len(j['lost_pairs']):>5} {j['gap_median']:+8.3f} {j['gap_p95']:+8.3f} {j['gap_max']:+8.3f} "
            f"{100 * j['within_share']:7.1f} % {len(j['cheaper']):>7}  {v}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run", type=Path)
    ap.add_argument("--reference", type=Path, required=True, help="a (provisional) frozen design reference")
    ap.add_argument("--model", choices=("cr3bp", "ephemeris"), default="cr3bp")
    ap.add_argument("--gen", type=int, nargs="+", default=[16, 24],
                    help="guess generations to try (low_thrust.ga_gen_cr3bp, or ga_gen for the ephemeris model)")
    a = ap.parse_args(argv)
    logging.getLogger("neoflyby").setLevel(logging.WARNING)

    import design_quality as dq
    from bench_low_thrust import stage_inputs
    from neoflyby import artifacts
    from neoflyby.flyby_problem import DesignModel
    from neoflyby.io import read_parquet
    from neoflyby.refine import low_thrust_stage as lts

    m = a.model
    print(dq.reference_identity(a.reference))        # the reference's files checked against its MANIFEST.json
    ref = dq.read_table(a.reference / f"low_thrust_{m}.parquet", f"low-thrust {m} reference")
    cfg, feas, dep, eph = stage_inputs(a.run / "results", a.run / "config" / "config.yaml", m)
    sample = ref[KEY].drop_duplicates()
    imp = feas.merge(sample, on=KEY, how="inner")
    p0 = dict(cfg["low_thrust"])
    budget = (float(p0["dv_budget_ms"]), float(p0["tof_max_days"]))
    best = dq.reference_best(ref, *budget)
    dm = DesignModel.of(m, cfg["cr3bp"]["mu"], cfg["cr3bp"]["length_unit_km"], dict(cfg["ephemeris_model"]))
    eph = eph[eph["designation"].isin(set(imp["designation"]))]
    gen0 = lts.ga_generations(p0, m)
    print(f"{len(imp)} impulsive rows of the {len(sample)} sampled candidates; budget {budget[0]:g} m/s, "
          f"{budget[1]:g} d; run's {m} generations {gen0}, ga_pop {p0['ga_pop']}")
    print(f"{'generations':>14} {'CPU s':>8} {'recall':>9} {'lost':>5} {'median':>8} {'p95':>8} {'max':>8} "
          f"{'within':>9} {'cheaper':>7}  verdict")
    run_rows = read_parquet(a.run / artifacts.path(f"low_thrust_{m}"))
    j = dq.judge(best, dq.run_feasible(run_rows, sample, *budget))
    print(line(f"run ({gen0})", j, dq.verdict(j)[0], None), flush=True)
    for g in a.gen:
        p = {**p0, "ga_gen": g, "ga_gen_cr3bp": g} if m == "cr3bp" else {**p0, "ga_gen": g}
        c0 = time.process_time()
        out = lts.low_thrust_rows(imp, dm, dep, eph, p, p["seed"])
        cpu = time.process_time() - c0
        j = dq.judge(best, dq.run_feasible(out, sample, *budget))
        print(line(str(g), j, dq.verdict(j)[0], cpu), flush=True)
        for _, r in j["both"][~j["both"]["within"]].iterrows():
            print(f"{'':>14} outside: {r['designation']} {r['lpoint']} dep {r['departure_index']} "
                  f"{r['dv_total_ms_run']:.3f} against {r['dv_total_ms_ref']:.3f} m/s", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
