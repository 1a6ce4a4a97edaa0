"""Benchmark: the tours MOID census (rule ``initial_orbits``) with the annulus bound alone and with the
per-orbit bound after it, on the run's tour population (``results/tours/catalog.parquet``) against the
configured initial-orbit grid.

Prints, per variant: wall time, pairs computed, the count of pairs below the threshold and whether the
per-orbit counts are identical between the variants (they must be: the bounds only skip pairs above the
threshold). ``--stride k`` takes every k-th asteroid; the full catalogue is ``--stride 1``.

    python tests/benchmarks/bench_census.py --results results [--config config/config.yaml] [--stride 4]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import yaml


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--results", type=Path, default=Path("results"))
    ap.add_argument("--config", type=Path, default=Path("config/config.yaml"))
    ap.add_argument("--stride", type=int, default=4)
    ap.add_argument("--threads", type=int, default=None, help="numba threads (default: all)")
    a = ap.parse_args()
    import numba

    from neoflyby.io import read_parquet
    from neoflyby.tours import initial_orbits as iog

    if a.threads:
        numba.set_num_threads(a.threads)
    g = yaml.safe_load(a.config.read_text())["tours"]["initial_orbits"]
    cat = read_parquet(a.results / "tours" / "catalog.parquet")
    el = cat[["a_au", "e", "i_deg", "node_deg", "peri_deg"]].to_numpy()[:: a.stride]
    rp, ra, w, aa, e = iog.grid(g["r_min_au"], g["r_max_au"], g["r_step_au"], g["argp_step_deg"])
    iog.census(iog.IOGrid(rp[:5], ra[:5], w[:5], aa[:5], e[:5]), el[:20], g["moid_max_au"], g["moid_grid"])  # compile
    print(f"{len(rp)} initial orbits x {len(el)} asteroids (stride {a.stride}), {numba.get_num_threads()} threads")
    counts = {}
    for name, orbit in (("annulus bound", False), ("annulus + per-orbit bound", True)):
        t0 = time.perf_counter()
        D, n = iog.census(iog.IOGrid(rp, ra, w, aa, e), el, g["moid_max_au"], g["moid_grid"], orbit_bound=orbit)
        dt = time.perf_counter() - t0
        below = np.nan_to_num(D, nan=np.inf) < g["moid_max_au"]
        counts[name] = below.sum(axis=1)
        print(f"  {name:26s}: {dt:7.1f} s, {n:,} of {D.size:,} pairs computed, {int(below.sum()):,} below "
              f"{g['moid_max_au']} au", flush=True)
    a_, b_ = counts.values()
    print(f"per-orbit counts identical: {bool(np.array_equal(a_, b_))}")


if __name__ == "__main__":
    main()
