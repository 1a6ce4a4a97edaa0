"""Rule `approach`: acquisition SNR and reachable-deviation sets for the reference tour's asteroids (study 03 §4)."""
from neoflyby.ingest.rulectx import Services
from neoflyby.io import read_meta, read_parquet, write_artifact
from neoflyby.runlog import rule_logging
from neoflyby.tours import members, stage

sm = snakemake  # noqa: F821
p = sm.params
with rule_logging(sm.log[0], "approach"):
    cat = read_parquet(sm.input.catalog)
    tour = members.reference(read_parquet(sm.input.sequences), read_meta(sm.input.reference)["facts"])
    srv = Services("snapshot", p.cache_dir, p.timeout_s, p.retries)     # the covariance source names the service
    acq, reach, cov = stage.approach_tables(members.geometry(tour, cat), cat, dict(p.camera), dict(p.reach),
                                            dict(p.covariances), p.propagator, srv)
    cfg = {"camera": dict(p.camera), "reach": dict(p.reach)}
    inputs = dict(sm.input.items())
    write_artifact(sm.output.acquisition, "acquisition", acq, cfg, inputs)
    write_artifact(sm.output.reachable, "reachable", reach, cfg, inputs)
    write_artifact(sm.output.covariances, "tour_covariances", cov, cfg, inputs)
