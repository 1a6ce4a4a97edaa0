"""Row-memo fault test on a finished run (issue 32 point 3): a truncated and a tampered entry are detected,
named in the log and recomputed, and the artifacts come out the same.

    python tests/benchmarks/memo_fault.py RUN_DIR [--stage low_thrust_cr3bp] [--rule low_thrust_batch]
        [--artifact results/refine/low_thrust_cr3bp.parquet] [--cores 2]

A copy of the finished run (as ``whatif.py`` makes it: ``results/``, ``resources/``, ``logs/``,
``benchmarks/``, Snakemake's metadata) is made beside it. In the copy, of the memo stage ``--stage``
(``resources/rowmemo/<stage>/``), of the entries whose row is in the run's artifact ``--artifact`` (the ones the
rerun reads; the memo also keeps entries of older code), the first in key order is cut to half its bytes and
the second gets one digit of its JSON body changed (its checksum line kept, so only the checksum can tell). Then
``snakemake --forcerun RULE`` reruns the rule that reads that memo, and every rule downstream of it. Printed:
the log lines that name the two entries, the rerun's memo counts (served / computed / rejected over the
artifacts it wrote), and ``neoflyby diff RUN_DIR/results COPY/results`` (exact comparison, wall-clock columns
ignored): exit 0 means the same artifacts. The run itself is untouched. Exit: 0 when both entries were named
and the artifacts are the same, 1 otherwise.
"""
from __future__ import annotations

import argparse
import json
import math
import re
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import whatif  # noqa: E402  (the run copy and the memo counts, one definition)


KEY = ["designation", "ca_tdb_jd", "lpoint", "departure_index"]
EXTRA_KEY = ("tof_level_days", "scenario", "case", "strategy")
ARTIFACT = {   # memo stage -> the run-relative artifact holding its rows
    "impulsive_cr3bp": "results/impulsive/cr3bp_search.parquet",
    "impulsive_ephemeris": "results/impulsive/ephemeris_search.parquet",
    **{f"{s}_{m}": f"results/refine/{s}_{m}.parquet" for s in ("low_thrust", "multi_impulse", "quasi_impulsive")
       for m in ("cr3bp", "ephemeris")},
    "navigation_baseline": "results/navigation/montecarlo.parquet",
}


def _first_row(value):
    """The first row dict of a stored memo value (a row dict, or a list of them for the impulsive stages)."""
    if isinstance(value, list):
        value = value[0] if value else None
    return value if isinstance(value, dict) else None


def _same(a, b) -> bool:
    """Equal scalars (NaN equal to NaN); array-valued cells (thrust profiles) are not compared."""
    if isinstance(a, (list, dict)) or hasattr(b, "__len__") and not isinstance(b, str):
        return True
    try:
        fa, fb = float(a), float(b)
    except (TypeError, ValueError):
        return a == b
    return fa == fb or (math.isnan(fa) and math.isnan(fb))


def current_entries(root: Path, artifact: Path) -> list[Path]:
    """The entries of the memo folder ``root`` (key order) whose stored row is a row of ``artifact`` (same key
    columns, and every other column they share equal, wall-clock timers aside): the ones the rerun reads. The
    memo is never pruned, so it may also hold entries of older code or settings, which no rerun loads."""
    import pandas as pd

    art = pd.read_parquet(artifact)
    key = [c for c in KEY + list(EXTRA_KEY) if c in art.columns]   # a search row per TOF level, navigation per case
    by_key = {tuple(r[k] for k in key): r for r in art.to_dict("records")}
    out = []
    for path in sorted(root.rglob("*.json")):
        _, _, body = path.read_bytes().partition(b"\n")
        try:
            row = _first_row(json.loads(body).get("value"))
        except (ValueError, AttributeError):        # an entry already bad: the rerun would reject it anyway
            continue
        if row is None or any(k not in row for k in key):
            continue
        ref = by_key.get(tuple(row[k] for k in key))
        if ref is not None and all(_same(row[c], ref[c]) for c in row
                                   if c in ref and not c.endswith("wall_s")):
            out.append(path)
    return out


