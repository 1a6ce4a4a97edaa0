"""Rule `tours_catalog`: the asteroid population of the tour search (study 03 §3.1; tours.stage.population)."""
import numpy as np

from neoflyby.ingest.rulectx import Services
from neoflyby.io import write_artifact
from neoflyby.runlog import rule_logging
from neoflyby.tours import stage

sm = snakemake  # noqa: F821
p = sm.params
with rule_logging(sm.log[0], "tours_catalog") as log:
    df, ident, counts = stage.population(Services.of(p), p.catalog_path, p.max_bad_fraction, p.catalog_stride,
                                         p.diameter_max_m, p.albedo_default)
    cfg = {"catalog_stride": p.catalog_stride, "diameter_max_m": p.diameter_max_m, "albedo_default": p.albedo_default,
           "source": p.source}
    write_artifact(sm.output[0], "tours_catalog", df, cfg, {"catalog": ident}, counts=counts)
    log.info("wrote %s (%d asteroids, median D %.0f m)", sm.output[0], len(df), float(np.median(df["diameter_m"])))
