"""Benchmark: the test configuration through the SLURM executor with every ``n_batches`` key at 1, 2 and 4.

Needs a running cluster (``scripts/ci/slurm_cluster.sh up``) and ``pip install -e ".[slurm]"``. For each
setting it runs the whole DAG of ``tests/config/config.yaml`` in a fresh scratch directory through
``config/profiles/slurm`` and prints the wall time, the number of SLURM jobs sacct accounted for the run,
and whether ``neoflyby diff`` against the local run's record (``tests/expected/summary.json``, committed
tolerances) passes - sharding must not change a result.

    python tests/benchmarks/slurm_scaling.py [--batches 1 2 4] [--keep DIR]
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


def _set_batches(node, n: int) -> int:
    """Set every n_batches key of a config tree to n; returns how many were set."""
    k = 0
    if isinstance(node, dict):
        for key, v in node.items():
            if key == "n_batches":
                node[key] = n
                k += 1
            else:
                k += _set_batches(v, n)
    return k


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--batches", type=int, nargs="+", default=[1, 2, 4])
    ap.add_argument("--keep", type=Path, default=None, help="run directories here instead of a temporary one")
    a = ap.parse_args()
    sys.path.insert(0, str(ROOT / "workflow"))
    from neoflyby.config import load_config, load_overlay

    base = Path(a.keep) if a.keep else Path(tempfile.mkdtemp(prefix="slurm_scaling_"))
    cat = Path(load_config()["data"]["catalog_path"])
    cat = cat if cat.is_absolute() else (ROOT / cat).resolve()
    print(f"{'n_batches':>9s}  {'wall s':>7s}  {'SLURM jobs':>10s}  diff vs local record")
    for n in a.batches:
        wd = base / f"batches_{n}"
        wd.mkdir(parents=True, exist_ok=False)
        cfg = load_overlay(ROOT / "tests" / "config" / "config.yaml")
        cfg["data"]["catalog_path"] = str(cat)
        n_keys = _set_batches(cfg, n)
        (wd / "config.yaml").write_text(yaml.safe_dump(cfg))
        since = time.strftime("%Y-%m-%dT%H:%M:%S")
        t0 = time.perf_counter()
        r = subprocess.run([sys.executable, "-m", "snakemake", "--snakefile", str(ROOT / "Snakefile"),
                            "--directory", str(wd), "--configfile", str(wd / "config.yaml"),
                            "--profile", str(ROOT / "config" / "profiles" / "slurm")],
                           capture_output=True, text=True)
        wall = time.perf_counter() - t0
        (wd / "snakemake.log").write_text(r.stdout + r.stderr)
        if r.returncode != 0:
            print(f"{n:9d}  run failed (exit {r.returncode}); log {wd / 'snakemake.log'}")
            continue
        s = subprocess.run(["sacct", "-X", "-n", "-P", "-S", since, "-o", "JobID,Comment%200"],
                           capture_output=True, text=True)
        jobs = sum(1 for ln in s.stdout.splitlines() if "|rule_" in ln)
        exp = ROOT / "tests" / "expected"
        d = subprocess.run([sys.executable, "-m", "neoflyby.cli", "diff", str(wd / "results"),
                            str(exp / "summary.json"), "--tolerances", str(exp / "tolerances.yaml")],
                           capture_output=True, text=True)
        last = d.stdout.strip().splitlines()[-1] if d.stdout.strip() else d.stderr.strip()[-200:]
        print(f"{n:9d}  {wall:7.0f}  {jobs:10d}  exit {d.returncode}: {last}  ({n_keys} n_batches keys)", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
