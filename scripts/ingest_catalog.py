"""Rule `catalog`: parse the MPC orbit file into results/ingest/catalog.parquet."""
from neoflyby.ingest import mpc
from neoflyby.ingest.rulectx import catalog_file
from neoflyby.io import provenance, write_parquet
from neoflyby.runlog import rule_logging

sm = snakemake  # noqa: F821
p = sm.params
with rule_logging(sm.log[0], "catalog") as log:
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
    meta = provenance("catalog", {"max_bad_fraction": p.max_bad_fraction, "source": p.source, "select": list(p.select),
                                  "stride": p.stride},
                      {"catalog": ident},
                      counts={"records": n_parsed, "skipped": len(bad), "kept": len(df),
                              "skipped_by_reason": info["reasons"], "header_lines": info["header_lines"]},
                      skipped=[str(b) for b in bad[:1000]])
    write_parquet(df, sm.output[0], meta)
    log.info("wrote %s", sm.output[0])
