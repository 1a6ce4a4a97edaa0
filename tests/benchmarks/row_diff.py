"""Rows of two design artifacts (impulsive or refine Parquet, same keys) that differ in any column but the wall
timers: the row-level companion of `neoflyby diff`, which compares within tolerances.

Usage: python tests/benchmarks/row_diff.py OLD.parquet NEW.parquet
(both keyed by designation, ca_tdb_jd, lpoint, departure_index - and tof_level_days where both have it: the
CR3BP search's rows, one per TOF level - with feasible and dv_total_ms)
"""
import sys
import pandas as pd, numpy as np
if len(sys.argv) < 3:
    sys.exit(__doc__)
A, B = sys.argv[1], sys.argv[2]
a = pd.read_parquet(A); b = pd.read_parquet(B)
k = ['designation', 'ca_tdb_jd', 'lpoint', 'departure_index']
if 'tof_level_days' in a.columns and 'tof_level_days' in b.columns:
    k.append('tof_level_days')
a = a.set_index(k).sort_index(); b = b.set_index(k).sort_index()
assert a.index.equals(b.index)
cols = [c for c in a.columns if 'wall' not in c]
def same(x, y):
    if isinstance(x, (list, np.ndarray)) or isinstance(y, (list, np.ndarray)):
        return np.array_equal(np.asarray(x), np.asarray(y))
    if pd.isna(x) and pd.isna(y):
        return True
    if pd.isna(x) or pd.isna(y):
        return False
    return x == y
print(A.split('results/')[-1], 'rows', len(a), 'feasible', int(a.feasible.sum()), '->', int(b.feasible.sum()))
n = 0
for i in a.index:
    d = [c for c in cols if not same(a.loc[i, c], b.loc[i, c])]
    if d:
        n += 1
        print(f"  {i[0]} {i[2]} dep {i[3]}: feasible {a.loc[i,'feasible']}->{b.loc[i,'feasible']}, dV {a.loc[i,'dv_total_ms']:.6f} -> {b.loc[i,'dv_total_ms']:.6f} m/s; "
              f"{len(d)} columns differ: {d[:6]}")
print('  rows differing:', n)
if 't_dv2_days' in b:
    f = b[b.feasible]
    print('  feasible rows with t_dv2 >= tof:', int((f.t_dv2_days >= f.tof_days).sum()))
