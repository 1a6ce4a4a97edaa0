"""Benchmark: Monte Carlo throughput of the navigation stage and the stage wall time.

1. Runs per second per core of each strategy on ``--cases`` analysed cases of a pipeline run
   (``results/``), ``--runs`` runs each (the model - reference STMs, schedule - is built once per case and
   not counted; its build time is printed separately). ``--ab`` also runs every strategy with one covariance
   per run from the start (``simulate(share_covariance=False)``, the code before the shared covariance) and
   prints both rates and whether every Outcome field is bit-identical (``montecarlo.differing_fields``). Rates are runs per CPU second
   (``time.process_time``; run with OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 for one core).
2. From the rule logs: wall time of ground_campaign, montecarlo_batch and nav_scenarios_batch, summed, and
   the estimate on 2 cores (two batches at a time).

    python tests/benchmarks/bench_navigation.py [--cases 3] [--runs 10000] [--ab] [--config config/config.yaml]
"""

from __future__ import annotations

import argparse
import re
import time
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

ROOT = Path(__file__).resolve().parents[2]


def _wall(log: Path) -> float:
    m = re.search(r"finished in ([0-9.]+) s", log.read_text())
    return float(m.group(1)) if m else float("nan")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cases", type=int, default=3)
    ap.add_argument("--runs", type=int, default=10000)
    ap.add_argument("--results", default=str(ROOT / "results"))
    ap.add_argument("--logs", default=str(ROOT / "logs"))
    ap.add_argument("--config", default=str(ROOT / "config" / "config.yaml"))
    ap.add_argument("--ab", action="store_true", help="also time one covariance per run (the code before)")
    a = ap.parse_args()
    from neoflyby.io import read_parquet
    from neoflyby.navigation import montecarlo as mc
    from neoflyby.navigation import stage as ns

    res = Path(a.results)
    pn = yaml.safe_load(Path(a.config).read_text())["navigation"]
    imp = read_parquet(res / "impulsive/ephemeris.parquet")
    cases = ns.analysed_cases(imp, pn)
    post = ns.post_from_table(read_parquet(res / "navigation/ground_campaign.parquet"))
    cat = read_parquet(res / "ingest/catalog.parquet").drop_duplicates("designation").set_index("designation")
    eph = read_parquet(res / "ingest/ephemerides.parquet")
    rates = {s: [] for s in pn["strategies"]}
    rates_ab = {s: [] for s in pn["strategies"]}
    identical = {s: True for s in pn["strategies"]}
    builds = []
    n_done = 0
    for _, r in cases.iterrows():
        if n_done >= a.cases:
            break
        r = dict(r)
        r["H"], r["G"] = float(cat.loc[r["designation"], "H"]), float(cat.loc[r["designation"], "G"])
        blk = eph[(eph.designation == r["designation"]) & (eph.ca_tdb_jd == r["ca_tdb_jd"])]
        t = time.perf_counter()
        ref, s, model = ns.case_model(pd.Series(r), blk, post[(r["designation"], r["ca_tdb_jd"], r["lpoint"])], pn,
                                      pn["vlim"])
        builds.append(time.perf_counter() - t)
        if s.visible_h <= pn["min_visible_h"]:
            continue
        budget = ref.tcm_budget_ms(pn["dv_budget_ms"], r["dv_total_ms"]) * 1e-3   # the stage's own definition
        mc.simulate(model, "two_tcm", 50, 0, budget)  # warm-up (block information cache)
        for st in pn["strategies"]:
            t = time.process_time()
            o = mc.simulate(model, st, a.runs, 1, budget)
            rates[st].append(a.runs / (time.process_time() - t))
            if a.ab:
                t = time.process_time()
                o2 = mc.simulate(model, st, a.runs, 1, budget, share_covariance=False)
                rates_ab[st].append(a.runs / (time.process_time() - t))
                identical[st] &= not mc.differing_fields(o, o2)
        n_done += 1
    print(f"== Monte Carlo throughput, one core, {n_done} visible cases x {a.runs} runs ==")
    print(f"model build (reference STMs on the 30-min grid, schedule): median {np.median(builds):.2f} s per case")
    for st, v in rates.items():
        if v:
            line = f"{st:18s}: median {np.median(v):8.0f} runs/s (min {np.min(v):.0f})"
            if a.ab:
                line += (f"; one covariance per run {np.median(rates_ab[st]):8.0f} runs/s (x{np.median(v) / np.median(rates_ab[st]):.2f}), "
                         f"bit-identical: {identical[st]}")
            print(line)
    logs = Path(a.logs) / "navigation"
    if logs.is_dir():
        g = _wall(logs / "ground_campaign.log") if (logs / "ground_campaign.log").exists() else float("nan")
        mcb = [_wall(p) for p in sorted(logs.glob("montecarlo_*.log"))]
        scb = [_wall(p) for p in sorted(logs.glob("scenarios_*.log"))]
        print("== stage wall time from the rule logs ==")
        print(f"ground_campaign {g:.1f} s; montecarlo batches {mcb} s; scenario batches {scb} s")
        tot = g + max(sum(mcb[::2]), sum(mcb[1::2])) + max(sum(scb[::2]), sum(scb[1::2])) if mcb and scb else np.nan
        print(f"baseline + scenarios on 2 cores (two batches at a time): about {tot / 60:.1f} min")


if __name__ == "__main__":
    main()
