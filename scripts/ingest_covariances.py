"""Rule `covariances_batch`: a priori covariance of each target at each encounter, one batch."""
import numba

from neoflyby.sharding import batch_slice
from neoflyby.ingest import live, stage as ingest
from neoflyby.ingest.rulectx import de421_identity, model_context
from neoflyby.io import provenance, read_meta, read_parquet, write_parquet
from neoflyby.runlog import rule_logging

sm = snakemake  # noqa: F821
p = sm.params
with rule_logging(sm.log[0], f"covariances_batch {p.batch}") as log:
    numba.set_num_threads(sm.threads)
    targets = read_parquet(sm.input.targets)
    part = targets.iloc[batch_slice(len(targets), p.n_batches, p.batch)]
    cat = read_parquet(sm.input.catalog)
    log.info("read %s: %d encounters in batch %d/%d", sm.input.targets, len(part), p.batch, p.n_batches)
    ctx = model_context(p.propagator)
    s = p.settings
    if s["source"] != "modelled":
        # a service's covariance (SBDB, NEOCC, NEODyS), converted and mapped to each encounter
        def modelled(rows):
            return ingest.covariances(rows, cat, ctx, s["n_sim_obs"], s["min_elongation_deg"], s["default_rms_arcsec"],
                                      s["prior_sigma_pos_au"], s["prior_sigma_vel_kms"])

        cov, ident = live.service_covariances(s["source"], part, ctx, p.cache_dir, p.timeout_s, retries=p.retries,
                                              log=log, answer_files=list(p.sbdb_answer_files),
                                              fallback=modelled if s["fallback_modelled"] else None)
        inputs = {s["source"]: ident}
    else:
        cov = ingest.covariances(part, cat, ctx, s["n_sim_obs"], s["min_elongation_deg"], s["default_rms_arcsec"],
                                 s["prior_sigma_pos_au"], s["prior_sigma_vel_kms"])
        inputs = {**read_meta(sm.input.targets).get("inputs", {}), "de421": de421_identity()}
    log.info("computed %d covariances; median 3-sigma position %.0f km", len(cov),
             cov["sigma3_pos_km"].median() if len(cov) else float("nan"))
    cfg = {"settings": dict(p.settings), "propagator": p.propagator, "source": p.source}
    meta = provenance("covariances", cfg, inputs,
                      counts={"encounters": len(part), "covariances": len(cov)}, batch=p.batch, n_batches=p.n_batches)
    write_parquet(cov, sm.output[0], meta)
    log.info("wrote %s", sm.output[0])
