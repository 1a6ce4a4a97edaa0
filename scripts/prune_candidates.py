"""Rule `prune`: (asteroid, L-point, departure point) candidates near the manifolds, with Earth MOIDs."""
import numpy as np

from neoflyby.prune import stage as prune
from neoflyby.ingest.rulectx import window_tdb_jd
from neoflyby.dynamics.cr3bp import units
from neoflyby.io import provenance, read_meta, read_parquet, write_parquet
from neoflyby.runlog import rule_logging

sm = snakemake  # noqa: F821
p = sm.params
with rule_logging(sm.log[0], "prune") as log:
    targets = read_parquet(sm.input.targets)
    eph = read_parquet(sm.input.ephemerides)
    man = read_parquet(sm.input.manifolds)
    cat = read_parquet(sm.input.catalog)
    log.info("read %d target encounters, %d ephemeris states, %d manifold samples", len(targets), len(eph), len(man))
    win = window_tdb_jd(p.start_utc, p.end_utc)
    cand, pairs = prune.prune(targets, eph, man, units(p.length_unit_km)["T_days"], p.threshold_au, win)
    # Earth MOID of every target (catalogue elements at their epoch vs the geocentre's osculating orbit, as SBDB)
    uniq = cat[cat["designation"].isin(targets["designation"].unique())].reset_index(drop=True)
    moid, flag = prune.earth_moid(uniq, p.moid_grid)
    mo = dict(zip(uniq["designation"], moid))
    fl = dict(zip(uniq["designation"], flag))
    for df in (cand, pairs):
        df["moid_earth_au"] = df["designation"].map(mo)
        df["moid_flag"] = df["designation"].map(fl).astype("int64")
    for lp, g in cand.groupby("lpoint"):
        log.info("%s: %d candidate rows, %d asteroids, %d encounters", lp, len(g), g["designation"].nunique(),
                 len(g.drop_duplicates(["designation", "ca_tdb_jd"])))
    log.info("Earth MOID flags: %s", dict(zip(*np.unique(flag, return_counts=True))))
    cfg = {"threshold_au": p.threshold_au, "moid_grid": p.moid_grid, "window": [p.start_utc, p.end_utc],
           "upstream": {"targets": read_meta(sm.input.targets).get("config"),
                        "manifolds": read_meta(sm.input.manifolds).get("config")}}
    counts = {"pairs": len(pairs), "candidates": len(cand),
              "candidate_asteroids": {lp: int(g["designation"].nunique()) for lp, g in cand.groupby("lpoint")}}
    write_parquet(cand, sm.output.candidates, provenance("candidates", cfg, read_meta(sm.input.targets).get("inputs", {}),
                                                         counts=counts))
    write_parquet(pairs, sm.output.all_pairs, provenance("prune_all_pairs", cfg, {}, counts=counts))
    log.info("wrote %s and %s", sm.output.candidates, sm.output.all_pairs)
