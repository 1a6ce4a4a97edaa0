"""Benchmark: close-approach stage over the whole catalogue, and a scipy baseline.

Prints: wall time and asteroid-years per second for the compiled propagator
(numba threads = --threads) over every catalogue orbit through the window;
the same figure for a straightforward baseline - scipy solve_ivp(DOP853),
a numpy right-hand side calling SPICE for every perturber at every
evaluation, range-rate events - on a random sample; their ratio; and how
many baseline encounters the compiled run reproduces.

    python tests/benchmarks/bench_close_approaches.py [--threads 2] [--sample 50] [--limit N]
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np

warnings.filterwarnings("ignore")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--sample", type=int, default=50)
    ap.add_argument("--limit", type=int, default=0, help="only the first N orbits (0: all)")
    ap.add_argument("--rtol", type=float, default=1e-11)
    a = ap.parse_args()

    import numba
    import spiceypy as sp
    from scipy.integrate import solve_ivp

    from neoflyby import timescales as ts
    from neoflyby.ingest.encounters import find_encounters
    from neoflyby.ingest.mpc import parse_catalog
    from neoflyby.ingest.stage import epoch_states
    from neoflyby.config import load_config
    from neoflyby.constants import AU_KM, C_KMS, GM_KM3_S2, GM_SUN
    from neoflyby.dynamics import nbody
    from neoflyby.ephem import de421

    cfg = load_config()
    cat, _ = parse_catalog(cfg["data"]["catalog_path"])
    if a.limit:
        cat = cat.iloc[: a.limit]
    et0, S = epoch_states(cat)
    w0, w1 = ts.jd_to_et(ts.utc_to_tdb_jd([cfg["window"]["start_utc"], cfg["window"]["end_utc"]]))
    years = (w1 - w0) / (365.25 * 86400)
    ctx = nbody.make_context(bodies=cfg["propagator"]["bodies"], gr=cfg["propagator"]["gr"])
    dmax = cfg["close_approaches"]["dist_max_au"] * AU_KM
    numba.set_num_threads(a.threads)
    find_encounters(ctx, et0[:2], S[:2], w0, w1, dmax, rtol=a.rtol)  # compile / load cache
    t = time.perf_counter()
    r = find_encounters(ctx, et0, S, w0, w1, dmax, rtol=a.rtol)
    dt = time.perf_counter() - t
    rate = len(cat) * years / dt
    print(f"compiled: {len(cat)} orbits x {years:.2f} yr on {a.threads} threads: {dt:.1f} s, "
          f"{rate:.0f} asteroid-years/s, {r['et_s'].size} encounters < {cfg['close_approaches']['dist_max_au']} au, "
          f"failures {int((r['status'] != 0).sum())}")

    # --- baseline: scipy DOP853 + SPICE per evaluation, on a sample
    sp.furnsh(str(de421.kernel_path()))
    codes = nbody.resolve_bodies(cfg["propagator"]["bodies"])
    gms = np.array([GM_KM3_S2[int(c)] for c in codes])
    names = [str(int(c)) for c in codes]

    def acc(t, y):
        r_ = y[:3]
        a_ = -GM_SUN * r_ / np.linalg.norm(r_) ** 3
        for nm, g in zip(names, gms):
            p, _ = sp.spkpos(nm, t, "ECLIPJ2000", "NONE", "10")
            p = np.array(p)
            d = r_ - p
            a_ += -g * d / np.linalg.norm(d) ** 3 - g * p / np.linalg.norm(p) ** 3
        if cfg["propagator"]["gr"]:
            v = y[3:]
            rn = np.linalg.norm(r_)
            a_ += GM_SUN / (C_KMS**2 * rn**3) * ((4 * GM_SUN / rn - v @ v) * r_ + 4 * (r_ @ v) * v)
        return np.concatenate([y[3:], a_])

    def rr(t, y):
        e, _ = sp.spkgeo(399, t, "ECLIPJ2000", 10)
        return float(np.dot(y[:3] - e[:3], y[3:] - e[3:]))

    rr.direction = 1.0
    ATOL = np.array([1e-4] * 3 + [1e-10] * 3)  # same per-component tolerances as the compiled run
    rng = np.random.default_rng(0)
    idx = rng.choice(len(cat), size=min(a.sample, len(cat)), replace=False)
    t = time.perf_counter()
    base = []
    for i in idx:
        for t_end in (w0, w1):
            sol = solve_ivp(acc, (et0[i], t_end), S[i], method="DOP853", rtol=a.rtol, atol=ATOL, events=rr)
            for te, ye in zip(sol.t_events[0], sol.y_events[0]):
                e, _ = sp.spkgeo(399, te, "ECLIPJ2000", 10)
                d = np.linalg.norm(ye[:3] - np.array(e[:3]))
                if d < dmax:
                    base.append((i, te, d))
    dtb = time.perf_counter() - t
    rate_b = len(idx) * years / dtb
    print(f"baseline (scipy solve_ivp DOP853, SPICE per evaluation): {len(idx)} orbits in {dtb:.1f} s, "
          f"{rate_b:.2f} asteroid-years/s")
    print(f"speed-up compiled/baseline per core: {rate / a.threads / rate_b:.0f}x "
          f"(compiled on {a.threads} threads: {rate / rate_b:.0f}x)")
    pos = {i: k for k, i in enumerate(range(len(cat)))}
    matched, worst = 0, 0.0
    for i, te, d in base:
        sel = np.nonzero(r["index"] == pos[i])[0]
        if sel.size:
            k = sel[np.argmin(np.abs(r["et_s"][sel] - te))]
            if abs(r["et_s"][k] - te) < 3600:
                matched += 1
                worst = max(worst, abs(r["dist_km"][k] - d))
    print(f"baseline encounters reproduced: {matched}/{len(base)}, largest distance difference {worst:.3f} km")


if __name__ == "__main__":
    main()
