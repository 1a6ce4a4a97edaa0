"""Rule `prune`: (asteroid, L-point, departure point) candidates near the manifolds, with Earth MOIDs."""
import numpy as np

from neoflyby.dynamics.cr3bp import units
from neoflyby.ingest.rulectx import window_tdb_jd
from neoflyby.io import read_parquet, write_artifact
from neoflyby.prune import stage as prune
from neoflyby.runlog import rule_logging

sm = snakemake  # noqa: F821
p = sm.params
with rule_logging(sm.log[0], "prune") as log:
    targets, eph, man = (read_parquet(f) for f in (sm.input.targets, sm.input.ephemerides, sm.input.manifolds))
    log.info("read %d target encounters, %d ephemeris states, %d manifold samples", len(targets), len(eph), len(man))
    win = window_tdb_jd(p.start_utc, p.end_utc)
    cand, pairs = prune.prune(targets, eph, man, units(p.length_unit_km)["T_days"], p.threshold_au, win)
    flag = prune.with_earth_moids((cand, pairs), targets, read_parquet(sm.input.catalog), p.moid_grid)
    for lp, g in cand.groupby("lpoint"):
        log.info("%s: %d candidate rows, %d asteroids, %d encounters", lp, len(g), g["designation"].nunique(),
                 len(g.drop_duplicates(["designation", "ca_tdb_jd"])))
    log.info("Earth MOID flags: %s", dict(zip(*np.unique(flag, return_counts=True))))
    cfg = {"threshold_au": p.threshold_au, "moid_grid": p.moid_grid, "window": [p.start_utc, p.end_utc]}
    counts = {"pairs": len(pairs), "candidates": len(cand),
              "candidate_asteroids": {lp: int(g["designation"].nunique()) for lp, g in cand.groupby("lpoint")}}
    inputs = {k: getattr(sm.input, k) for k in ("targets", "ephemerides", "manifolds", "catalog")}
    write_artifact(sm.output.candidates, "candidates", cand, cfg, inputs, counts=counts)
    write_artifact(sm.output.all_pairs, "prune_all_pairs", pairs, cfg, inputs, counts=counts)
    log.info("wrote %s and %s", sm.output.candidates, sm.output.all_pairs)
