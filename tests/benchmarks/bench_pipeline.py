"""Pipeline benchmark: every rule's wall time, CPU time and peak memory of a finished run, and its critical path.

Every rule writes a Snakemake ``benchmark:`` record (``benchmarks/<stage>/<name>.tsv``, the log path's
twin). This script asks Snakemake for the run's jobs (``--detailed-summary``: output, rule, log, inputs),
reads each job's record and prints

* per rule: jobs, wall time (sum and largest job), CPU time (sum), peak resident memory (largest job);
* the critical path: the chain of jobs, each waiting for the previous one's output, with the largest sum of
  wall times - the time the run would take with unlimited cores - and each job on it.

    python tests/benchmarks/bench_pipeline.py RUN_DIR [--configfile RUN_DIR/config.yaml] [--csv rules.csv]

Units: seconds, MB. A job without a record (run before benchmarks were written, or not run) is listed as
missing and counts 0 s.
"""
from __future__ import annotations

import argparse
import csv
import io
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def benchmark_path(log: str) -> str:
    """The run-relative ``benchmark:`` record of the job whose (first) log is ``log`` (its twin under
    benchmarks/)."""
    return "benchmarks/" + log[len("logs/"):-len(".log")] + ".tsv"


def jobs(run: Path, configfile: Path) -> list[dict]:
    """One dict per job: rule, outputs, inputs, log, benchmark path."""
    cmd = [sys.executable, "-m", "snakemake", "--snakefile", str(ROOT / "Snakefile"), "--directory", str(run),
           "--configfile", str(configfile), "--cores", "2", "--detailed-summary"]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit(f"bench_pipeline: snakemake --detailed-summary failed: {r.stderr.strip()[-400:]}")
    rows = list(csv.DictReader(io.StringIO(r.stdout[r.stdout.index("output_file"):]), delimiter="\t"))
    by_log: dict[str, dict] = {}
    for row in rows:
        log = row["log-file(s)"].split(",")[0]
        if not log or log == "-":
            continue
        j = by_log.setdefault(log, {"rule": row["rule"], "log": log, "outputs": set(), "inputs": set(),
                                    "benchmark": benchmark_path(log)})
        j["outputs"].add(row["output_file"])
        j["inputs"].update(x for x in row["input-file(s)"].split(",") if x and x != "-")
    return list(by_log.values())


def record(run: Path, job: dict) -> dict | None:
    p = run / job["benchmark"]
    if not p.is_file():
        return None
    rows = list(csv.DictReader(p.open(), delimiter="\t"))
    if not rows:
        return None
    r = rows[-1]
    num = lambda k: float(r[k]) if r.get(k) not in (None, "", "NA", "-") else 0.0  # noqa: E731
    return {"wall_s": num("s"), "cpu_s": num("cpu_time"), "max_rss_mb": num("max_rss")}


def dependencies(js: list[dict]) -> list[set[int]]:
    """For each job, the indices of the jobs that write one of its inputs."""
    producer = {o: k for k, j in enumerate(js) for o in j["outputs"]}
    return [{producer[i] for i in j["inputs"] if i in producer and producer[i] != k} for k, j in enumerate(js)]


def critical_path(js: list[dict]) -> tuple[float, list[dict]]:
    deps = dependencies(js)
    memo: dict[int, tuple[float, list[int]]] = {}

    def longest(k):
        if k not in memo:
            best = (0.0, [])
            for d in deps[k]:
                c = longest(d)
                if c[0] > best[0]:
                    best = c
            memo[k] = (best[0] + js[k]["wall_s"], best[1] + [k])
        return memo[k]

    sys.setrecursionlimit(10000)
    total, path = max((longest(k) for k in range(len(js))), key=lambda t: t[0])
    return total, [js[k] for k in path]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run", type=Path, help="the run directory (holds results/, logs/, benchmarks/)")
    ap.add_argument("--configfile", type=Path, default=None, help="the run's configuration (default RUN/config.yaml,"
                                                                   " else config/config.yaml)")
    ap.add_argument("--csv", type=Path, default=None, help="also write the per-rule table here")
    a = ap.parse_args(argv)
    cfg = a.configfile or (a.run / "config.yaml" if (a.run / "config.yaml").is_file() else ROOT / "config/config.yaml")
    js = jobs(a.run, cfg)
    missing = []
    for j in js:
        rec = record(a.run, j)
        if rec is None:
            missing.append(j["benchmark"])
            rec = {"wall_s": 0.0, "cpu_s": 0.0, "max_rss_mb": 0.0}
        j.update(rec)
    rules: dict[str, dict] = {}
    for j in js:
        r = rules.setdefault(j["rule"], {"rule": j["rule"], "jobs": 0, "wall_sum_s": 0.0, "wall_max_s": 0.0,
                                         "cpu_sum_s": 0.0, "peak_rss_mb": 0.0})
        r["jobs"] += 1
        r["wall_sum_s"] += j["wall_s"]
        r["wall_max_s"] = max(r["wall_max_s"], j["wall_s"])
        r["cpu_sum_s"] += j["cpu_s"]
        r["peak_rss_mb"] = max(r["peak_rss_mb"], j["max_rss_mb"])
    table = sorted(rules.values(), key=lambda r: -r["wall_sum_s"])
    print(f"{'rule':28s} {'jobs':>4s} {'wall sum s':>11s} {'wall max s':>11s} {'cpu sum s':>10s} {'peak RSS MB':>12s}")
    for r in table:
        print(f"{r['rule']:28s} {r['jobs']:4d} {r['wall_sum_s']:11.1f} {r['wall_max_s']:11.1f} {r['cpu_sum_s']:10.1f} "
              f"{r['peak_rss_mb']:12.0f}")
    tot = sum(r["wall_sum_s"] for r in table)
    print(f"{'all':28s} {len(js):4d} {tot:11.1f} (the wall-time sum; on 2 cores the run takes at least half of it)")
    cp, path = critical_path(js)
    print(f"critical path: {cp:.1f} s over {len(path)} jobs (the run's length with unlimited cores)")
    for j in path:
        print(f"  {j['wall_s']:9.1f} s  {j['rule']}  ({j['log']})")
    if missing:
        print(f"jobs without a benchmark record: {len(missing)} (counted as 0 s), e.g. {missing[0]}")
    if a.csv:
        with a.csv.open("w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(table[0]))
            w.writeheader()
            w.writerows(table)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
