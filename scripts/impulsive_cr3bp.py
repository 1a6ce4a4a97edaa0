"""Rule `impulsive_cr3bp_batch`: one- or two-impulse CR3BP flybys for one batch of candidates."""
from neoflyby.ingest.rulectx import window_tdb_jd
from neoflyby.impulsive import stage
from neoflyby.io import provenance, read_meta, read_parquet, write_parquet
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
    out = stage.design_cr3bp(part, dep, eph, dict(p.settings), p.mu, p.length_unit_km,
                             window_tdb_jd(p.start_utc, p.end_utc))
    n_ok = int(out["feasible"].sum()) if len(out) else 0
    for reason, n in out.loc[~out["feasible"], "reason"].value_counts().items():
        log.info("infeasible: %d x %s", n, reason)
    log.info("%d of %d candidates feasible; polish improved %d", n_ok, len(out),
             int((out["polish_gain_ms"] > 0).sum()) if "polish_gain_ms" in out else 0)  # absent: no row designed
    cfg = {"settings": dict(p.settings), "mu": p.mu, "length_unit_km": p.length_unit_km,
           "window": [p.start_utc, p.end_utc], "upstream": read_meta(sm.input.candidates).get("config")}
    write_parquet(out, sm.output[0], provenance("impulsive_cr3bp", cfg, read_meta(sm.input.candidates).get("inputs", {}),
                                                counts={"candidates": len(out), "feasible": n_ok},
                                                batch=p.batch, n_batches=p.n_batches))
    log.info("wrote %s", sm.output[0])
