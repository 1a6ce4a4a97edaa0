"""Rule `ephemerides_batch`: target states around their encounters, one batch."""
import numba

from neoflyby.ingest import rules
from neoflyby.ingest.rulectx import Services
from neoflyby.io import read_parquet, write_artifact
from neoflyby.runlog import rule_logging
from neoflyby.sharding import batch_slice

sm = snakemake  # noqa: F821
p = sm.params
with rule_logging(sm.log[0], f"ephemerides_batch {p.batch}") as log:
    numba.set_num_threads(sm.threads)
    targets = read_parquet(sm.input.targets)
    part = targets.iloc[batch_slice(len(targets), p.n_batches, p.batch)]
    log.info("read %s: %d encounters in batch %d/%d", sm.input.targets, len(part), p.batch, p.n_batches)
    eph, ext = rules.ephemeris_batch(part, read_parquet(sm.input.catalog), Services.of(p), p.half_window_days,
                                     p.step_hours, p.propagator)
    log.info("sampled %d states", len(eph))
    cfg = {k: getattr(p, k) for k in ("half_window_days", "step_hours", "propagator", "source")}
    write_artifact(sm.output[0], "ephemerides", eph, cfg, {"targets": sm.input.targets, "catalog": sm.input.catalog,
                                                           **ext},
                   counts={"encounters": len(part), "states": len(eph)}, batch=p.batch, n_batches=p.n_batches)
    log.info("wrote %s", sm.output[0])
