"""Where the impulsive CR3BP search spends its corrector calls, on a finished run's candidates (issue: speed).

    python tests/benchmarks/impulsive_profile.py --results results [--infeasible 4] [--feasible 12] [--seed 1]

For a seeded sample of candidates the stage declared infeasible and of feasible ones it reruns the stage's
search (``neoflyby.impulsive.search.design`` with the configured settings) and prints per candidate: calls,
converged calls, time in failing and in converging calls, their mean iterations, and for feasible ones the
GA generation of the first converged individual and whether the one-impulse scan alone finds it; then the
iteration percentiles of converging calls and the time share of failing calls beyond 20 iterations.
Units: seconds, corrector iterations; the run's configuration (``--config``).
"""
from __future__ import annotations

import time

import numpy as np
import pandas as pd
import yaml

from neoflyby.config import validate_config
from neoflyby.diagnostics import parser
from neoflyby.flyby_problem import FlybyProblem
from neoflyby.impulsive import search
from neoflyby.seeds import candidate_seed


def main(argv=None) -> int:
    ap = parser(__doc__)
    ap.add_argument("--infeasible", type=int, default=4)
    ap.add_argument("--feasible", type=int, default=12)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args(argv)
    cfg = validate_config(yaml.safe_load(a.config.read_text()))
    p, mu, L = cfg["impulsive"], cfg["cr3bp"]["mu"], cfg["cr3bp"]["length_unit_km"]
    R = a.results
    cr = pd.read_parquet(R / "impulsive/cr3bp.parquet")
    dep = pd.read_parquet(R / "cr3bp/departures.parquet").set_index(["lpoint", "departure_index"])
    groups = dict(tuple(pd.read_parquet(R / "ingest/ephemerides.parquet").groupby(["designation", "ca_tdb_jd"],
                                                                                   sort=False)))
    rng = np.random.default_rng(a.seed)
    pick = lambda df, n: df.iloc[np.sort(rng.choice(len(df), min(n, len(df)), replace=False))]  # noqa: E731
    orig = search.solve_fixed
    calls, allc = [], []

    def wrapped(st, *args, **kw):
        t = time.perf_counter()
        s = orig(st, *args, **kw)
        calls.append((s.ok and s.total_ms <= st.dv_max_ms, s.ok, s.iterations, time.perf_counter() - t))
        return s

    search.solve_fixed = wrapped
    for name, df in (("infeasible", pick(cr[~cr.feasible], a.infeasible)), ("feasible", pick(cr[cr.feasible], a.feasible))):
        for _, c in df.iterrows():
            d = dep.loc[(c["lpoint"], int(c["departure_index"]))]
            pr = FlybyProblem.cr3bp(pd.Series(d, index=d.index), groups[(c["designation"], c["ca_tdb_jd"])], mu, L)
            st = search.Setup.from_problem(pr, p["dv_max_ms"], p["tof_max_days"])
            calls.clear()
            search.ga_search(st, p["ga_pop_size"], p["ga_n_gen"], candidate_seed(p["seed"], c))
            n_ga = len(calls)
            first = next((k // p["ga_pop_size"] for k, x in enumerate(calls[:n_ga]) if x[0]), None)
            one = search.one_impulse_min(st, p["one_impulse_step_ms"]) is not None
            arr = np.array([(x[1], x[2], x[3]) for x in calls], dtype=float)
            allc.append(arr)
            ok = arr[:, 0] > 0
            print(f"{name:10s} {c['designation'][:22]:22s} {c['lpoint']} {int(c['departure_index'])}: {n_ga} GA + {len(arr) - n_ga} scan calls, "
                  f"{int(ok.sum())} converged; failing {arr[~ok, 2].sum():.1f} s (mean {arr[~ok, 1].mean() if (~ok).any() else 0:.1f} it), "
                  f"converging {arr[ok, 2].sum():.1f} s (mean {arr[ok, 1].mean() if ok.any() else 0:.1f} it); "
                  f"first converged generation {first}; one-impulse scan finds it: {one}", flush=True)
    search.solve_fixed = orig
    A = np.vstack(allc)
    ok = A[:, 0] > 0
    if ok.any():
        print("converging-call iterations, percentiles 50/90/99/100:", np.percentile(A[ok, 1], [50, 90, 99, 100]))
    late = (~ok) & (A[:, 1] >= 20)
    print(f"failing calls at >= 20 iterations: {int(late.sum())} of {int((~ok).sum())}, "
          f"{A[late, 2].sum() / A[:, 2].sum():.2f} of all corrector time")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
