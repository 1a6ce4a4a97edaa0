"""Rule `departures`: departure points and oriented unstable directions along each halo."""
from neoflyby.cr3bp import stage
from neoflyby.io import read_parquet, write_artifact
from neoflyby.runlog import rule_logging

sm = snakemake  # noqa: F821
p = sm.params
with rule_logging(sm.log[0], "departures") as log:
    halos = read_parquet(sm.input.halo)
    log.info("read %s: %d halo orbits", sm.input.halo, len(halos))
    dep = stage.compute_departures(halos, p.family, p.n_points, p.length_unit_km)
    log.info("%d departure points (%s family)", len(dep), p.family)
    cfg = {"family": p.family, "n_points": p.n_points, "length_unit_km": p.length_unit_km}
    write_artifact(sm.output[0], "departures", dep, cfg, {"halo": sm.input.halo}, counts={"departures": len(dep)})
    log.info("wrote %s", sm.output[0])
