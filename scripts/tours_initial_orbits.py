"""Rule `initial_orbits`: MOID census of the grid of initial orbits (study 03 §3.1)."""
import numba

from neoflyby.io import read_parquet, write_artifact
from neoflyby.runlog import rule_logging
from neoflyby.tours import stage

sm = snakemake  # noqa: F821
p = sm.params
with rule_logging(sm.log[0], "initial_orbits") as log:
    numba.set_num_threads(sm.threads)
    cat = read_parquet(sm.input.catalog)
    log.info("population: %d asteroids (D < %.0f m)", len(cat), p.diameter_max_m)
    io, pairs, counts = stage.moid_census(cat, dict(p.grid))
    cfg = {"grid": dict(p.grid)}
    write_artifact(sm.output.orbits, "initial_orbits", io, cfg, dict(sm.input.items()), counts=counts)
    write_artifact(sm.output.pairs, "moid_pairs", pairs, cfg, dict(sm.input.items()), counts=counts)
    log.info("wrote %s, %s (%d pairs below threshold)", sm.output.orbits, sm.output.pairs, len(pairs))
