"""Rule `covariances_batch`: a priori covariance of each target at each encounter, one batch."""
import numba

from neoflyby.ingest import rules
from neoflyby.ingest.rulectx import Services
from neoflyby.io import read_parquet, write_artifact
from neoflyby.runlog import rule_logging
from neoflyby.sharding import batch_slice

sm = snakemake  # noqa: F821
p = sm.params
with rule_logging(sm.log[0], f"covariances_batch {p.batch}") as log:
    numba.set_num_threads(sm.threads)
    targets = read_parquet(sm.input.targets)
    part = targets.iloc[batch_slice(len(targets), p.n_batches, p.batch)]
    log.info("read %s: %d encounters in batch %d/%d", sm.input.targets, len(part), p.batch, p.n_batches)
    srv = Services.of(p, answers=True)
    cov, ext = rules.covariance_batch(part, read_parquet(sm.input.catalog), srv, dict(p.settings), p.propagator)
    log.info("computed %d covariances; median 3-sigma position %.0f km", len(cov),
             cov["sigma3_pos_km"].median() if len(cov) else float("nan"))
    cfg = {"settings": dict(p.settings), "propagator": p.propagator, "source": p.source}
    write_artifact(sm.output[0], "covariances", cov, cfg, {"targets": sm.input.targets, "catalog": sm.input.catalog,
                                                           **ext},
                   counts={"encounters": len(part), "covariances": len(cov)}, batch=p.batch, n_batches=p.n_batches)
    log.info("wrote %s", sm.output[0])
