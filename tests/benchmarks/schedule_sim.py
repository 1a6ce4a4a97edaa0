"""Scheduling what-if: replay a finished run's jobs on N cores from their benchmark records.

Snakemake's dry run (``-n --forceall``) gives every job's inputs, outputs, log, threads and priority; each
job's ``benchmark:`` record (:mod:`bench_pipeline`) gives its wall and CPU time. The replay starts, whenever
cores are free, the ready jobs in priority order that fit (a greedy list schedule, which is what Snakemake's
scheduler does with priorities and one resource), each lasting its recorded wall time. Compare its makespan
for the run's own settings with the run's real wall time to see how far to trust it, then ask what changes:

* ``--single RULE ...``: these rules on one thread (their duration becomes their CPU time plus the part of
  their wall time that was not computing);
* ``--cores N``;
* ``--scale RULE=FACTOR ...``: these rules' jobs take FACTOR times their recorded wall and CPU time (a speed-up
  measured on the rule alone, e.g. ``montecarlo_batch=0.48``); the replay is printed with and without;
* ``--priorities``: the priority per rule that the list schedule wants, each rule's *bottom level* (the largest,
  over its jobs, of the job's duration plus the longest chain of jobs after it, s; the HLFET list-scheduling rank),
  printed as the ``RULE_PRIORITY`` table of ``workflow/rules/common.smk``, and the replay with them.

It prints the makespan, the CPU floor (CPU time / cores) and the critical path length. An estimate from
records, not a run: it knows nothing of contention between jobs beyond what the records hold.

    python tests/benchmarks/schedule_sim.py RUN_DIR [--configfile RUN_DIR/config.yaml] [--single initial_orbits lidar]
        [--scale montecarlo_batch=0.48 ...] [--priorities]
"""
from __future__ import annotations

import argparse
import heapq
import re
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_pipeline as bp  # noqa: E402

ROOT = bp.ROOT


def dry_run_jobs(run: Path, configfile: Path) -> list[dict]:
    """Every job of the DAG from Snakemake's dry run: rule, inputs, outputs, log, threads, priority."""
    cmd = [sys.executable, "-m", "snakemake", "--snakefile", str(ROOT / "Snakefile"), "--directory", str(run),
           "--configfile", str(configfile), "--cores", "2", "-n", "--forceall", "--nolock"]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit(f"schedule_sim: snakemake dry run failed: {r.stderr.strip()[-400:]}")
    jobs, cur = [], None
    for line in r.stdout.splitlines():
        m = re.match(r"^(?:local)?rule (\w+):$", line)
        if m:
            cur = {"rule": m.group(1), "inputs": [], "outputs": [], "log": "", "threads": 1, "priority": 0}
            jobs.append(cur)
            continue
        if cur is None:
            continue
        m = re.match(r"^    (input|output|log|threads|priority): (.*)$", line)
        if m:
            k, v = m.groups()
            if k in ("input", "output"):
                cur[k + "s"] = [x.strip() for x in v.split(",")]
            elif k == "log":
                cur["log"] = v.split(",")[0].strip()
            else:
                cur[k] = int(v)
    return [j for j in jobs if j["rule"] != "all"]


def _graph(jobs: list[dict], cores: int, single: set[str]):
    """Dependencies (job indices), threads and durations (s) of ``jobs`` as replayed (``single``: one thread)."""
    deps = bp.dependencies(jobs)
    thr, dur = [], []
    for j in jobs:
        t = min(j["threads"], cores)
        if j["rule"] in single and t > 1:
            dur.append(j["cpu_s"] + max(0.0, j["wall_s"] - j["cpu_s"] / t))
            t = 1
        else:
            dur.append(j["wall_s"])
        thr.append(t)
    return deps, thr, dur


def replay(jobs: list[dict], cores: int, single: set[str], priority: dict[str, float] | None = None) -> float:
    """Makespan (s) of the greedy priority schedule of ``jobs`` (with ``wall_s``/``cpu_s``) on ``cores``;
    ``priority`` (rule -> rank, larger first) replaces the jobs' own priorities."""
    deps, thr, dur = _graph(jobs, cores, single)
    rank = [priority[j["rule"]] if priority is not None else j["priority"] for j in jobs]
    order = sorted(range(len(jobs)), key=lambda k: -rank[k])
    done, started, running, t, free = set(), set(), [], 0.0, cores
    while len(done) < len(jobs):
        for k in order:
            if k not in started and thr[k] <= free and deps[k] <= done:
                free -= thr[k]
                started.add(k)
                heapq.heappush(running, (t + dur[k], k))
        if not running:
            raise SystemExit("schedule_sim: no job can start (a dependency cycle or a job needing more cores)")
        t, k = heapq.heappop(running)
        done.add(k)
        free += thr[k]
        while running and running[0][0] <= t:
            _, k2 = heapq.heappop(running)
            done.add(k2)
            free += thr[k2]
    return t


