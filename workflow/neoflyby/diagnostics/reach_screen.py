"""How much margin the reachable-set screen of the CR3BP search leaves, on a finished run.

The screen (:mod:`neoflyby.impulsive.reach`) skips the search of a candidate
whose asteroid track stays more than ``impulsive.reach.factor`` gaps from the
sampled reachable region of its departure point. A feasible flyby's track
passes through the reachable region, so its reach ratio (distance / gap)
should be at most about 1; the screen is safe as long as every feasible row's
ratio stays well below the factor. This script reads the run's reach table
and CR3BP rows and prints

* per L-point: candidates, screened, feasible, and the largest reach ratio of
  a feasible row (the margin is factor / that ratio);
* the feasible rows with the largest ratios;
* for a run made with the screen off (``impulsive.reach.screen: false``;
  every candidate searched), what the screen would have skipped: candidates,
  feasible ones among them (must be 0) and the search time (solve_wall_s) it
  would have saved, at factors 1.5, 2, 3 and 4.

    python -m neoflyby.diagnostics.reach_screen --results results [--config config/config.yaml]

Units: km for distances, seconds for search times; ratios dimensionless.
"""

from __future__ import annotations

import pandas as pd
import yaml

from . import missing, parser
from ..artifacts import locate
from ..config import validate_config
from ..impulsive.stage import KEY, SCREENED, departure_reach
from ..dynamics import models
from ..dynamics.cr3bp import ND, units
from ..impulsive import reach as rs


def main(argv=None) -> int:
    ap = parser(__doc__)
    ap.add_argument("--tail", type=int, default=0, help="further trajectories per departure point (0: skip)")
    a = ap.parse_args(argv)
    R = a.results
    reach_p, cr_p = locate(R, "impulsive_reach"), locate(R, "impulsive_cr3bp")
    if missing("reach_screen", (reach_p, cr_p), "impulsive"):
        return 2
    cfg = validate_config(yaml.safe_load(a.config.read_text()))
    factor = float(cfg["impulsive"]["reach"]["factor"])
    reach = pd.read_parquet(reach_p)
    cr = pd.read_parquet(cr_p)
    cr = cr.drop(columns=[c for c in ("reach_km", "reach_gap_km", "reach_ratio") if c in cr.columns])
    df = cr.merge(reach, on=KEY, how="left", validate="one_to_one")
    if df["reach_ratio"].isna().any():
        print(f"reach_screen: {int(df['reach_ratio'].isna().sum())} CR3BP rows have no reach row", flush=True)
    print(f"configured factor {factor:g}")
    print(f"{'L-point':8s} {'candidates':>10s} {'screened':>9s} {'feasible':>9s} {'max feasible ratio':>19s} {'margin':>7s}")
    for lp, g in df.groupby("lpoint"):
        f = g[g["feasible"]]
        mx = float(f["reach_ratio"].max()) if len(f) else float("nan")
        margin = factor / mx if mx > 0 else float("inf")   # a feasible track through a cloud point: ratio 0
        print(f"{lp:8s} {len(g):10d} {int(g['screened'].sum()):9d} {len(f):9d} {mx:19.3f} {margin:7.1f}")
    f = df[df["feasible"]].sort_values("reach_ratio", ascending=False)
    print("feasible rows with the largest reach ratios:")
    for _, r in f.head(5).iterrows():
        print(f"  {r['designation']:24s} {r['lpoint']} {int(r['departure_index'])}: reach {r['reach_km']:.0f} km, "
              f"gap {r['reach_gap_km']:.0f} km, ratio {r['reach_ratio']:.3f}, dV {r['dv_total_ms']:.2f} m/s")
    searched = df[df["reason"] != SCREENED]
    if len(searched) == len(df):
        print("screen off in this run - what each factor would have skipped:")
        for k in (1.5, 2.0, 3.0, 4.0):
            s = df[df["reach_ratio"] > k]
            print(f"  factor {k:3.1f}: {len(s)} of {len(df)} candidates, {int(s['feasible'].sum())} feasible, "
                  f"{s['solve_wall_s'].sum():.0f} s of {df['solve_wall_s'].sum():.0f} s search time")
    if a.tail > 0:
        _tail(cfg, R, a.tail)
    bad = df[df["feasible"] & df["screened"]]
    if len(bad):
        print(f"reach_screen: {len(bad)} feasible rows are marked screened - the screen is unsafe here")
        return 1
    return 0


def _tail(cfg: dict, R, n: int) -> None:
    """Largest distance of ``n`` further trajectories per departure point from the run's cloud, in gaps."""
    import numpy as np

    p, mu, L = cfg["impulsive"], cfg["cr3bp"]["mu"], cfg["cr3bp"]["length_unit_km"]
    r, u = p["reach"], units(L)
    dv_max, tof_max = p["search_dv_ceiling_ms"] * 1e-3 / u["V_kms"], p["search_tof_ceiling_days"] / u["T_days"]
    grid = np.linspace(0.0, tof_max, int(r["n_t"]))
    ctx = models.make_ctx(params=[mu])
    print(f"tail: {n} further trajectories per departure point (seed stream 'tail')")
    for _, d in pd.read_parquet(locate(R, "departures")).iterrows():
        lp, i = d["lpoint"], int(d["departure_index"])
        s0 = d[ND].to_numpy(dtype=float)
        cl = departure_reach(d, lp, i, p, mu, L, threads=2)
        dv1, t2, dv2 = rs.draw_impulses(n, dv_max, tof_max, np.random.default_rng(rs.departure_seed(p["seed"], lp, i,
                                                                                                     "tail")))
        P = rs.cloud_positions(models.CR3BP, ctx, s0, dv1, t2, dv2, grid, 1e-10, np.full(6, 1e-12))
        dd = cl.tree.query(P[np.all(np.isfinite(P), axis=1)], k=1, workers=2)[0] / cl.gap
        print(f"  {lp} {i}: gap {cl.gap * L:.0f} km; largest distance {dd.max():.3f} gaps; beyond "
              f"{r['factor']:g} gaps: {np.mean(dd > r['factor']):.2e} of the points", flush=True)


if __name__ == "__main__":
    raise SystemExit(main())
