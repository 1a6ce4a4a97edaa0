"""Miss rate of the CR3BP impulsive design search (study 01 section 4.1) against a much wider search.

The stage (``neoflyby.impulsive.search.design``) declares a candidate
infeasible when its NSGA-II + corrector search (``impulsive.ga_pop_size`` x
``ga_n_gen`` corrector calls), the one-impulse scan and the polish find no
flyby within 80 m/s and 150 days. This script takes a seeded random sample
of such candidates (plus every candidate of the asteroids named with
``--asteroids``) from a finished run and searches each again, much harder:

1. NSGA-II with ``--budget`` times the stage's evaluations (population x2,
   generations x budget/2) and another seed;
2. one impulse, multi-start: |dv1| from 2 to 80 m/s every 2 m/s, each from
   the unstable direction and from four directions tilted by ``--tilt-rad``
   in elevation and azimuth;
3. two impulses on a grid: t_dv2 in {0.1, 0.3, 0.5, 0.7, 0.9} x TOF_max,
   |dv1| in {5, 20, 40, 60} m/s, |dv2| in {5, 15, 30} m/s (sum <= 80),
   each corrector started from the unstable direction.

Every solution found is re-propagated independently (as the stage does) and
counts only if it passes within ``impulsive.miss_max_km`` with dV <= 80 m/s
and TOF <= 150 d. The miss rate is (sampled infeasible candidates found
feasible) / (sampled candidates); on the rows the stage found feasible
(``--feasible N`` of them) it also reports whether the wide search finds a
cheaper dV.

    python -m neoflyby.diagnostics.search_completeness --results results --sample 100 [--budget 10]
        [--asteroids "2017 XC62" ...] [--feasible 20] [--csv out.csv] [--screened]

With ``--screened`` the sample is drawn from the candidates the reach screen
skipped: the wide search must find none of them feasible.

Units: m/s for dV, days for TOF; CR3BP non-dimensional synodic inside.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from ..artifacts import locate
from . import missing, parser
from ..config import validate_config
from ..dynamics.cr3bp import units
from ..flyby_problem import FlybyProblem, reprop_miss_cr3bp
from ..impulsive import corrector as dc, search
from ..interpolation import hermite
from ..io import read_parquet
from ..seeds import candidate_seed
from ..design_rows import SCREENED


def wide_search(st, p: dict, budget: int, seed: int, tilt: float):
    """Best converged Solution over the three searches (or None) and the number of corrector calls."""
    best, calls, found = None, 0, {}

    def keep(sol, how):
        nonlocal best
        if sol is not None and sol.ok and sol.total_ms <= st.dv_max_ms:
            found[how] = min(found.get(how, np.inf), sol.total_ms)
            if best is None or sol.total_ms < best.total_ms:
                best = sol

    ga, n, _ = search.ga_search(st, 2 * p["ga_pop_size"], max(1, p["ga_n_gen"] * budget // 2), seed)
    calls += n
    keep(ga, "ga")
    e0, th0 = dc.angles_of(st.v_unstable)
    starts = [(e0, th0), (e0 + tilt, th0), (e0 - tilt, th0), (e0, th0 + tilt), (e0, th0 - tilt)]
    for m in np.arange(2.0, st.dv_max_ms + 1e-9, 2.0):
        for e, th in starts:
            calls += 1
            keep(search.solve_fixed(st, float(m), False, 0.0, 0.0, guess=(e, th, 0.0, 0.0, st.tof_max)),
                 "one-impulse" if (e, th) == (e0, th0) else "one-impulse tilted")
    for f in (0.1, 0.3, 0.5, 0.7, 0.9):
        for m1 in (5.0, 20.0, 40.0, 60.0):
            for m2 in (5.0, 15.0, 30.0):
                if m1 + m2 <= st.dv_max_ms:
                    calls += 1
                    keep(search.solve_fixed(st, m1, True, f * st.tof_max, m2), "two-impulse grid")
    if best is not None and p.get("polish", True):
        pol = search.polish(st, best)
        if pol is not None and pol.total_ms < best.total_ms:
            best = pol
    return best, calls, found


def verify(st, sol, mu, L, miss_max_km, tof_max_days, T_days) -> bool:
    P, _ = hermite(st.ast_t, st.ast_X, st.ast_V, sol.t_enc)
    _, miss = reprop_miss_cr3bp(st.s0, sol.dv1, sol.t2, sol.dv2, sol.tof, mu, P)
    return miss * L < miss_max_km and sol.tof * T_days <= tof_max_days + 1e-6 and sol.total_ms <= st.dv_max_ms + 1e-9


def main(argv=None) -> int:
    ap = parser(__doc__)
    ap.add_argument("--sample", type=int, default=100, help="infeasible candidates drawn at random (seeded)")
    ap.add_argument("--seed", type=int, default=13, help="seed of the sample and of the wide GA")
    ap.add_argument("--budget", type=int, default=10, help="GA evaluations as a multiple of the stage's")
    ap.add_argument("--tilt-rad", type=float, default=0.2)
    ap.add_argument("--asteroids", nargs="*", default=[], help="also every candidate of these designations")
    ap.add_argument("--feasible", type=int, default=0, help="also this many feasible rows (dV comparison)")
    ap.add_argument("--csv", type=Path, default=None)
    ap.add_argument("--screened", action="store_true",
                    help="draw the sample from the candidates the reach screen skipped (neoflyby.impulsive.reach)")
    a = ap.parse_args(argv)
    f = locate(a.results, "impulsive_cr3bp")
    if missing("search_completeness", [f], "impulsive_cr3bp"):
        return 2
    cfg = validate_config(yaml.safe_load(a.config.read_text()))   # derives cr3bp.mu
    p, mu, L = cfg["impulsive"], float(cfg["cr3bp"]["mu"]), float(cfg["cr3bp"]["length_unit_km"])
    T_days = units(L)["T_days"]
    cr = read_parquet(f)
    inf = cr[~cr["feasible"]]
    if a.screened:
        inf = inf[inf["reason"] == SCREENED]
        print(f"sample drawn from the {len(inf)} candidates the reach screen skipped")
    rng = np.random.default_rng(a.seed)
    pick = inf.iloc[np.sort(rng.choice(len(inf), size=min(a.sample, len(inf)), replace=False))]
    extra = cr[cr["designation"].isin(a.asteroids) & ~cr.index.isin(pick.index)]
    feas = cr[cr["feasible"]]
    feas = feas.iloc[np.sort(rng.choice(len(feas), size=min(a.feasible, len(feas)), replace=False))] if a.feasible else feas.iloc[:0]
    todo = pd.concat([pick.assign(set="sample"), extra.assign(set="asteroids"), feas.assign(set="feasible")])
    dep = read_parquet(locate(a.results, "departures")).set_index(["lpoint", "departure_index"])
    eph = read_parquet(locate(a.results, "ephemerides"))
    groups = dict(tuple(eph.groupby(["designation", "ca_tdb_jd"], sort=False)))
    rows = []
    t0 = time.perf_counter()
    for k, (_, c) in enumerate(todo.iterrows()):
        d = dep.loc[(c["lpoint"], int(c["departure_index"]))]
        st = search.Setup.from_problem(FlybyProblem.cr3bp(d, groups[(c["designation"], c["ca_tdb_jd"])], mu, L),
                                       p["dv_max_ms"], p["tof_max_days"])
        t1 = time.perf_counter()
        sol, calls, found = wide_search(st, p, a.budget, candidate_seed(p["seed"] + 7919 + a.seed, c), a.tilt_rad)
        ok = sol is not None and verify(st, sol, mu, L, p["miss_max_km"], p["tof_max_days"], T_days)
        rows.append({"set": c["set"], "designation": c["designation"], "ca_tdb_jd": c["ca_tdb_jd"], "lpoint": c["lpoint"],
                     "departure_index": int(c["departure_index"]), "stage_feasible": bool(c["feasible"]),
                     "stage_dv_ms": float(c["dv_total_ms"]) if c["feasible"] else np.nan, "wide_feasible": bool(ok),
                     "wide_dv_ms": float(sol.total_ms) if ok else np.nan, "calls": calls,
                     "found_by": ", ".join(f"{k} {v:.1f}" for k, v in sorted(found.items(), key=lambda kv: kv[1])),
                     "seconds": time.perf_counter() - t1})
        print(f"[{k + 1}/{len(todo)} {time.perf_counter() - t0:.0f} s] {c['set']} {c['designation']} {c['lpoint']} "
              f"dep {int(c['departure_index'])}: stage {'%.1f' % c['dv_total_ms'] if c['feasible'] else 'infeasible'}"
              f", wide {'%.1f m/s' % sol.total_ms if ok else 'infeasible'} ({calls} calls; {rows[-1]['found_by']})",
              flush=True)
    df = pd.DataFrame(rows)
    if a.csv:
        df.to_csv(a.csv, index=False)
    for name, g in df.groupby("set"):
        found = g[~g["stage_feasible"] & g["wide_feasible"]]
        print(f"{name}: {len(g)} candidates, stage feasible {int(g['stage_feasible'].sum())}, wide feasible "
              f"{int(g['wide_feasible'].sum())}, missed by the stage {len(found)} "
              f"({100 * len(found) / max(1, int((~g['stage_feasible']).sum())):.1f} % of its infeasible)")
        both = g[g["stage_feasible"] & g["wide_feasible"]]
        if len(both):
            dd = both["wide_dv_ms"] - both["stage_dv_ms"]
            print(f"  on {len(both)} rows feasible in both: wide minus stage dV median {dd.median():+.2f} m/s, "
                  f"wide cheaper by > 1 m/s in {int((dd < -1).sum())}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
