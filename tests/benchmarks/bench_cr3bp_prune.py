"""Benchmark: three-body stage, pruning of all targets, MOID per orbit pair.

Prints wall times for halo + departures + manifolds for both L-points; for
pruning every target of ``results/ingest/`` (run the ingest stage first);
and MOID microseconds per pair (1 thread and --threads) against a
plain-numpy brute-force baseline (a 360 x 360 grid of eccentric anomalies,
the kind of scan a spreadsheet-era script does), with the baseline's error.

    python tests/benchmarks/bench_cr3bp_prune.py [--threads 2] [--pairs 20000]
"""

from __future__ import annotations

import argparse
import time
import warnings
from pathlib import Path

import numpy as np

warnings.filterwarnings("ignore")


def brute_numpy(el1, el2, n=360):
    def curve(el):
        a, e, i, node, peri = el
        cO, sO, cw, sw, ci, si = np.cos(node), np.sin(node), np.cos(peri), np.sin(peri), np.cos(i), np.sin(i)
        P = np.array([cO * cw - sO * sw * ci, sO * cw + cO * sw * ci, sw * si])
        Q = np.array([-cO * sw - sO * cw * ci, -sO * sw + cO * cw * ci, cw * si])
        u = np.linspace(0, 2 * np.pi, n, endpoint=False)
        return np.outer(a * (np.cos(u) - e), P) + np.outer(a * np.sqrt(1 - e * e) * np.sin(u), Q)

    A, B = curve(el1), curve(el2)
    return np.sqrt(np.min(np.sum((A[:, None] - B[None]) ** 2, axis=2)))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--pairs", type=int, default=20000)
    a = ap.parse_args()
    import numba
    import pandas as pd

    from neoflyby.prune import stage as prune
    from neoflyby.ingest.rulectx import window_tdb_jd
    from neoflyby.config import load_config
    from neoflyby.cr3bp import stage
    from neoflyby.moid import moid_many

    cfg = load_config()
    mu, L = cfg["cr3bp"]["mu"], cfg["cr3bp"]["length_unit_km"]
    stage.compute_halos(["L2"], "northern", cfg["halo"]["extents_km"], mu, L, 201)  # load compiled code
    t = time.perf_counter()
    H, S, _ = stage.compute_halos(["L1", "L2"], "northern", cfg["halo"]["extents_km"], mu, L, cfg["halo"]["n_samples"])
    t_h = time.perf_counter() - t
    t = time.perf_counter()
    D = stage.compute_departures(H, "northern", cfg["departures"]["n_points"], L)
    t_d = time.perf_counter() - t
    t = time.perf_counter()
    M = stage.compute_manifolds(D, mu, cfg["manifolds"]["dv_ms"], cfg["manifolds"]["duration_days"],
                                cfg["manifolds"]["sample_days"], L)
    t_m = time.perf_counter() - t
    print(f"halo (L1+L2, both families): {t_h:.2f} s; departures ({len(D)}): {t_d:.2f} s; "
          f"manifolds ({M.groupby(['lpoint', 'departure_index', 'dv_ms']).ngroups}): {t_m:.2f} s")

    res = Path("results/ingest")
    if (res / "targets.parquet").exists():
        tg = pd.read_parquet(res / "targets.parquet")
        eph = pd.read_parquet(res / "ephemerides.parquet")
        t = time.perf_counter()
        cand, pairs = prune.prune(tg, eph, M, stage.units(L)["T_days"], cfg["prune"]["threshold_au"],
                                  window_tdb_jd(cfg["window"]["start_utc"], cfg["window"]["end_utc"]))
        dt = time.perf_counter() - t
        print(f"pruning: {len(tg)} target encounters x {M.groupby(['lpoint', 'departure_index']).ngroups} manifolds "
              f"in {dt:.1f} s ({dt / len(tg) * 1000:.1f} ms per encounter, 1 core); {len(cand)} candidate rows")
    else:
        print("pruning: skipped (run `snakemake --cores 2 results/ingest/ephemerides.parquet` first)")

    rng = np.random.default_rng(0)
    m = a.pairs
    el1 = np.column_stack([rng.uniform(0.8, 1.2, m), rng.uniform(0, 0.2, m), np.zeros(m), np.zeros(m),
                           rng.uniform(0, 2 * np.pi, m)])
    el2 = np.column_stack([rng.uniform(0.6, 3, m), rng.uniform(0, 0.8, m), rng.uniform(0, 0.6, m),
                           rng.uniform(0, 2 * np.pi, m), rng.uniform(0, 2 * np.pi, m)])
    moid_many(el1[:4], el2[:4], cfg["prune"]["moid_grid"])
    numba.set_num_threads(1)
    t = time.perf_counter()
    got, _ = moid_many(el1, el2, cfg["prune"]["moid_grid"])
    us1 = (time.perf_counter() - t) / m * 1e6
    numba.set_num_threads(a.threads)
    t = time.perf_counter()
    moid_many(el1, el2, cfg["prune"]["moid_grid"])
    usn = (time.perf_counter() - t) / m * 1e6
    nb = 200
    t = time.perf_counter()
    base = np.array([brute_numpy(el1[k], el2[k]) for k in range(nb)])
    usb = (time.perf_counter() - t) / nb * 1e6
    err = base - got[:nb]
    print(f"MOID: {us1:.1f} us/pair on 1 thread, {usn:.1f} us/pair on {a.threads} threads; numpy 360x360 brute "
          f"force {usb:.0f} us/pair ({usb / us1:.0f}x slower per core), and its error vs ours: "
          f"median {np.median(err):.1e} au, max {err.max():.1e} au (never below ours: {bool((err >= -1e-12).all())})")


if __name__ == "__main__":
    main()
