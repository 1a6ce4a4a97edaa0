"""Rules `montecarlo_batch` / `nav_scenarios_batch`: Monte Carlo of navigation and guidance for a batch of
(asteroid encounter, L-point) groups; baseline strategies or the sensitivity scenarios of 02."""
from neoflyby.design_rows import ephemeris_blocks
from neoflyby.io import read_parquet, write_artifact
from neoflyby.navigation import stage as ns
from neoflyby.rowmemo import RowMemo
from neoflyby.runlog import rule_logging

sm = snakemake  # noqa: F821
p, q = dict(sm.params.settings), sm.params
with rule_logging(sm.log[0], f"{q.mode} batch {q.batch}") as log:
    imp = read_parquet(sm.input.impulsive)
    cases = ns.analysed_cases(imp, p) if len(imp) else imp
    cases = ns.groups_of_batch(cases, q.n_batches, q.batch) if len(cases) else cases
    eph = ephemeris_blocks(read_parquet(sm.input.ephemerides), cases)
    log.info("read %d cases in batch %d/%d", len(cases), q.batch, q.n_batches)
    memo = RowMemo(q.memo_dir or None, f"navigation_{q.mode}", ns.memo_settings(p), code=[ns.__file__])
    out = ns.batch_table(q.mode, cases, read_parquet(sm.input.ground), eph, read_parquet(sm.input.catalog), p, memo)
    log.info(memo.summary())
    if q.mode == "baseline":
        ns.log_baseline(out)
    write_artifact(sm.output[0], f"navigation_{q.mode}", out, p, dict(sm.input.items()),
                   counts={"rows": len(out), **memo.counts()}, batch=q.batch, n_batches=q.n_batches)
    log.info("wrote %s", sm.output[0])
