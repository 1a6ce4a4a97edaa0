"""Benchmark: wall time of the heaviest sharded stages with 1 and 2 cores (Snakemake job parallelism).

Runs the small end-to-end configuration (tests/config/config.yaml) once in a scratch directory, then
re-runs the impulsive CR3BP batches and the low-thrust batches with ``--forcerun ... --until ...`` at
``--cores 1`` and ``--cores 2`` (alternating, best of two each) and prints the wall times and the speed-up.

    python tests/benchmarks/bench_scaling.py [--workdir DIR]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[2]


def smk(wd: Path, cfg: Path, *args: str) -> float:
    cmd = [sys.executable, "-m", "snakemake", "--snakefile", str(ROOT / "Snakefile"), "--directory", str(wd),
           "--configfile", str(cfg), *args]
    t = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit(r.stderr[-3000:])
    return time.perf_counter() - t


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--workdir", default=None)
    a = ap.parse_args()
    wd = Path(a.workdir or tempfile.mkdtemp(prefix="neoflyby_scaling_"))
    wd.mkdir(parents=True, exist_ok=True)
    cfg = yaml.safe_load((ROOT / "tests" / "config" / "config.yaml").read_text())
    cfg["data"]["catalog_path"] = str((ROOT / ".." / "shared" / "data" / "mpc" / "NEA_epoch2019-07-02.txt").resolve())
    p = wd / "config.yaml"
    p.write_text(yaml.safe_dump(cfg))
    print(f"initial run of the small DAG in {wd}: {smk(wd, p, '--cores', '2'):.1f} s")
    for batch_rule, until in (("impulsive_cr3bp_batch", "impulsive_cr3bp"), ("low_thrust_batch", "low_thrust")):
        times = {1: [], 2: []}
        for cores in (2, 1, 1, 2):  # alternating, best of two: caches and page-cache effects cancel
            times[cores].append(smk(wd, p, "--cores", str(cores), "--forcerun", batch_rule, "--until", until))
        t1, t2 = min(times[1]), min(times[2])
        print(f"{batch_rule}: 1 core {t1:.1f} s, 2 cores {t2:.1f} s (best of two each), speed-up {t1 / t2:.2f}x")


if __name__ == "__main__":
    main()