def bottom_levels(jobs: list[dict], cores: int, single: set[str]) -> dict[str, int]:
    """Per rule, the largest bottom level (s, rounded) of its jobs: the job's replayed duration plus the
    longest chain of replayed durations of the jobs that depend on it, transitively. Starting the ready job
    with the largest bottom level first is the classic list-scheduling rule for a DAG on few cores."""
    deps, _, dur = _graph(jobs, cores, single)
    succ = [[] for _ in jobs]
    for k, d in enumerate(deps):
        for q in d:
            succ[q].append(k)
    level = [0.0] * len(jobs)
    done = [False] * len(jobs)

    def visit(k):  # iterative post-order: the DAG is shallow, but no recursion limit to think about
        stack = [(k, False)]
        while stack:
            n, expanded = stack.pop()
            if done[n]:
                continue
            if expanded:
                level[n] = dur[n] + max((level[s] for s in succ[n]), default=0.0)
                done[n] = True
            else:
                stack.append((n, True))
                stack.extend((s, False) for s in succ[n] if not done[s])

    for k in range(len(jobs)):
        visit(k)
    out: dict[str, int] = {}
    for k, j in enumerate(jobs):
        out[j["rule"]] = max(out.get(j["rule"], 0), int(round(level[k])))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run", type=Path)
    ap.add_argument("--configfile", type=Path, default=None)
    ap.add_argument("--cores", type=int, default=2)
    ap.add_argument("--single", nargs="*", default=[], help="rules to replay on one thread")
    ap.add_argument("--scale", nargs="*", default=[], metavar="RULE=FACTOR",
                    help="replay these rules' jobs at FACTOR times their recorded wall and CPU time")
    ap.add_argument("--priorities", action="store_true",
                    help="print each rule's bottom level as a RULE_PRIORITY table, and the replay with it")
    a = ap.parse_args(argv)
    cfg = a.configfile or (a.run / "config.yaml" if (a.run / "config.yaml").is_file() else ROOT / "config/config.yaml")
    jobs = dry_run_jobs(a.run, cfg)
    missing = 0
    for j in jobs:
        j["benchmark"] = bp.benchmark_path(j["log"])
        rec = bp.record(a.run, j)
        missing += rec is None
        j.update(rec or {"wall_s": 0.0, "cpu_s": 0.0, "max_rss_mb": 0.0})
    scale = {}
    for item in a.scale:
        rule, _, f = item.partition("=")
        try:
            scale[rule] = float(f)
        except ValueError:
            raise SystemExit(f"schedule_sim: --scale {item!r}: expected RULE=FACTOR with a number") from None
        if not 0 < scale[rule] or rule not in {j["rule"] for j in jobs}:
            raise SystemExit(f"schedule_sim: --scale {item!r}: no rule {rule!r} in the DAG, or FACTOR <= 0")
    if scale:
        print(f"replay as recorded: {replay(jobs, a.cores, set()) / 60:.1f} min")
        for j in jobs:
            f = scale.get(j["rule"], 1.0)
            j["wall_s"], j["cpu_s"] = j["wall_s"] * f, j["cpu_s"] * f
        print(f"scaled: {', '.join(f'{r} x{f:g}' for r, f in scale.items())}")
    cpu = sum(j["cpu_s"] for j in jobs)
    cp, _ = bp.critical_path([{**j, "inputs": set(j["inputs"]), "outputs": set(j["outputs"])} for j in jobs])
    print(f"{len(jobs)} jobs ({missing} without a record), {a.cores} cores: CPU floor {cpu / a.cores / 60:.1f} min, "
          f"critical path {cp / 60:.1f} min")
    print(f"replay with the run's threads: {replay(jobs, a.cores, set()) / 60:.1f} min")
    if a.single:
        print(f"replay with {', '.join(a.single)} on one thread: {replay(jobs, a.cores, set(a.single)) / 60:.1f} min")
    if a.priorities:
        single = set(a.single)
        levels = bottom_levels(jobs, a.cores, single)
        print(f"replay with bottom-level priorities{' and those rules on one thread' if single else ''}: "
              f"{replay(jobs, a.cores, single, levels) / 60:.1f} min")
        print("RULE_PRIORITY = {")
        for rule, v in sorted(levels.items(), key=lambda kv: (-kv[1], kv[0])):
            print(f'    "{rule}": {v},')
        print("}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
