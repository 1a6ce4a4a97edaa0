"""Cost versus catalogue size (issue 32 point 5): each stage's CPU and wall time against the number of orbits.

Give it finished runs of the same configuration on 1/k of the offline catalogue (``catalog.stride: k`` and
``tours.catalog_stride: k``, every k-th record for the flyby chain and for the tours census; for example
k = 4, 2, 1), each as ``RUN_DIR:K``:

    python tests/benchmarks/catalog_scaling.py /work/s4:4 /work/s2:2 /work/run:1 [--grow 2.0] [--cores 2 64]

It prints, per rule, the CPU seconds (sum over the rule's jobs) and the largest job's wall time of every run,
and the exponent ``b`` of a least-squares fit ``cpu = a * N**b`` over the runs, N the number of orbits the run
ingested; then the sizes that drive the stages (orbits, close approaches, candidates searched, feasible
designs, navigation cases) with their own exponents against N; and the expected cost of a catalogue ``--grow``
times the largest run's (today's NEA catalogue is about twice the 2019 one): each rule's CPU scaled by
``grow**b``, and its wall time on C cores as ``max(total CPU / C, critical path)``, the critical path being the
largest run's with every job's wall scaled by its rule's factor (the jobs' sharding kept; with C cores beyond
the shard counts this is the bound, so the 64-core figure also gives the critical path with sharded rules
split over C shards).

Times come from the rules' ``benchmark:`` records (``tests/benchmarks/bench_pipeline.py`` reads them the same
way); counts from the artifacts' rows through the ``neoflyby.artifacts`` registry. A rule missing in a run
or with < 1 s of CPU in every run gets no exponent. Units: seconds, counts.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
for p in (HERE, ROOT / "workflow"):
    if str(p) not in sys.path:
        sys.path.insert(0, str(p))

import bench_pipeline as bp   # noqa: E402

# the sizes that drive the stages: (label, artifact, row filter)
SIZES = (
    ("orbits", "catalog", None),
    ("close approaches", "close_approaches", None),
    ("candidates", "candidates", None),
    ("CR3BP feasible", "impulsive_cr3bp", "feasible"),
    ("ephemeris feasible", "impulsive_ephemeris", "feasible"),
    ("navigation cases", "navigation_baseline", None),
)


def power_fit(n, y) -> tuple[float, float]:
    """(a, b) of the least-squares fit of log y = log a + b log n (n, y > 0; at least two distinct n)."""
    n, y = np.asarray(n, dtype=float), np.asarray(y, dtype=float)
    if len(n) < 2 or np.any(n <= 0) or np.any(y <= 0) or np.ptp(np.log(n)) == 0:
        raise ValueError("power_fit: needs at least two distinct positive sizes and positive values")
    b, loga = np.polyfit(np.log(n), np.log(y), 1)
    return float(math.exp(loga)), float(b)


def run_jobs(run: Path) -> list[dict]:
    """The run's jobs (``bench_pipeline.jobs``) with their benchmark records (0 s when missing)."""
    cfg = run / "config.yaml" if (run / "config.yaml").is_file() else ROOT / "config" / "config.yaml"
    js = bp.jobs(run, cfg)
    for j in js:
        j.update(bp.record(run, j) or {"wall_s": 0.0, "cpu_s": 0.0, "max_rss_mb": 0.0})
    return js


def sizes(run: Path) -> dict:
    import pandas as pd

    from neoflyby import artifacts

    out = {}
    for label, name, col in SIZES:
        f = run / artifacts.path(name)
        if not f.exists():
            out[label] = None
            continue
        df = pd.read_parquet(f, columns=[col] if col else None)
        out[label] = int(df[col].astype(bool).sum()) if col else len(df)
    return out


def per_rule(js: list[dict]) -> dict:
    r: dict[str, dict] = {}
    for j in js:
        x = r.setdefault(j["rule"], {"cpu_s": 0.0, "wall_max_s": 0.0, "jobs": 0})
        x["cpu_s"] += j["cpu_s"]
        x["wall_max_s"] = max(x["wall_max_s"], j["wall_s"])
        x["jobs"] += 1
    return r


