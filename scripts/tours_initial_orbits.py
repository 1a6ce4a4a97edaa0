"""Rule `initial_orbits`: MOID census of the grid of initial orbits (study 03 §3.1)."""
import time

import numba
import numpy as np
import pandas as pd

from neoflyby.io import provenance, read_meta, read_parquet, write_parquet
from neoflyby.runlog import Progress, rule_logging
from neoflyby.tours import initial_orbits as iog

sm = snakemake  # noqa: F821
p = sm.params
g = p.grid
with rule_logging(sm.log[0], "initial_orbits") as log:
    numba.set_num_threads(sm.threads)
    cat = read_parquet(sm.input.catalog)
    rp, ra, w, a, e = iog.grid(g["r_min_au"], g["r_max_au"], g["r_step_au"], g["argp_step_deg"])
    log.info("%d initial orbits x %d asteroids (D < %.0f m)", len(rp), len(cat), p.diameter_max_m)
    el = cat[["a_au", "e", "i_deg", "node_deg", "peri_deg"]].to_numpy()
    t0 = time.perf_counter()
    prog = Progress(log, len(el), "MOID census (asteroids)")
    D, n_computed = iog.census(rp, ra, w, a, e, el, g["moid_max_au"], g["moid_grid"], progress=prog.update)
    dt = time.perf_counter() - t0
    below = np.nan_to_num(D, nan=np.inf) < g["moid_max_au"]
    log.info("MOID census: %d of %d pairs computed (the rest bounded above %.3f au) in %.1f s",
             n_computed, D.size, g["moid_max_au"], dt)
    rank, union = iog.top_pairs(rp, ra, below, g["n_top_pairs"])
    io = pd.DataFrame({"initial_orbit_id": np.arange(len(rp)), "rp_au": rp, "ra_au": ra, "argp_deg": w,
                       "a_au": a, "e": e, "n_moid_lt_001": below.sum(axis=1),
                       "n_pairs_computed": np.isfinite(D).sum(axis=1), "pair_rank": rank,
                       "pair_union_lt_001": union, "top_pair": rank <= g["n_top_pairs"]})
    i_idx, j_idx = np.nonzero(below)
    pairs = pd.DataFrame({"initial_orbit_id": i_idx, "designation": cat["designation"].to_numpy()[j_idx],
                          "moid_au": D[i_idx, j_idx]})
    top = io[io.top_pair].groupby(["rp_au", "ra_au"])["pair_union_lt_001"].first().sort_values(ascending=False)
    for (r1, r2), n in top.items():
        log.info("top pair rp %.2f ra %.2f au: %d asteroids with MOID < %.3f au from at least one IO", r1, r2, n,
                 g["moid_max_au"])
    up = read_meta(sm.input.catalog)
    counts = {"orbits": len(rp), "asteroids": len(cat), "pairs": int(D.size), "pairs_computed": n_computed,
              "asteroids_below_any": int(below.any(axis=0).sum()), "census_seconds": round(dt, 2)}
    cfg = {"grid": dict(g), "upstream": up.get("config")}
    write_parquet(io, sm.output.orbits, provenance("initial_orbits", cfg, up.get("inputs", {}), counts=counts))
    write_parquet(pairs, sm.output.pairs, provenance("moid_pairs", cfg, up.get("inputs", {}), counts=counts))
    log.info("wrote %s, %s (%d pairs below threshold)", sm.output.orbits, sm.output.pairs, len(pairs))
