"""Benchmark: the refinement rules (intermediate, quasi-impulsive, low thrust) and the collocation step.

1. From the artifacts and rule logs (run the pipeline first): per-rule wall
   time on 2 cores for the whole set (CR3BP and ephemeris model), IPOPT
   iterations and solve time per collocation problem (median, p90, max).
2. On ``--n`` feasible impulsive rows per model (evenly spaced through the
   sorted artifact): time per candidate of each rule's per-candidate work
   (median, p90), measured here on one core.
3. Memory: the peak resident-set growth of one collocation solve (NLP
   build + IPOPT), measured in a fresh subprocess per model
   (``ru_maxrss`` after the solve minus before it).

    python tests/benchmarks/bench_refine.py [--n 8] [--results results]
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

warnings.filterwarnings("ignore")
ROOT = Path(__file__).resolve().parents[2]


def _wall_s(log: Path):
    """Wall time of one rule log: last minus first timestamp."""
    stamps = re.findall(r"^(\d{4}-\d\d-\d\d \d\d:\d\d:\d\d),(\d+)", log.read_text(), re.M)
    if len(stamps) < 2:
        return np.nan
    t = [pd.Timestamp(a) + pd.Timedelta(milliseconds=int(b)) for a, b in stamps]
    return (t[-1] - t[0]).total_seconds()


def _pct(x):
    x = np.asarray(x, float)
    x = x[np.isfinite(x)]
    if not x.size:
        return "n/a"
    return f"median {np.median(x):.3g}, p90 {np.percentile(x, 90):.3g}, max {x.max():.3g} (n={x.size})"


def from_artifacts(res: Path, logs: Path):
    print("== whole set (pipeline run, 2 cores) ==")
    for model in ("cr3bp", "ephemeris"):
        for rule in ("multi_impulse", "quasi_impulsive"):
            lg = logs / "refine" / f"{rule}_{model}.log"
            if lg.exists():
                print(f"{rule:16s} {model:9s}: {_wall_s(lg):8.1f} s wall")
        shards = sorted((logs / "refine").glob(f"low_thrust_{model}_*.log"))
        walls = [_wall_s(s) for s in shards]
        if walls:
            print(f"{'low_thrust':16s} {model:9s}: {np.nansum(walls):8.1f} batch-seconds over {len(walls)} batches"
                  f" -> about {np.nansum(walls) / 2:.0f} s wall on 2 cores (longest batch {np.nanmax(walls):.0f} s)")
        f = res / "refine" / f"low_thrust_{model}.parquet"
        if f.exists():
            lt = pd.read_parquet(f)
            ok = lt[lt["feasible"].astype(bool)]
            print(f"  suboptimal step per candidate [s]: {_pct(lt['subopt_wall_s'])}")
            if len(ok):
                print(f"  IPOPT iterations per problem: {_pct(ok['ipopt_iterations'])}")
                print(f"  IPOPT solve time per problem [s]: {_pct(ok['solve_wall_s'])}")


def per_candidate(res: Path, n: int):
    from neoflyby.flyby_problem import DesignModel
    from neoflyby.refine import low_thrust_stage as lts
    from neoflyby.refine import stage as rst
    from neoflyby.io import read_parquet

    cfg = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    mu, L = cfg["cr3bp"]["mu"], cfg["cr3bp"]["length_unit_km"]
    dep = read_parquet(res / "cr3bp" / "departures.parquet")
    eph = read_parquet(res / "ingest" / "ephemerides.parquet")
    depi = dep.set_index(["lpoint", "departure_index"])
    print(f"== per candidate, one core, {n} rows per model ==")
    for model in ("cr3bp", "ephemeris"):
        imp = read_parquet(res / "impulsive" / f"{model}.parquet")
        feas = imp[imp["feasible"]].sort_values(["lpoint", "ca_tdb_jd", "designation", "departure_index"])
        rows = feas.iloc[np.linspace(0, len(feas) - 1, min(n, len(feas))).astype(int)]
        e = eph[eph["designation"].isin(set(rows["designation"]))]
        # warm-up: compiled kernels and the cached IPOPT instance
        dm = DesignModel.of(model, mu, L, cfg["ephemeris_model"])
        lts._one(rows.iloc[0], dm, depi, e[(e.designation == rows.iloc[0].designation)
                                           & (e.ca_tdb_jd == rows.iloc[0].ca_tdb_jd)],
                 cfg["low_thrust"], cfg["low_thrust"]["seed"])
        t_multi, t_quasi, t_lt = [], [], []
        for _, r in rows.iterrows():
            one = pd.DataFrame([r])
            blk = e[(e.designation == r.designation) & (e.ca_tdb_jd == r.ca_tdb_jd)]
            t = time.perf_counter()
            mi = rst.multi_impulse(one, dm, dep, blk, cfg["refine"])
            t_multi.append(time.perf_counter() - t)
            t = time.perf_counter()
            if len(mi) and mi["feasible"].any():
                rst.quasi_impulsive_rows(mi, one, dm, dep, blk, cfg["refine"])
                t_quasi.append(time.perf_counter() - t)
            t = time.perf_counter()
            lts._one(r, dm, depi, blk, cfg["low_thrust"], cfg["low_thrust"]["seed"])
            t_lt.append(time.perf_counter() - t)
        print(f"{model}: multi_impulse [s] {_pct(t_multi)}")
        print(f"{model}: quasi_impulsive [s] {_pct(t_quasi)}")
        print(f"{model}: low_thrust (GA + corrector + collocation + trim) [s] {_pct(t_lt)}")


_MEM_CHILD = r"""
import json, resource, sys
import numpy as np, pandas as pd, yaml
from neoflyby.refine import low_thrust_stage as lts, low_thrust as lt, collocation as col
from neoflyby.io import read_parquet
res, model = sys.argv[1], sys.argv[2]
cfg = yaml.safe_load(open(sys.argv[3]))
p = cfg["low_thrust"]
ltab = read_parquet(f"{res}/refine/low_thrust_{model}.parquet")
r = ltab[ltab.feasible].iloc[0]
imp = read_parquet(f"{res}/impulsive/{model}.parquet").set_index(["designation", "ca_tdb_jd", "lpoint", "departure_index"])
ir = imp.loc[(r.designation, r.ca_tdb_jd, r.lpoint, r.departure_index)]
ir = pd.Series(ir, index=ir.index)
for k, v in zip(["designation", "ca_tdb_jd", "lpoint", "departure_index"], [r.designation, r.ca_tdb_jd, r.lpoint, r.departure_index]):
    ir[k] = v
