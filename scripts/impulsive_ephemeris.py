"""Rule `impulsive_ephemeris_batch`: ephemeris-model flybys for one batch of the CR3BP rows feasible at the ceiling."""
from neoflyby.sharding import batch_interleaved
from neoflyby.impulsive import stage
from neoflyby.io import provenance, read_meta, read_parquet, write_parquet
from neoflyby.rowmemo import RowMemo
from neoflyby.runlog import rule_logging

sm = snakemake  # noqa: F821
p = sm.params
with rule_logging(sm.log[0], f"impulsive_ephemeris_batch {p.batch}") as log:
    search = read_parquet(sm.input.cr3bp)
    ceiling = p.settings["search_dv_ceiling_ms"]
    level = stage.select_designs(search, ceiling, p.tof_max_days)
    feas = level[level["ceiling_feasible"]].sort_values(stage.KEY).reset_index(drop=True)
    part = feas.iloc[batch_interleaved(len(feas), p.n_batches, p.batch)]
    dep = read_parquet(sm.input.departures)
    eph = read_parquet(sm.input.ephemerides)
    eph = eph[eph["designation"].isin(set(part["designation"]))]
    log.info("read %s: %d CR3BP candidates feasible at the ceiling (%g m/s) at the TOF level of %g d, %d in batch "
             "%d/%d", sm.input.cr3bp, len(feas), ceiling, p.tof_max_days, len(part), p.batch, p.n_batches)
    cfg = {"settings": dict(p.settings), "model": dict(p.model)}
    memo_cfg = {**cfg, "settings": {k: v for k, v in p.settings.items() if k != "n_batches"}}   # shards change no row
    memo = RowMemo(p.memo_dir or None, "impulsive_ephemeris", memo_cfg, code=[stage.__file__])
    top = stage.select_designs(search, ceiling, p.settings["search_tof_ceiling_days"])
    top = top.merge(part[stage.KEY], on=stage.KEY, how="inner", validate="one_to_one")
    out = stage.design_ephemeris(part, dep, eph, dict(p.settings), dict(p.model), memo=memo, ceiling_rows=top)
    log.info(memo.summary())
    n_up = out.attrs.pop("counts", {}).get("from_ceiling_level", 0)   # attrs would be stored in the Parquet
    if p.tof_max_days < p.settings["search_tof_ceiling_days"]:
        log.info("%d of %d rows are the ceiling level's ephemeris-model design (its CR3BP design and its TOF fit "
                 "the %g-d level); the others searched at the level", n_up, len(out), p.tof_max_days)
    n_ok = int(out["feasible"].sum()) if len(out) else 0
    for reason, n in out.loc[~out["feasible"], "reason"].value_counts().items():
        log.info("infeasible: %d x %s", n, reason)
    log.info("%d of %d CR3BP solutions survive in the ephemeris model (at the ceiling)", n_ok, len(out))
    cfg.update(tof_max_days=p.tof_max_days, upstream=read_meta(sm.input.cr3bp).get("config"))
    write_parquet(out, sm.output[0], provenance("impulsive_ephemeris_search", cfg,
                                                read_meta(sm.input.cr3bp).get("inputs", {}),
                                                counts={"candidates": len(out), "feasible_at_ceiling": n_ok,
                                                        "from_ceiling_level": n_up, **memo.counts()},
                                                batch=p.batch, n_batches=p.n_batches))
    log.info("wrote %s", sm.output[0])
