"""Rule `targets`: encounters of asteroids with H <= h_max, with diameters."""
from neoflyby.ingest import rules
from neoflyby.ingest.rulectx import Services
from neoflyby.io import read_parquet, write_artifact
from neoflyby.runlog import rule_logging

sm = snakemake  # noqa: F821
p = sm.params
with rule_logging(sm.log[0], "targets") as log:
    ca = read_parquet(sm.input.close_approaches)
    log.info("read %s: %d encounters", sm.input.close_approaches, len(ca))
    t, counts, ext = rules.targets(ca, Services.of(p, answers=True), p.h_max, p.named, p.albedo_default)
    cfg = {"h_max": p.h_max, "named": p.named, "albedo_default": p.albedo_default, "source": p.source}
    write_artifact(sm.output[0], "targets", t, cfg, {"close_approaches": sm.input.close_approaches, **ext},
                   counts=counts)
    log.info("wrote %s", sm.output[0])
