"""Rule `close_approaches_batch`: Earth encounters of one catalogue batch."""
import numba

from neoflyby.ingest import rules
from neoflyby.ingest.rulectx import Services
from neoflyby.io import read_parquet, write_artifact
from neoflyby.runlog import rule_logging
from neoflyby.sharding import batch_slice

sm = snakemake  # noqa: F821
p = sm.params
with rule_logging(sm.log[0], f"close_approaches_batch {p.batch}") as log:
    numba.set_num_threads(sm.threads)
    cat = read_parquet(sm.input.catalog)
    part = cat.iloc[batch_slice(len(cat), p.n_batches, p.batch)]
    log.info("read %s: %d orbits in batch %d/%d", sm.input.catalog, len(part), p.batch, p.n_batches)
    window = (p.start_utc, p.end_utc)
    ca, ext, failed, xcheck = rules.close_approach_batch(part, Services.of(p), window, p.dist_max_au, p.propagator,
                                                         p.albedo_default)
    shard = {"batch": p.batch, "n_batches": p.n_batches}
    if xcheck is not None:
        xc, ident, counts = xcheck
        write_artifact(sm.output.crosscheck, "cad_crosscheck", xc, {"dist_max_au": p.dist_max_au, "window": window},
                       {"cneos_cad": ident}, counts=counts, **shard)
    log.info("found %d encounters below %.3f au; %d propagations failed", len(ca), p.dist_max_au, len(failed))
    cfg = {k: getattr(p, k) for k in ("start_utc", "end_utc", "dist_max_au", "propagator", "source")}
    write_artifact(sm.output.ca, "close_approaches", ca, cfg, {"catalog": sm.input.catalog, **ext},
                   counts={"orbits": len(part), "encounters": len(ca), "failed": len(failed)}, failed=failed, **shard)
    log.info("wrote %s", sm.output.ca)