def damage(entries: list[Path]) -> tuple[Path, Path]:
    """Truncate the first of ``entries`` to half its bytes and alter one digit of the second's JSON body (its
    checksum line kept); returns (truncated, tampered)."""
    if len(entries) < 2:
        raise SystemExit(f"memo_fault: {len(entries)} memo entries match the run's artifact; need 2")
    cut, alt = entries[0], entries[1]
    raw = cut.read_bytes()
    cut.write_bytes(raw[: len(raw) // 2])
    raw = alt.read_bytes()
    head, _, body = raw.partition(b"\n")
    m = re.search(rb'"value":.*?(\d)', body)
    if m is None:
        raise SystemExit(f"memo_fault: {alt} has no digit in its value to alter")
    i = m.start(1)
    body = body[:i] + (b"1" if body[i:i + 1] != b"1" else b"2") + body[i + 1:]
    alt.write_bytes(head + b"\n" + body)
    return cut, alt


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run", type=Path, help="checkout with a finished default run")
    ap.add_argument("--stage", default="low_thrust_cr3bp", help="memo stage folder under resources/rowmemo")
    ap.add_argument("--rule", default="low_thrust_batch", help="the rule that reads that memo")
    ap.add_argument("--artifact", default=None,
                    help="run-relative artifact holding that memo's rows (picks entries the rerun reads; "
                         "default: the stage's own, see ARTIFACT)")
    ap.add_argument("--cores", type=int, default=2)
    a = ap.parse_args(argv)
    run = a.run.resolve()
    artifact = a.artifact or ARTIFACT.get(a.stage)
    if artifact is None:
        ap.error(f"--stage {a.stage}: no known artifact; give --artifact (known stages: {', '.join(ARTIFACT)})")
    work = run.parent / f"memofault_{run.name}_{a.stage}"
    whatif._copy_run(run, work)
    cut, alt = damage(current_entries(work / "resources" / "rowmemo" / a.stage, run / artifact))
    print(f"truncated {cut.relative_to(work)}\ntampered  {alt.relative_to(work)}", flush=True)
    cmd = [sys.executable, "-m", "snakemake", "--snakefile", str(run / "Snakefile"), "--directory", str(work),
           "--configfile", str(run / "config" / "config.yaml"), "--cores", str(a.cores), "--forcerun", a.rule]
    t0 = time.time()
    r = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.time() - t0
    (work / "memofault.log").write_text(r.stdout + r.stderr)
    if r.returncode != 0:
        print(f"memo_fault: the rerun failed (exit {r.returncode}); see {work / 'memofault.log'}", file=sys.stderr)
        return 1
    named = {}
    for log in (work / "logs").rglob("*.log"):
        if log.stat().st_mtime < t0:
            continue
        for line in log.read_text(errors="replace").splitlines():
            for p in (cut, alt):
                if p.stem in line and "rejected and recomputed" in line:
                    named[p] = f"{log.relative_to(work)}: {line.strip()}"
    for p in (cut, alt):
        print(named.get(p, f"NOT NAMED in any log: {p.name}"))
    counts = whatif._memo_counts(work / "results", t0)
    print(f"rerun: {wall:.1f} s wall; rules {', '.join(f'{k} {v}' for k, v in whatif._job_stats(r.stdout + r.stderr).items() if k != 'all')}")
    print(f"memo: {counts['memo_served']} served, {counts['memo_computed']} computed, {counts['memo_rejected']} rejected")
    d = subprocess.run([sys.executable, "-m", "neoflyby.cli", "diff", str(run / "results"), str(work / "results")],
                       capture_output=True, text=True)
    lines = d.stdout.strip().splitlines()
    print("\n".join([ln for ln in lines if ln.startswith("DIFF")] + lines[-1:]) if lines else d.stderr.strip())
    print(f"neoflyby diff exit {d.returncode} (kept in {work})")
    return 0 if len(named) == 2 and d.returncode == 0 else 1


if __name__ == "__main__":
    raise SystemExit(main())
