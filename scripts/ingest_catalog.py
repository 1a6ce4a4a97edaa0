"""Rule `catalog`: parse the MPC orbit file into results/ingest/catalog.parquet - or, for named targets
(catalog.sbdb_objects, ``neoflyby target``), build it from their JPL SBDB orbit solutions."""
from neoflyby.ingest import rules
from neoflyby.ingest.rulectx import Services
from neoflyby.io import write_artifact
from neoflyby.runlog import rule_logging

sm = snakemake  # noqa: F821
p = sm.params
with rule_logging(sm.log[0], "catalog") as log:
    srv = Services.of(p, answers=True)
    df, inputs, extra = rules.catalog(srv, p.catalog_path, list(p.select), p.stride, p.max_bad_fraction,
                                      list(p.sbdb_objects))
    cfg = {"max_bad_fraction": p.max_bad_fraction, "source": p.source, "select": list(p.select), "stride": p.stride}
    if p.sbdb_objects:
        cfg.update(sbdb_objects=list(p.sbdb_objects), sbdb_answer_files=list(p.sbdb_answer_files))
    write_artifact(sm.output[0], "catalog", df, cfg, inputs, **extra)
    log.info("wrote %s: %d asteroids", sm.output[0], len(df))
