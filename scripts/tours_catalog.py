"""Rule `tours_catalog`: the asteroid population of the tour search (study 03 §3.1).

The whole MPC catalogue (``catalog.select`` is not applied: tours are a
catalogue-wide census), thinned to every ``catalog_stride``-th record when
asked, diameters from H (albedo ``targets.albedo_default``), kept when
D < ``diameter_max_m``. Rows without H are counted and left out.
"""
import numpy as np

from neoflyby.ingest import mpc
from neoflyby.ingest.rulectx import catalog_file
from neoflyby.ingest.stage import diameter_m
from neoflyby.io import provenance, write_parquet
from neoflyby.runlog import rule_logging

sm = snakemake  # noqa: F821
p = sm.params
with rule_logging(sm.log[0], "tours_catalog") as log:
    path, ident = catalog_file(p.source, p.catalog_path, p.cache_dir, p.timeout_s, p.retries)
    df, bad, info = mpc.parse_catalog_logged(path, p.max_bad_fraction, log)
    n_parsed = len(df)
    df = df.iloc[:: p.catalog_stride].copy()
    n_stride = len(df)
    no_h = df["H"].isna().to_numpy()
    df = df[~no_h].copy()
    df["albedo"] = p.albedo_default
    df["diameter_m"] = diameter_m(df["H"].to_numpy(), p.albedo_default)
    big = df["diameter_m"].to_numpy() >= p.diameter_max_m
    df = df[~big].reset_index(drop=True)
    counts = {"records": n_parsed, "malformed": len(bad), "malformed_by_reason": info["reasons"],
              "after_stride": n_stride, "no_H": int(no_h.sum()),
              "diameter_at_or_above_max": int(big.sum()), "kept": len(df)}
    log.info("tour population: %s", counts)
    cols = ["designation", "H", "albedo", "diameter_m", "epoch_tdb_jd", "a_au", "e", "i_deg", "node_deg",
            "peri_deg", "M_deg", "n_obs", "n_opp", "arc_days", "rms_arcsec", "last_obs"]
    meta = provenance("tours_catalog", {"catalog_stride": p.catalog_stride, "diameter_max_m": p.diameter_max_m,
                                        "albedo_default": p.albedo_default, "source": p.source},
                      {"catalog": ident}, counts=counts)
    write_parquet(df[cols], sm.output[0], meta)
    log.info("wrote %s (%d asteroids, median D %.0f m)", sm.output[0], len(df), float(np.median(df["diameter_m"])))
