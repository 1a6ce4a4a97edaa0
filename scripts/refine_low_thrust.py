"""Rule `low_thrust_batch`: suboptimal 100-uN arcs (GA + augmented-STM corrector), collocation, validation."""
from neoflyby.design_rows import batch_rows, ephemeris_blocks
from neoflyby.flyby_problem import DesignModel
from neoflyby.io import read_parquet, write_artifact
from neoflyby.refine import low_thrust_stage, rules
from neoflyby.runlog import rule_logging

sm = snakemake  # noqa: F821
p = sm.params
model = sm.wildcards.model
with rule_logging(sm.log[0], f"low_thrust {model} batch {p.batch}") as log:
    imp = read_parquet(sm.input.impulsive)
    part = batch_rows(imp[imp["feasible"].astype(bool)], p.n_batches, p.batch)
    dep, eph = read_parquet(sm.input.departures), ephemeris_blocks(read_parquet(sm.input.ephemerides), part)
    log.info("read %s: %d feasible impulsive rows in batch %d/%d", sm.input.impulsive, len(part), p.batch,
             p.n_batches)
    settings = dict(p.settings)
    # shards change no row, the budget is a filter over the rows (low_thrust_stage.apply_budget)
    memo = rules.memo(p, f"low_thrust_{model}", low_thrust_stage.memo_settings(settings, model),
                      low_thrust_stage)
    dm = DesignModel.of(model, p.mu, p.length_unit_km, dict(p.ephemeris_model))
    out = low_thrust_stage.low_thrust_rows(part, dm, dep, eph, settings, settings["seed"],
                                           memo=memo) if len(part) else part.iloc[:0]
    log.info(memo.summary())
    cfg = {"settings": settings, "model": model, "ephemeris_model": dict(p.ephemeris_model)}
    write_artifact(sm.output[0], f"low_thrust_{model}", out, cfg, dict(sm.input.items()),
                   counts={**rules.low_thrust_counts(out), **memo.counts()}, batch=p.batch, n_batches=p.n_batches)
    log.info("wrote %s", sm.output[0])
