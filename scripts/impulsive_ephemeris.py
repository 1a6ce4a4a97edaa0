"""Rule `impulsive_ephemeris_batch`: ephemeris-model flybys for one batch of the CR3BP rows feasible at the ceiling."""
from neoflyby.design_rows import ephemeris_blocks
from neoflyby.impulsive import rules, stage
from neoflyby.io import read_parquet, write_artifact
from neoflyby.runlog import rule_logging

sm = snakemake  # noqa: F821
p = sm.params
with rule_logging(sm.log[0], f"impulsive_ephemeris_batch {p.batch}") as log:
    part, top = rules.ephemeris_batch(read_parquet(sm.input.cr3bp), dict(p.settings), p.tof_max_days, p.n_batches,
                                      p.batch)
    dep, eph = read_parquet(sm.input.departures), ephemeris_blocks(read_parquet(sm.input.ephemerides), part)
    memo = rules.ephemeris_memo(p.memo_dir, dict(p.settings), dict(p.model))
    out = stage.design_ephemeris(part, dep, eph, dict(p.settings), dict(p.model), memo=memo, ceiling_rows=top)
    log.info(memo.summary())
    counts = {**rules.ephemeris_counts(out, p.settings, p.tof_max_days), **memo.counts()}
    cfg = {"settings": dict(p.settings), "model": dict(p.model), "tof_max_days": p.tof_max_days}
    inputs = {k: getattr(sm.input, k) for k in ("cr3bp", "departures", "ephemerides")}
    write_artifact(sm.output[0], "impulsive_ephemeris_search", out, cfg, inputs, counts=counts, batch=p.batch,
                   n_batches=p.n_batches)
    log.info("wrote %s", sm.output[0])
