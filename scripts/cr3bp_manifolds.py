"""Rule `manifolds`: approximated unstable manifolds from every departure point, and the x-y plot."""
from neoflyby.cr3bp import stage
from neoflyby.io import read_parquet, write_artifact
from neoflyby.runlog import rule_logging

sm = snakemake  # noqa: F821
p = sm.params
with rule_logging(sm.log[0], "manifolds") as log:
    dep = read_parquet(sm.input.departures)
    log.info("read %s: %d departure points", sm.input.departures, len(dep))
    man = stage.compute_manifolds(dep, p.mu, list(p.dv_ms), p.duration_days, p.sample_days, p.length_unit_km)
    g = man.groupby(["lpoint", "departure_index", "dv_ms"])["dist_emb_au"]
    away = int(((g.last() - g.first()) > 0).sum())
    log.info("%d manifold trajectories, %d samples; %d end farther from the EMB than they start",
             g.ngroups, len(man), away)
    cfg = {k: getattr(p, k) for k in ("mu", "length_unit_km", "dv_ms", "duration_days", "sample_days")}
    write_artifact(sm.output.manifolds, "manifolds", man, cfg, {"departures": sm.input.departures},
                   counts={"trajectories": g.ngroups, "samples": len(man), "away_from_earth": away})
    stage.plot_synodic_xy(read_parquet(sm.input.halo_samples), dep, man, p.mu, p.length_unit_km, sm.output.plot)
    log.info("wrote %s and %s", sm.output.manifolds, sm.output.plot)
