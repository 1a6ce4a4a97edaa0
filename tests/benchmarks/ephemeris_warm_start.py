"""Ephemeris-model stage with the warm start (ephemeris_model.warm_start) against a finished run's GA stage.

    python tests/benchmarks/ephemeris_warm_start.py RUN_DIR CONFIG [K N]

Reruns the ephemeris-model design of RUN_DIR's feasible CR3BP rows (every N-th from K, to split the work
over processes) with the warm start on and compares with RUN_DIR/results/impulsive/ephemeris.parquet:
feasible rows (lost, gained), dV differences (m/s), and the time (s) against the stage's summed solve time.
"""
import sys
import time

import pandas as pd
import yaml
from neoflyby.impulsive import stage
from neoflyby.config import validate_config
run, cfgp = sys.argv[1], sys.argv[2]
cfg = validate_config(yaml.safe_load(open(cfgp)))
R = f"{run}/results"
cr = pd.read_parquet(f"{R}/impulsive/cr3bp.parquet"); dep = pd.read_parquet(f"{R}/cr3bp/departures.parquet")
eph = pd.read_parquet(f"{R}/ingest/ephemerides.parquet")
ref = pd.read_parquet(f"{R}/impulsive/ephemeris.parquet")
if len(sys.argv) > 3:
    k, n = int(sys.argv[3]), int(sys.argv[4])
    f = cr[cr.feasible]; keep = f.iloc[k::n].index; cr = cr.loc[keep]
pe = dict(cfg["ephemeris_model"]); pe["warm_start"] = True
t0 = time.perf_counter(); w = stage.design_ephemeris(cr, dep, eph, cfg["impulsive"], pe); T = time.perf_counter() - t0
K = ["designation", "ca_tdb_jd", "lpoint", "departure_index"]
m = ref.merge(w, on=K, suffixes=("_ga", "_warm"))
fa, fb = m.feasible_ga.astype(bool), m.feasible_warm.astype(bool)
d = (m.dv_total_ms_warm - m.dv_total_ms_ga)[fa & fb]
print(f"{len(m)} rows; feasible GA {fa.sum()} warm {fb.sum()} (lost {(fa & ~fb).sum()}, gained {(~fa & fb).sum()}); warm source {int((w.source == 'warm').sum())}; "
      f"dV warm-GA median {d.median():+.3f}, higher > 0.01 in {(d > 0.01).sum()} (max {d.max():+.2f}), lower < -0.01 in {(d < -0.01).sum()}; "
      f"warm stage {T:.1f} s, GA stage solve sum {ref['solve_wall_s'].loc[ref.index.isin(m.index)].sum() if 'solve_wall_s' in ref else float('nan'):.1f} s")
print(m[fa & fb & ((m.dv_total_ms_warm - m.dv_total_ms_ga).abs() > 0.01)][K + ["dv_total_ms_ga", "dv_total_ms_warm"]].to_string(index=False))
