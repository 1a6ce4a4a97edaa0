"""Benchmark: the tours and mass stage's three heavy kernels on this machine's cores.

1. MOID census of the initial-orbit grid: a sample of ``--asteroids`` catalogue asteroids (D < 500 m) against
   the full default grid (2601 orbits), with the annulus bound and without it; pairs per second and the
   extrapolation to the full catalogue and to 3,000 x 20,000. With ``--logs`` the full census's wall time
   from the initial_orbits rule log is printed as well.
2. Tree search: one initial orbit (rp 1.00, ra 1.10 au, argp 95 deg, the study's IO 4) and ``--dates`` start
   dates with 360 mean anomalies each, on the real catalogue; roots and Lambert legs per second.
3. Mass Monte Carlo: true-flyby-distance runs per second and mass fits per second (9 km/s flyby at 1 km).

    python tests/benchmarks/bench_tours.py [--asteroids 1500] [--dates 2]
"""

from __future__ import annotations

import argparse
import os
import re
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--asteroids", type=int, default=1500)
    ap.add_argument("--dates", type=int, default=2)
    ap.add_argument("--logs", default=str(ROOT / "logs"))
    a = ap.parse_args()
    import numba

    from neoflyby.ingest.mpc import parse_catalog
    from neoflyby.ingest.stage import diameter_m
    from neoflyby.config import load_config
    from neoflyby import timescales as ts
    from neoflyby.mass import dual_flyby as dfm
    from neoflyby.tours import initial_orbits as iog
    from neoflyby.tours import search, sequences_stage as ss

    cfg = load_config()
    p = Path(cfg["data"]["catalog_path"])
    cat, _ = parse_catalog(p if p.is_absolute() else ROOT / p)
    cat = cat[cat.H.notna()].copy()
    cat["diameter_m"] = diameter_m(cat.H.to_numpy(), 0.154)
    cat = cat[cat.diameter_m < 500].reset_index(drop=True)
    print(f"threads: numba {numba.get_num_threads()}, cpus {os.cpu_count()}; population {len(cat)} asteroids")

    # 1. MOID census
    rp, ra, w, aa, e = iog.grid(0.8, 1.2, 0.05, 5.0)
    el = cat[["a_au", "e", "i_deg", "node_deg", "peri_deg"]].to_numpy()
    iog.census(iog.IOGrid(rp[:5], ra[:5], w[:5], aa[:5], e[:5]), el[:20], 0.01, 96)      # compile
    sub = el[np.linspace(0, len(el) - 1, a.asteroids).astype(int)]
    t0 = time.perf_counter()
    D, n_comp = iog.census(iog.IOGrid(rp, ra, w, aa, e), sub, 0.01, 96)
    dt = time.perf_counter() - t0
    pairs = D.size
    print(f"MOID census, bound on : {pairs} pairs ({n_comp} computed) in {dt:.1f} s = {pairs / dt:,.0f} pairs/s; "
          f"full catalogue {len(rp)} x {len(el)}: {dt * len(el) / len(sub) / 60:.1f} min; "
          f"3,000 x 20,000: {dt * 3000 * 20000 / pairs / 60:.1f} min")
    m = max(200, a.asteroids // 5)
    t0 = time.perf_counter()
    D2, _ = iog.census(iog.IOGrid(rp, ra, w, aa, e), sub[:m], 0.01, 96, use_bound=False)
    dt2 = time.perf_counter() - t0
    print(f"MOID census, bound off: {D2.size} pairs in {dt2:.1f} s = {D2.size / dt2:,.0f} pairs/s "
          f"({dt2 / D2.size * 1e6 * numba.get_num_threads():.1f} us per pair per thread)")
    same = np.array_equal(np.nan_to_num(D[:, :m], nan=1.0) < 0.01, D2 < 0.01)
    print(f"counts identical with and without the bound: {same}")
    log = Path(a.logs) / "tours" / "initial_orbits.log"
    if log.exists():
        mm = re.search(r"MOID census: (\d+) of (\d+) pairs computed .* in ([0-9.]+) s", log.read_text())
        if mm:
            print(f"full census in the last pipeline run: {mm.group(2)} pairs, {mm.group(1)} computed, "
                  f"{float(mm.group(3)) / 60:.1f} min")

    # 2. tree search on the study's IO 4
    row = type("IO", (), dict(rp_au=1.0, ra_au=1.1, argp_deg=95.0, a_au=1.05, e=0.1 / 2.1))()
    D4, _ = iog.census(iog.IOGrid(np.array([1.0]), np.array([1.1]), np.array([95.0]), np.array([1.05]), np.array([0.1 / 2.1])),
                       el, 0.01, 96)
    des = cat.designation[np.nan_to_num(D4[0], nan=1.0) < 0.01].tolist()
    start = float(ts.utc_to_tdb_jd("2023-01-01"))
    dates = start + 15.0 * np.arange(a.dates)
    st = search.Settings()
    members = ss.Members(0.01, 50.0, 150.0, 1, 20)
    ss.run(row, cat, des, dates[:1], np.arange(0.0, 360.0, 30.0), st, members)   # compile
    t0 = time.perf_counter()
    df, stats, _ = ss.run(row, cat, des, dates, np.arange(0.0, 360.0, 1.0), st, members)
    dt = time.perf_counter() - t0
    print(f"tree search IO 4 ({len(des)} asteroids with MOID < 0.01 au): {a.dates} dates x 360 M0 in {dt:.1f} s "
          f"({dt / a.dates:.1f} s per date, one core); roots {stats['roots']}, Lambert edges {stats['lambert_edges']}, "
          f"sequences kept {len(df)}, largest {int(df.n_asteroids.max()) if len(df) else 0} asteroids")

    # 3. mass Monte Carlo
    from neoflyby.constants import AU_KM

    r = np.array([AU_KM, 0.0, 0.0])
    v = np.array([2.0, 28.0, 5.0])
    win = dfm.Window()
    rng = np.random.default_rng(0)
    dfm.flyby_distances(dfm.Flyby(r, v, 9.0, 1.0, 1e10), 5.0, 1e-4, win, rng, 3)
    t0 = time.perf_counter()
    n = 200
    dfm.flyby_distances(dfm.Flyby(r, v, 9.0, 1.0, 1e10), 5.0, 1e-4, win, rng, n)
    dt = time.perf_counter() - t0
    print(f"flyby-distance Monte Carlo: {n / dt:.0f} runs/s per core "
          f"(13 masses x 1000 runs x 4 asteroids on 2 cores: {13 * 1000 * 4 / (n / dt) / 2 / 60:.1f} min)")
    grid = dfm.FitGrid(n_refine=3)
    t0 = time.perf_counter()
    est, _ = dfm.estimate(dfm.Flyby(r, v, 9.0, 1.0, 1e10), 0.8, win, grid, rng, 2)
    dt = (time.perf_counter() - t0) / 2
    print(f"mass fit (60 s cadence, 6 days, {grid.n_coarse} + {grid.n_refine} x {grid.n_fine} propagations): "
          f"{dt:.2f} s per fit per core; rel. errors {np.round((est - 1e10) / 1e10, 4)}")


if __name__ == "__main__":
    main()
