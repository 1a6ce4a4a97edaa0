"""Rule `impulsive_reach`: reach distance of every candidate from its departure point's sampled reachable region."""
from neoflyby.design_rows import ephemeris_blocks
from neoflyby.impulsive import stage
from neoflyby.io import read_parquet, write_artifact
from neoflyby.runlog import rule_logging

sm = snakemake  # noqa: F821
p = sm.params
with rule_logging(sm.log[0], "impulsive_reach") as log:
    cand = read_parquet(sm.input.candidates)
    dep, eph = read_parquet(sm.input.departures), ephemeris_blocks(read_parquet(sm.input.ephemerides), cand)
    log.info("read %s: %d candidates at %d departure points", sm.input.candidates, len(cand),
             cand[["lpoint", "departure_index"]].drop_duplicates().shape[0])
    out = stage.reach_table(cand, dep, eph, dict(p.settings), p.mu, p.length_unit_km, threads=sm.threads)
    n_scr = int(out["screened"].sum())
    log.info("%d of %d candidates screened (reach distance > %g gaps; screen %s)", n_scr, len(out),
             p.settings["reach"]["factor"], "on" if p.settings["reach"]["screen"] else "off")
    cfg = {"settings": dict(p.settings), "mu": p.mu, "length_unit_km": p.length_unit_km}
    write_artifact(sm.output[0], "impulsive_reach", out, cfg, dict(sm.input.items()),
                   counts={"candidates": len(out), "screened": n_scr})
    log.info("wrote %s", sm.output[0])
