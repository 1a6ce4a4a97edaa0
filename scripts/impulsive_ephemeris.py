"""Rule `impulsive_ephemeris_batch`: ephemeris-model flybys for one batch of feasible CR3BP candidates."""
from neoflyby.ingest.stage import batch_interleaved
from neoflyby.impulsive import stage
from neoflyby.io import provenance, read_meta, read_parquet, write_parquet
from neoflyby.runlog import rule_logging

sm = snakemake  # noqa: F821
p = sm.params
with rule_logging(sm.log[0], f"impulsive_ephemeris_batch {p.batch}") as log:
    cr = read_parquet(sm.input.cr3bp)
    feas = cr[cr["feasible"]].sort_values(stage.KEY).reset_index(drop=True)
    part = feas.iloc[batch_interleaved(len(feas), p.n_batches, p.batch)]
    dep = read_parquet(sm.input.departures)
    eph = read_parquet(sm.input.ephemerides)
    eph = eph[eph["designation"].isin(set(part["designation"]))]
    log.info("read %s: %d feasible CR3BP candidates in batch %d/%d", sm.input.cr3bp, len(part), p.batch, p.n_batches)
    out = stage.design_ephemeris(part, dep, eph, dict(p.settings), dict(p.model))
    n_ok = int(out["feasible"].sum()) if len(out) else 0
    for reason, n in out.loc[~out["feasible"], "reason"].value_counts().items():
        log.info("infeasible: %d x %s", n, reason)
    log.info("%d of %d CR3BP solutions survive in the ephemeris model", n_ok, len(out))
    cfg = {"settings": dict(p.settings), "model": dict(p.model), "upstream": read_meta(sm.input.cr3bp).get("config")}
    write_parquet(out, sm.output[0], provenance("impulsive_ephemeris", cfg, read_meta(sm.input.cr3bp).get("inputs", {}),
                                                counts={"candidates": len(out), "feasible": n_ok},
                                                batch=p.batch, n_batches=p.n_batches))
    log.info("wrote %s", sm.output[0])
