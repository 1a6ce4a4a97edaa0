"""Rule `mass_sensitivity`: true flyby distance under initial-condition errors (study 03 §5.3.2 set-up)."""
from neoflyby.io import read_meta, read_parquet, write_artifact
from neoflyby.mass import stage
from neoflyby.runlog import rule_logging
from neoflyby.tours import members

sm = snakemake  # noqa: F821
p = sm.params
with rule_logging(sm.log[0], "mass_sensitivity") as log:
    tour = members.reference(read_parquet(sm.input.sequences), read_meta(sm.input.reference)["facts"])
    geo = members.geometry(tour, read_parquet(sm.input.catalog))
    log.info("reference tour: %s", ", ".join(tour["members"]))
    runs, summ = stage.sensitivity_tables(geo, p.flyby, p.sensitivity, p.seed, sm.threads)
    cfg = {"flyby": dict(p.flyby), "sensitivity": dict(p.sensitivity), "seed": p.seed}
    write_artifact(sm.output.runs, "mass_sensitivity_runs", runs, cfg, dict(sm.input.items()))
    write_artifact(sm.output.summary, "mass_sensitivity", summ, cfg, dict(sm.input.items()))
