"""Multi-impulse and quasi-impulsive designs of the impulsive CR3BP rows that the as_flown fix (456d804)
changed, compared with the old run's refine rows.

Usage, from the repository with PYTHONPATH=workflow:
    python tests/benchmarks/as_flown_refine.py OLD_RUN NEW_RUN [CONFIG]
OLD_RUN from before 456d804, NEW_RUN after it, each with results/ under it; CONFIG defaults to
config/config.yaml.
"""
import sys
import numpy as np, pandas as pd
from neoflyby.config import load_config
from neoflyby.flyby_problem import DesignModel
from neoflyby.refine import stage as rs

if len(sys.argv) < 3:
    sys.exit(__doc__)
old, new = sys.argv[1], sys.argv[2]
cfg = load_config(sys.argv[3] if len(sys.argv) > 3 else 'config/config.yaml')
K = ['designation', 'ca_tdb_jd', 'lpoint', 'departure_index']
a = pd.read_parquet(f'{old}/results/impulsive/cr3bp.parquet')
b = pd.read_parquet(f'{new}/results/impulsive/cr3bp.parquet')
m = a.merge(b, on=K, suffixes=('_a', ''))
changed = m[(m['n_impulses_a'] != m['n_impulses']) & m['feasible']][K]
imp = b.merge(changed, on=K)
print(len(imp), 'changed feasible rows')
dep = pd.read_parquet(f'{new}/results/cr3bp/departures.parquet')
eph = pd.read_parquet(f'{new}/results/ingest/ephemerides.parquet')
eph = eph[eph['designation'].isin(set(imp['designation']))]
mu, L = cfg['cr3bp']['mu'], cfg['cr3bp']['length_unit_km']
dm = DesignModel.of('cr3bp', mu, L, dict(cfg['ephemeris_model']))
multi = rs.multi_impulse(imp, dm, dep, eph, dict(cfg['refine']))
quasi = rs.quasi_impulsive_rows(multi, imp, dm, dep, eph, dict(cfg['refine']))
for name, df in (('multi_impulse', multi), ('quasi_impulsive', quasi)):
    ref = pd.read_parquet(f'{old}/results/refine/{name}_cr3bp.parquet').merge(changed, on=K)
    j = ref.merge(df, on=K, suffixes=('_old', '_new'))
    for r in j.itertuples():
        print(f"{name}: {r.designation} {r.lpoint} dep {r.departure_index}: feasible {r.feasible_old} -> {r.feasible_new}, "
              f"dV {r.dv_total_ms_old:.6f} -> {r.dv_total_ms_new:.6f} m/s; reason_old {r.reason_old!r}")
