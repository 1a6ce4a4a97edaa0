"""What-if reruns of a finished run (issue 32): one config change each, timed, with what was recomputed.

Each what-if starts from a copy of the finished run (its ``results/``, ``resources/`` with the row memo,
``logs/``, ``benchmarks/`` and Snakemake's ``.snakemake/metadata``) in a sibling directory, so every row
answers the question "from the finished default run" and the run itself is untouched. It runs
``snakemake --cores N --config CHANGE`` there and prints, per what-if: the wall time, the rules that ran (and
how many jobs), and the rows the row memo served and computed (summed over the provenance counts of the
artifacts the rerun wrote). With ``--keep`` the copy stays for ``neoflyby diff``. With ``--touch`` the copy's outputs are first marked up to
date (``snakemake --touch``): Snakemake reruns from any input whose modification time is newer than the run's
outputs, so an input rewritten with the same content (a re-provisioned catalogue) would otherwise rerun all.

    python tests/benchmarks/whatif.py RUN_DIR "impulsive={dv_max_ms: 90}" "navigation={vlim: 13}" [--cores 2]

RUN_DIR is a checkout whose default run finished (its Snakefile and config/config.yaml are used). Times are
wall-clock seconds of the whole ``snakemake`` process on this machine.
"""

from __future__ import annotations

import argparse
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

COPIED = ("results", "resources", "logs", "benchmarks", ".snakemake/metadata")


def _copy_run(run: Path, work: Path) -> None:
    if work.exists():
        shutil.rmtree(work)
    work.mkdir(parents=True)
    for rel in COPIED:
        src = run / rel
        if src.exists():
            (work / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copytree(src, work / rel, symlinks=True)


def _job_stats(text: str) -> dict:
    """Snakemake's "Job stats" table (rule -> job count) of a run's output."""
    m = re.search(r"Job stats:\n.*?\n-+\s+-+\n(.*?)\ntotal\s+\d+", text, flags=re.S)
    out = {}
    for line in (m.group(1).splitlines() if m else []):
        parts = line.split()
        if len(parts) == 2 and parts[1].isdigit():
            out[parts[0]] = int(parts[1])
    return out


def _memo_counts(results: Path, since: float) -> dict:
    """memo_served / memo_computed / memo_rejected summed over the artifacts written after ``since``."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "workflow"))
    from neoflyby.io import read_meta

    tot = {"memo_served": 0, "memo_computed": 0, "memo_rejected": 0}
    for p in results.rglob("*.parquet"):
        if "shards" in p.parts or p.stat().st_mtime < since:
            continue
        counts = read_meta(p).get("counts", {})
        for k in tot:
            tot[k] += int(counts.get(k, 0))
    return tot


def whatif(run: Path, change: str, cores: int, keep: bool, touch: bool = False) -> dict:
    label = re.sub(r"[^A-Za-z0-9]+", "_", change).strip("_")
    work = run.parent / f"whatif_{run.name}_{label}"
    _copy_run(run, work)
    base = [sys.executable, "-m", "snakemake", "--snakefile", str(run / "Snakefile"), "--directory", str(work),
            "--configfile", str(run / "config" / "config.yaml"), "--cores", str(cores)]
    if touch:      # the copy's outputs marked up to date against inputs rewritten since the run (same content)
        t = subprocess.run(base + ["--touch"], capture_output=True, text=True)
        if t.returncode != 0:
            raise SystemExit(f"snakemake --touch in {work} failed (exit {t.returncode}):\n{t.stderr[-2000:]}")
    cmd = base + ["--config", change]
    t0 = time.time()
    r = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.time() - t0
    (work / "whatif.log").write_text(r.stdout + r.stderr)
    if r.returncode != 0:
        raise SystemExit(f"what-if {change!r} failed (exit {r.returncode}); see {work / 'whatif.log'}")
    row = {"change": change, "wall_s": wall, "rules": _job_stats(r.stdout + r.stderr),
           **_memo_counts(work / "results", t0), "dir": str(work)}
    if not keep:
        shutil.rmtree(work)
    return row


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run", type=Path, help="checkout with a finished default run")
    ap.add_argument("changes", nargs="+", help="Snakemake --config values, e.g. 'impulsive={dv_max_ms: 90}'")
    ap.add_argument("--cores", type=int, default=2)
    ap.add_argument("--keep", action="store_true", help="keep each what-if's directory (for neoflyby diff)")
    ap.add_argument("--touch", action="store_true",
                    help="first mark the copy's outputs up to date (snakemake --touch): for a run whose inputs were "
                         "rewritten since with the same content (a new mtime), which would otherwise rerun everything; "
                         "a real change of an input is hidden too, so only when the content is known unchanged")
    a = ap.parse_args(argv)
    run = a.run.resolve()
    if not (run / "results").is_dir() or not (run / "Snakefile").is_file():
        print(f"whatif: {run} has no Snakefile and results/ (a finished default run)", file=sys.stderr)
        return 2
    print(f"{'what-if':42s} {'wall s':>8s} {'served':>7s} {'computed':>8s} {'bad':>4s}  rules (jobs)")
    for change in a.changes:
        row = whatif(run, change, a.cores, a.keep, a.touch)
        rules = ", ".join(f"{k} {v}" for k, v in row["rules"].items() if k != "all")
        print(f"{change:42s} {row['wall_s']:8.1f} {row['memo_served']:7d} {row['memo_computed']:8d} "
              f"{row['memo_rejected']:4d}  {rules}")
        if a.keep:
            print(f"{'':42s} kept in {row['dir']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
