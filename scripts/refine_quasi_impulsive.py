"""Rule `quasi_impulsive`: 20-min 5 mN thrust arcs at the intermediate impulses' epochs."""
from neoflyby.design_rows import ephemeris_blocks
from neoflyby.flyby_problem import DesignModel
from neoflyby.io import read_parquet, write_artifact
from neoflyby.refine import rules
from neoflyby.refine import stage as refine_stage
from neoflyby.runlog import rule_logging

sm = snakemake  # noqa: F821
p = sm.params
model = sm.wildcards.model
with rule_logging(sm.log[0], f"quasi_impulsive {model}") as log:
    multi, imp = read_parquet(sm.input.multi), read_parquet(sm.input.impulsive)
    dep, eph = read_parquet(sm.input.departures), ephemeris_blocks(read_parquet(sm.input.ephemerides), multi[multi["feasible"]])
    log.info("read %s: %d feasible intermediate rows", sm.input.multi, int(multi["feasible"].sum()))
    memo = rules.memo(p, f"quasi_impulsive_{model}", dict(p.settings), refine_stage)
    dm = DesignModel.of(model, p.mu, p.length_unit_km, dict(p.ephemeris_model))
    out = (refine_stage.quasi_impulsive_rows(multi, imp, dm, dep, eph, dict(p.settings), memo=memo)
           if len(multi) else multi)
    log.info(memo.summary())
    counts = {**rules.feasible_counts(out, "dv_intermediate_ms", "intermediate"), **memo.counts()}
    write_artifact(sm.output[0], f"quasi_impulsive_{model}", out, {"settings": dict(p.settings), "model": model},
                   dict(sm.input.items()), counts=counts)
    log.info("wrote %s", sm.output[0])
