"""A/B of the navigation Monte Carlo rules: run one batch of ``scripts/nav_montecarlo.py`` from a checkout of
the code (CODE_ROOT, e.g. a worktree of an older commit) on a finished run's inputs, outside Snakemake, and
print its CPU and wall time. Run it once per checkout, on one core each, and compare the two outputs.

    OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 PYTHONPATH=CODE_ROOT/workflow \\
        python tests/benchmarks/nav_rule_ab.py CODE_ROOT RESULTS baseline|scenarios BATCH OUT.parquet [--config C]
    python tests/benchmarks/nav_rule_ab.py --compare A.parquet B.parquet

RESULTS needs impulsive/ephemeris.parquet, navigation/ground_campaign.parquet, ingest/catalog.parquet and
ingest/ephemerides.parquet. ``--compare`` says whether every column but the wall timers (``*wall_s``) is
identical. Units: seconds of CPU (``time.process_time``) and of wall.
"""
from __future__ import annotations

import argparse
import runpy
import time
from pathlib import Path
from types import SimpleNamespace as NS

import yaml

ROOT = Path(__file__).resolve().parents[2]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("args", nargs="+")
    ap.add_argument("--config", default=str(ROOT / "config" / "config.yaml"))
    ap.add_argument("--compare", action="store_true")
    a = ap.parse_args(argv)
    if a.compare:
        import pandas as pd

        x, y = (pd.read_parquet(p) for p in a.args[:2])
        drop = [c for c in x.columns if c.endswith("wall_s")]
        same = list(x.columns) == list(y.columns) and x.drop(columns=drop).equals(y.drop(columns=drop))
        print(f"{len(x)} vs {len(y)} rows; identical but for {drop or 'nothing'}: {same}")
        return 0 if same else 1
    code, res, mode, batch, out = a.args[:5]
    pn = yaml.safe_load(Path(a.config).read_text())["navigation"]
    sm = NS(input=NS(impulsive=f"{res}/impulsive/ephemeris.parquet", ground=f"{res}/navigation/ground_campaign.parquet",
                     catalog=f"{res}/ingest/catalog.parquet", ephemerides=f"{res}/ingest/ephemerides.parquet"),
            output=[out], log=[out + ".log"], threads=1,
            params=NS(batch=int(batch), n_batches=pn["n_batches"], settings=pn, mode=mode))
    t, w = time.process_time(), time.perf_counter()
    runpy.run_path(str(Path(code) / "scripts" / "nav_montecarlo.py"), init_globals={"snakemake": sm})
    print(f"{code} {mode} batch {batch}: CPU {time.process_time() - t:.1f} s, wall {time.perf_counter() - w:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
