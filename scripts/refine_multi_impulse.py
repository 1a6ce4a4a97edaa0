"""Rule `multi_impulse`: intermediate-model (<= 1.5 m/s every 40 min) trajectories from the impulsive ones."""
from neoflyby.design_rows import ephemeris_blocks
from neoflyby.flyby_problem import DesignModel
from neoflyby.io import read_parquet, write_artifact
from neoflyby.refine import rules
from neoflyby.refine import stage as refine_stage
from neoflyby.runlog import rule_logging

sm = snakemake  # noqa: F821
p = sm.params
model = sm.wildcards.model
with rule_logging(sm.log[0], f"multi_impulse {model}") as log:
    imp = read_parquet(sm.input.impulsive)
    dep, eph = read_parquet(sm.input.departures), ephemeris_blocks(read_parquet(sm.input.ephemerides), imp[imp["feasible"]])
    log.info("read %s: %d feasible impulsive rows", sm.input.impulsive, int(imp["feasible"].sum()))
    memo = rules.memo(p, f"multi_impulse_{model}", dict(p.settings), refine_stage)
    dm = DesignModel.of(model, p.mu, p.length_unit_km, dict(p.ephemeris_model))
    out = refine_stage.multi_impulse(imp, dm, dep, eph, dict(p.settings), memo=memo)
    log.info(memo.summary())
    counts = {**rules.feasible_counts(out, "dv_impulsive_ms", "impulsive"), **memo.counts()}
    write_artifact(sm.output[0], f"multi_impulse_{model}", out, {"settings": dict(p.settings), "model": model},
                   dict(sm.input.items()), counts=counts)
    log.info("wrote %s", sm.output[0])
