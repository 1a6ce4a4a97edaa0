"""Idle cores of a finished run: when, for how long, and which job was waiting for cores.

Every rule's log (``logs/<stage>/<name>.log``) starts with a ``[job] started`` line and ends with
``[job] finished in ... s``, both time-stamped (:mod:`neoflyby.runlog`). Snakemake's dry run gives each job's
threads (:func:`schedule_sim.dry_run_jobs`). This script rebuilds from them how many cores were busy at every
moment, then prints the idle core time of the run, and every span of at least ``--min-gap`` seconds with a
free core, with the jobs that were running then.

A 2-thread job on 2 cores waits until both are free, and a 1-thread job that starts meanwhile leaves the other
core idle. At 75dd40e this cost 618 s: the reach screen waited behind the LIDAR job.

    python tests/benchmarks/idle_cores.py RUN_DIR [--configfile RUN_DIR/config.yaml] [--cores 2] [--min-gap 30]

Units: seconds, local time of the logs. A job whose log lacks either line is reported and left out.
"""
from __future__ import annotations

import argparse
import re
import sys
from datetime import datetime
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import schedule_sim  # noqa: E402

STAMP = re.compile(r"^(\d{4}-\d\d-\d\d \d\d:\d\d:\d\d,\d{3}) INFO \[[^\]]+\] (started|finished in)")


def _span(log: Path) -> tuple[float, float] | None:
    """(start, end) epoch seconds of the job whose log is ``log``, or None without both lines."""
    start = end = None
    for line in log.read_text(errors="replace").splitlines():
        m = STAMP.match(line)
        if m:
            t = datetime.strptime(m.group(1), "%Y-%m-%d %H:%M:%S,%f").timestamp()
            if m.group(2) == "started" and start is None:
                start = t
            elif m.group(2) != "started":
                end = t
    return (start, end) if start is not None and end is not None and end >= start else None


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run", type=Path)
    ap.add_argument("--configfile", type=Path, default=None)
    ap.add_argument("--cores", type=int, default=2)
    ap.add_argument("--min-gap", type=float, default=30.0, help="report idle spans at least this long (s)")
    a = ap.parse_args(argv)
    cfg = a.configfile or (a.run / "config.yaml" if (a.run / "config.yaml").is_file()
                           else schedule_sim.ROOT / "config/config.yaml")
    jobs, missing = [], []
    for j in schedule_sim.dry_run_jobs(a.run, cfg):
        log = a.run / j["log"] if j["log"] else None
        sp = _span(log) if log is not None and log.is_file() else None
        if sp is None:
            missing.append(j["log"] or j["rule"])
            continue
        jobs.append({**j, "start": sp[0], "end": sp[1], "threads": min(j["threads"], a.cores)})
    if not jobs:
        raise SystemExit(f"idle_cores: no job log with start and end lines under {a.run / 'logs'}")
    events = sorted([(j["start"], 1, k) for k, j in enumerate(jobs)] + [(j["end"], -1, k) for k, j in enumerate(jobs)],
                    key=lambda e: (e[0], e[1]))
    busy, running, last, idle, spans = 0, set(), events[0][0], 0.0, []
    for t, kind, k in events:
        if t > last and busy < a.cores:
            idle += (a.cores - busy) * (t - last)
            if t - last >= a.min_gap:
                spans.append((last, t - last, a.cores - busy, sorted(jobs[q]["log"] for q in running)))
        last = max(last, t)
        if kind > 0:
            busy += jobs[k]["threads"]
            running.add(k)
        else:
            busy -= jobs[k]["threads"]
            running.discard(k)
    t0, t1 = events[0][0], events[-1][0]
    print(f"{len(jobs)} jobs with logs ({len(missing)} without), {a.cores} cores, {(t1 - t0) / 60:.1f} min from the "
          f"first start to the last end: idle core time {idle:.0f} s ({idle / a.cores / 60:.1f} min of the whole machine)")
    for s, d, n, run in spans:
        print(f"  {datetime.fromtimestamp(s).strftime('%H:%M:%S')}: {n} core(s) idle for {d:.0f} s while running: "
              f"{', '.join(run) or 'nothing'}")
    if missing:
        print(f"jobs without both log lines: {', '.join(missing[:10])}{' ...' if len(missing) > 10 else ''}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
