"""Rule `low_thrust_batch`: suboptimal 100-uN arcs (GA + augmented-STM corrector), collocation, validation."""
import numpy as np

from neoflyby.sharding import batch_interleaved
from neoflyby.refine import low_thrust_stage
from neoflyby.impulsive import stage
from neoflyby.io import provenance, read_meta, read_parquet, write_parquet
from neoflyby.rowmemo import RowMemo
from neoflyby.runlog import rule_logging

sm = snakemake  # noqa: F821
p = sm.params
model = sm.wildcards.model
with rule_logging(sm.log[0], f"low_thrust {model} batch {p.batch}") as log:
    imp = read_parquet(sm.input.impulsive)
    feas = imp[imp["feasible"]].sort_values(stage.KEY).reset_index(drop=True) if len(imp) else imp
    part = feas.iloc[batch_interleaved(len(feas), p.n_batches, p.batch)] if len(feas) else feas
    dep = read_parquet(sm.input.departures)
    eph = read_parquet(sm.input.ephemerides)
    eph = eph[eph["designation"].isin(set(part["designation"]))] if len(part) else eph.iloc[:0]
    log.info("read %s: %d feasible impulsive rows in batch %d/%d", sm.input.impulsive, len(part), p.batch,
             p.n_batches)
    settings = dict(p.settings)
    # shards change no row, the budget is a filter over the rows (low_thrust_stage.apply_budget)
    memo_cfg = {"settings": low_thrust_stage.memo_settings(settings),
                "ephemeris_model": dict(p.ephemeris_model), "mu": p.mu,
                "length_unit_km": p.length_unit_km}
    memo = RowMemo(p.memo_dir or None, f"low_thrust_{model}", memo_cfg, code=[low_thrust_stage.__file__])
    out = low_thrust_stage.low_thrust_rows(part, model, dep, eph, p.mu, p.length_unit_km, settings,
                                           dict(p.ephemeris_model), settings["seed"],
                                           memo=memo) if len(part) else part.iloc[:0]
    log.info(memo.summary())
    n_ok = int(out["feasible"].sum()) if len(out) else 0
    n_sub = int(out["subopt_feasible"].sum()) if len(out) else 0
    if len(out):
        for reason, n in out.loc[~out["feasible"], "reason"].value_counts().items():
            log.info("not feasible: %d x %s", n, reason)
        n_lin = int((out["subopt_variant"] == "linear").sum())
        log.info("suboptimal guess for %d of %d (%d only with linearly varying directions); optimal %d",
                 n_sub, len(out), n_lin, n_ok)
        if n_ok:
            f = out[out["feasible"]]
            log.info("IPOPT iterations median %d, solve time median %.2f s; bang-bang share median %.3f",
                     int(np.median(f["ipopt_iterations"])), float(np.median(f["solve_wall_s"])),
                     float(np.median(f["bangbang_share"])))
    cfg = {"settings": settings, "model": model, "ephemeris_model": dict(p.ephemeris_model),
           "upstream": read_meta(sm.input.impulsive).get("config_sha256")}
    write_parquet(out, sm.output[0], provenance(f"low_thrust_{model}", cfg, {"impulsive": sm.input.impulsive},
                                                counts={"candidates": len(out), "subopt_feasible": n_sub,
                                                        "feasible": n_ok, **memo.counts()}, batch=p.batch, n_batches=p.n_batches))
    log.info("wrote %s", sm.output[0])