dep = read_parquet(f"{res}/cr3bp/departures.parquet").set_index(["lpoint", "departure_index"])
eph = read_parquet(f"{res}/ingest/ephemerides.parquet")
blk = eph[(eph.designation == r.designation) & (eph.ca_tdb_jd == r.ca_tdb_jd)]
from neoflyby.flyby_problem import DesignModel
dm = DesignModel.of(model, cfg["cr3bp"]["mu"], cfg["cr3bp"]["length_unit_km"], cfg["ephemeris_model"])
pr, ref = lts.build_problem(ir, dm, dep, blk, p)
seg = lts.segments_from_row(r, "sub", pr, ref["time_unit_s"])
tf = pr.t0 + r.tof_days * 86400.0 / ref["time_unit_s"]
t_enc = r.encounter_tdb_jd if model == "cr3bp" else tf
P, _ = pr.target(t_enc)
lt.sample_states(pr, seg, np.linspace(pr.t0, tf, 5))  # compiled kernels loaded before the baseline
before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
out = col.optimise(pr, seg, tf, P, n_intervals=p["collocation_intervals"], max_iter=p["ipopt_max_iter"],
                   tol=p["ipopt_tol"], arc_share=p["arc_mesh_share"])
after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(json.dumps({"before_mb": before / 1024, "after_mb": after / 1024, "iterations": out.iterations,
                  "solve_s": out.solve_s, "status": out.status}))
"""


def memory(res: Path):
    print("== memory of one collocation solve (fresh process) ==")
    for model in ("cr3bp", "ephemeris"):
        f = res / "refine" / f"low_thrust_{model}.parquet"
        if not f.exists() or not pd.read_parquet(f)["feasible"].any():
            print(f"{model}: no feasible low-thrust row to measure")
            continue
        out = subprocess.run([sys.executable, "-c", _MEM_CHILD, str(res), model, str(ROOT / "config" / "config.yaml")],
                             capture_output=True, text=True, cwd=ROOT)
        line = [ln for ln in out.stdout.splitlines() if ln.startswith("{")]
        if not line:
            print(f"{model}: child failed: {out.stderr[-500:]}")
            continue
        d = json.loads(line[-1])
        print(f"{model}: peak RSS {d['after_mb']:.0f} MB, growth during NLP build + solve {d['after_mb'] - d['before_mb']:.0f}"
              f" MB ({d['iterations']} IPOPT iterations, {d['solve_s']:.2f} s, {d['status']})")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=8)
    ap.add_argument("--results", default=str(ROOT / "results"))
    ap.add_argument("--logs", default=str(ROOT / "logs"))
    a = ap.parse_args()
    res = Path(a.results)
    from_artifacts(res, Path(a.logs))
    memory(res)
    per_candidate(res, a.n)


if __name__ == "__main__":
    main()
