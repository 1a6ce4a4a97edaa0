"""Rule `close_approaches_batch`: Earth encounters of one catalogue batch."""
import numba

from neoflyby.sharding import batch_slice
from neoflyby.ingest import cad, live, stage as ingest
from neoflyby.ingest.rulectx import de421_identity, model_context, window_tdb_jd
from neoflyby.io import provenance, read_meta, read_parquet, write_parquet
from neoflyby.runlog import rule_logging

sm = snakemake  # noqa: F821
p = sm.params
with rule_logging(sm.log[0], f"close_approaches_batch {p.batch}") as log:
    numba.set_num_threads(sm.threads)
    cat = read_parquet(sm.input.catalog)
    part = cat.iloc[batch_slice(len(cat), p.n_batches, p.batch)]
    log.info("read %s: %d orbits in batch %d/%d", sm.input.catalog, len(part), p.batch, p.n_batches)
    start, end = window_tdb_jd(p.start_utc, p.end_utc)
    ctx = model_context(p.propagator)
    if p.source == "live":
        ca, ident = live.CneosClient(p.cache_dir, p.timeout_s, retries=p.retries).close_approaches(
            p.start_utc, p.end_utc, p.dist_max_au, designations=list(part["designation"]))
        # the cross-check only live mode can make: the same orbits propagated by the pipeline
        own, failed = ingest.close_approaches(part, ctx, start, end, p.dist_max_au, p.propagator["rtol"],
                                              albedo_default=p.albedo_default)
        xc, xn = cad.cross_check(own, ca)
        log.info("CNEOS cross-check: %d CNEOS approaches, %d found by the pipeline (median |distance difference| "
                 "%s km), %d missed; %d own approaches without a CNEOS partner", xn["cad_rows"], xn["found"],
                 xn["median_abs_ddist_km"], xn["missed"], xn["own_without_cad"])
        write_parquet(xc, sm.output.crosscheck,
                      provenance("cad_crosscheck", {"dist_max_au": p.dist_max_au, "window": [p.start_utc, p.end_utc]},
                                 {"cneos_cad": ident},
                                 counts={k: xn[k] for k in ("cad_rows", "found", "missed", "own_without_cad")},
                                 batch=p.batch, n_batches=p.n_batches))
        ca = live.attach_catalog_columns(ca, part, p.albedo_default)
        inputs = {"cneos_cad": ident}
    else:
        ca, failed = ingest.close_approaches(part, ctx, start, end, p.dist_max_au, p.propagator["rtol"],
                                             albedo_default=p.albedo_default)
        inputs = {"catalog": read_meta(sm.input.catalog).get("inputs", {}).get("catalog"), "de421": de421_identity()}
    log.info("found %d encounters below %.3f au; %d propagations failed", len(ca), p.dist_max_au, len(failed))
    cfg = {k: getattr(p, k) for k in ("start_utc", "end_utc", "dist_max_au", "propagator", "source")}
    meta = provenance("close_approaches", cfg, inputs,
                      counts={"orbits": len(part), "encounters": len(ca), "failed": len(failed)},
                      failed=failed, batch=p.batch, n_batches=p.n_batches)
    write_parquet(ca, sm.output.ca, meta)
    log.info("wrote %s", sm.output.ca)
