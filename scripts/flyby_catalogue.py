"""Rule `flyby_catalogue`: the flyby catalogue tables and figures from both impulsive artifacts."""
import json
from pathlib import Path

from neoflyby.flyby_catalogue import stage as cg
from neoflyby.io import read_parquet, write_artifact, write_text_atomic
from neoflyby.runlog import rule_logging

sm = snakemake  # noqa: F821
s = cg.Settings.of(sm.params)
with rule_logging(sm.log[0], "flyby_catalogue") as log:
    cr, ep, tg, halos = (read_parquet(f) for f in (sm.input.cr3bp, sm.input.ephemeris, sm.input.targets, sm.input.halo))
    log.info("read %d CR3BP rows (%d feasible), %d ephemeris rows (%d feasible)", len(cr), int(cr["feasible"].sum()),
             len(ep), int(ep["feasible"].sum()) if len(ep) else 0)
    t = cg.tables(cr, ep, tg, halos, s)
    cg.log_tables(t, log)
    write_artifact(sm.output.per_asteroid, "flyby_catalogue", t["per_asteroid"], s.config(), dict(sm.input.items()),
                   counts={"rows": len(t["per_asteroid"])})
    for out, name in (("per_asteroid_csv", "per_asteroid"), ("per_year", "per_year"), ("cumulative", "cumulative"),
                      ("likelihood", "likelihood"), ("phasing", "phasing")):
        write_text_atomic(getattr(sm.output, out), t[name].to_csv(index=False))
    write_text_atomic(sm.output.agreement, json.dumps(t["agreement"], indent=1))
    outdir = str(Path(sm.output.per_year_png).parent)
    cg.plots(t["per_year"], t["cumulative"], cr, ep, outdir)
    n = cg.polar_maps(cr, ep, s.n_points, sm.output.polar)
    log.info("wrote tables and %d polar maps under %s", n, outdir)
