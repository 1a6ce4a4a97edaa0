"""Rule `impulsive_cr3bp_batch`: one- or two-impulse CR3BP flybys for one batch of candidates, to the ceiling."""
from neoflyby.design_rows import ephemeris_blocks
from neoflyby.impulsive import rules, stage
from neoflyby.ingest.rulectx import window_tdb_jd
from neoflyby.io import read_parquet, write_artifact
from neoflyby.runlog import rule_logging

sm = snakemake  # noqa: F821
p = sm.params
with rule_logging(sm.log[0], f"impulsive_cr3bp_batch {p.batch}") as log:
    part = stage.cr3bp_batch(read_parquet(sm.input.candidates), read_parquet(sm.input.reach), p.n_batches, p.batch)
    dep, eph = read_parquet(sm.input.departures), ephemeris_blocks(read_parquet(sm.input.ephemerides), part)
    log.info("read %s: %d candidates in batch %d/%d, %d of them screened by %s (not searched)",
             sm.input.candidates, len(part), p.batch, p.n_batches, int(part["screened"].sum()), sm.input.reach)
    window = (p.start_utc, p.end_utc)
    memo = rules.cr3bp_memo(p.memo_dir, dict(p.settings), p.mu, p.length_unit_km, window)
    out = stage.design_cr3bp(part, dep, eph, dict(p.settings), p.mu, p.length_unit_km, window_tdb_jd(*window),
                             memo=memo)
    log.info(memo.summary())
    cfg = {"settings": dict(p.settings), "mu": p.mu, "length_unit_km": p.length_unit_km, "window": list(window)}
    inputs = {k: getattr(sm.input, k) for k in ("candidates", "reach", "departures", "ephemerides")}
    write_artifact(sm.output[0], "impulsive_cr3bp_search", out, cfg, inputs,
                   counts={**rules.cr3bp_counts(out, p.settings), **memo.counts()}, batch=p.batch,
                   n_batches=p.n_batches)
    log.info("wrote %s", sm.output[0])