def scaled_critical_path(js: list[dict], factor: dict) -> float:
    """The critical path (s) of ``js`` with every job's wall time multiplied by its rule's factor."""
    js2 = [{**j, "wall_s": j["wall_s"] * factor.get(j["rule"], 1.0)} for j in js]
    return bp.critical_path(js2)[0]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+", help="RUN_DIR:STRIDE of each finished run")
    ap.add_argument("--grow", type=float, default=2.0, help="catalogue size of the forecast, x the largest run's")
    ap.add_argument("--cores", type=int, nargs="*", default=[2, 64], help="core counts of the forecast")
    a = ap.parse_args(argv)
    runs = []
    for spec in a.runs:
        d, _, k = spec.rpartition(":")
        if not d or not k.isdigit():
            ap.error(f"{spec!r}: expected RUN_DIR:STRIDE, e.g. /work/s4:4")
        run = Path(d).resolve()
        if not (run / "results").is_dir():
            ap.error(f"{run}: no results/ folder (a finished run is needed)")
        js = run_jobs(run)
        runs.append({"dir": run, "stride": int(k), "jobs": js, "rules": per_rule(js), "sizes": sizes(run)})
    runs.sort(key=lambda r: -r["stride"])
    n = [r["sizes"]["orbits"] for r in runs]
    if any(x is None for x in n):
        raise SystemExit("catalog_scaling: a run has no catalog artifact")

    print("sizes (rows of the artifacts) and their exponent against the number of orbits:")
    print(f"  {'size':22s} " + " ".join(f"{'1/' + str(r['stride']):>10s}" for r in runs) + f" {'exponent':>9s}")
    for label, _, _ in SIZES:
        v = [r["sizes"][label] for r in runs]
        try:
            b = f"{power_fit(n, v)[1]:9.2f}" if all(x for x in v) else f"{'-':>9s}"
        except ValueError:
            b = f"{'-':>9s}"
        print(f"  {label:22s} " + " ".join(f"{(x if x is not None else '-'):>10}" for x in v) + f" {b}")

    names = sorted({k for r in runs for k in r["rules"]}, key=lambda k: -runs[-1]["rules"].get(k, {}).get("cpu_s", 0))
    print("\nCPU seconds per rule (sum over its jobs), largest job's wall (s), exponent b of cpu ~ orbits^b:")
    print(f"  {'rule':28s} " + " ".join(f"{'cpu 1/' + str(r['stride']):>10s}" for r in runs)
          + f" {'wall max':>9s} {'b':>6s}")
    factor, expo = {}, {}
    for k in names:
        cpu = [r["rules"].get(k, {}).get("cpu_s") for r in runs]
        b = None
        if all(c is not None and c >= 1.0 for c in cpu):
            b = power_fit(n, cpu)[1]
        expo[k] = b
        factor[k] = a.grow ** (b if b is not None else 1.0)
        wm = runs[-1]["rules"].get(k, {}).get("wall_max_s", 0.0)
        print(f"  {k:28s} " + " ".join(f"{c:10.1f}" if c is not None else f"{'-':>10s}" for c in cpu)
              + f" {wm:9.1f} {('%6.2f' % b) if b is not None else '     -'}")
    tot = [sum(x["cpu_s"] for x in r["rules"].values()) for r in runs]
    print(f"  {'all':28s} " + " ".join(f"{c:10.1f}" for c in tot) + f" {'':9s} {power_fit(n, tot)[1]:6.2f}")

    big = runs[-1]
    cpu_f = sum(x["cpu_s"] * factor[k] for k, x in big["rules"].items())
    cp_now = bp.critical_path(big["jobs"])[0]
    cp_f = scaled_critical_path(big["jobs"], factor)
    print(f"\nforecast for {a.grow:g} x {n[-1]} = {a.grow * n[-1]:.0f} orbits (rules without an exponent scaled "
          f"linearly): CPU {cpu_f:.0f} s (now {tot[-1]:.0f}); critical path {cp_f:.0f} s (now {cp_now:.0f}) at the "
          "present sharding")
    for c in a.cores:
        wall = max(cpu_f / c, cp_f)
        print(f"  {c:3d} cores: at least {wall:.0f} s = {wall / 60:.1f} min "
              f"({'CPU-bound' if cpu_f / c >= cp_f else 'critical-path-bound'})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
