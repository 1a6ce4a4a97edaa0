"""Rule `ephemerides_batch`: target states around their encounters, one batch."""
import numba

from neoflyby.sharding import batch_slice
from neoflyby.ingest import live, stage as ingest
from neoflyby.ingest.rulectx import de421_identity, model_context
from neoflyby.io import provenance, read_meta, read_parquet, write_parquet
from neoflyby.runlog import rule_logging

sm = snakemake  # noqa: F821
p = sm.params
with rule_logging(sm.log[0], f"ephemerides_batch {p.batch}") as log:
    numba.set_num_threads(sm.threads)
    targets = read_parquet(sm.input.targets)
    part = targets.iloc[batch_slice(len(targets), p.n_batches, p.batch)]
    cat = read_parquet(sm.input.catalog)
    log.info("read %s: %d encounters in batch %d/%d", sm.input.targets, len(part), p.batch, p.n_batches)
    if p.source == "live":
        eph, ident = live.HorizonsClient(p.cache_dir, p.timeout_s, retries=p.retries).encounter_vectors(
            part, p.half_window_days, p.step_hours)
        inputs = {"horizons": ident}
    else:
        eph = ingest.ephemerides(part, cat, model_context(p.propagator), p.half_window_days, p.step_hours,
                                 p.propagator["rtol"])
        inputs = {**read_meta(sm.input.targets).get("inputs", {}), "de421": de421_identity()}
    log.info("sampled %d states", len(eph))
    cfg = {k: getattr(p, k) for k in ("half_window_days", "step_hours", "propagator", "source")}
    meta = provenance("ephemerides", cfg, inputs,
                      counts={"encounters": len(part), "states": len(eph)}, batch=p.batch, n_batches=p.n_batches)
    write_parquet(eph, sm.output[0], meta)
    log.info("wrote %s", sm.output[0])
