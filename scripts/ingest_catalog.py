"""Rule `catalog`: parse the MPC orbit file into results/ingest/catalog.parquet - or, for named targets
(catalog.sbdb_objects, ``neoflyby target``), build it from their JPL SBDB orbit solutions."""
from neoflyby.ingest import mpc, named
from neoflyby.ingest.rulectx import catalog_file
from neoflyby.io import provenance, write_parquet
from neoflyby.runlog import rule_logging

sm = snakemake  # noqa: F821
p = sm.params
with rule_logging(sm.log[0], "catalog") as log:
    cfg = {"max_bad_fraction": p.max_bad_fraction, "source": p.source, "select": list(p.select), "stride": p.stride}
    if p.sbdb_objects:
        df, ident = named.named_catalog(list(p.sbdb_objects), list(p.sbdb_answer_files), p.cache_dir, p.timeout_s,
                                        p.retries)
        for o in ident["objects"]:
            log.info("named target %s: JPL SBDB solution %s, epoch TDB JD %.1f, from %s", o["designation"],
                     o["solution_id"], o["epoch_tdb_jd"], o.get("file") or "the service (cached)")
        cfg.update(sbdb_objects=list(p.sbdb_objects), sbdb_answer_files=list(p.sbdb_answer_files))
        meta = provenance("catalog", cfg, {"sbdb": ident},
                          counts={"records": len(df), "skipped": 0, "kept": len(df), "skipped_by_reason": {},
                                  "header_lines": 0})
        write_parquet(df, sm.output[0], meta)
        log.info("wrote %s: %d named targets", sm.output[0], len(df))
    else:
        path, ident = catalog_file(p.source, p.catalog_path, p.cache_dir, p.timeout_s, p.retries)
        df, bad, info = mpc.parse_catalog_logged(path, p.max_bad_fraction, log)
        n_parsed = len(df)
        if p.select:
            df = mpc.select_asteroids(df, list(p.select))
            log.info("catalog.select keeps %d of %d asteroids", len(df), n_parsed)
        if p.stride > 1:
            n_before = len(df)
            df = mpc.take_every(df, p.stride)
            log.info("catalog.stride %d keeps %d of %d asteroids", p.stride, len(df), n_before)
        meta = provenance("catalog", cfg, {"catalog": ident},
                          counts={"records": n_parsed, "skipped": len(bad), "kept": len(df),
                                  "skipped_by_reason": info["reasons"], "header_lines": info["header_lines"]},
                          skipped=[str(b) for b in bad[:1000]])
        write_parquet(df, sm.output[0], meta)
        log.info("wrote %s", sm.output[0])
