"""Rule `impulsive_cr3bp_batch`: one- or two-impulse CR3BP flybys for one batch of candidates, to the ceiling."""
from neoflyby.ingest.rulectx import window_tdb_jd
from neoflyby.impulsive import stage
from neoflyby.io import provenance, read_meta, read_parquet, write_parquet
from neoflyby.rowmemo import RowMemo
from neoflyby.runlog import rule_logging

sm = snakemake  # noqa: F821
p = sm.params
with rule_logging(sm.log[0], f"impulsive_cr3bp_batch {p.batch}") as log:
    cand = read_parquet(sm.input.candidates)
    reach = read_parquet(sm.input.reach)
    part = stage.cr3bp_batch(cand, reach, p.n_batches, p.batch)
    dep = read_parquet(sm.input.departures)
    eph = read_parquet(sm.input.ephemerides)
    eph = eph[eph["designation"].isin(set(part["designation"]))]
    n_scr = int(part["screened"].sum())
    log.info("read %s: %d candidates in batch %d/%d, %d of them screened by %s (not searched)",
             sm.input.candidates, len(part), p.batch, p.n_batches, n_scr, sm.input.reach)
    cfg = {"settings": dict(p.settings), "mu": p.mu, "length_unit_km": p.length_unit_km,
           "window": [p.start_utc, p.end_utc]}
    # the memo's settings: the shard count changes no row, the window enters as TDB Julian dates
    memo_cfg = {**cfg, "settings": {k: v for k, v in p.settings.items() if k != "n_batches"},
                "window": list(window_tdb_jd(p.start_utc, p.end_utc))}
    memo = RowMemo(p.memo_dir or None, "impulsive_cr3bp", memo_cfg, code=[stage.__file__])
    out = stage.design_cr3bp(part, dep, eph, dict(p.settings), p.mu, p.length_unit_km,
                             window_tdb_jd(p.start_utc, p.end_utc), memo=memo)
    log.info(memo.summary())
    ceil = out[out["tof_level_days"] == out["tof_level_days"].max()] if len(out) else out
    n_ok = int(ceil["feasible"].sum()) if len(ceil) else 0
    for reason, n in ceil.loc[~ceil["feasible"], "reason"].value_counts().items():
        log.info("at the ceiling, infeasible: %d x %s", n, reason)
    log.info("%d of %d candidates feasible at the ceiling (%g m/s, %g d)", n_ok, len(ceil),
             p.settings["search_dv_ceiling_ms"], p.settings["search_tof_ceiling_days"])
    cfg["upstream"] = read_meta(sm.input.candidates).get("config")
    write_parquet(out, sm.output[0], provenance("impulsive_cr3bp_search", cfg,
                                                read_meta(sm.input.candidates).get("inputs", {}),
                                                counts={"candidates": len(ceil), "rows": len(out),
                                                        "feasible_at_ceiling": n_ok, **memo.counts()},
                                                batch=p.batch, n_batches=p.n_batches))
    log.info("wrote %s", sm.output[0])
