"""Rule `multi_impulse`: intermediate-model (<= 1.5 m/s every 40 min) trajectories from the impulsive ones."""
import numpy as np

from neoflyby.refine import stage as refine_stage
from neoflyby.io import provenance, read_meta, read_parquet, write_parquet
from neoflyby.rowmemo import RowMemo
from neoflyby.runlog import rule_logging

sm = snakemake  # noqa: F821
p = sm.params
model = sm.wildcards.model
with rule_logging(sm.log[0], f"multi_impulse {model}") as log:
    imp = read_parquet(sm.input.impulsive)
    dep = read_parquet(sm.input.departures)
    eph = read_parquet(sm.input.ephemerides)
    eph = eph[eph["designation"].isin(set(imp.loc[imp["feasible"], "designation"]))]
    log.info("read %s: %d feasible impulsive rows", sm.input.impulsive, int(imp["feasible"].sum()))
    memo_cfg = {"settings": dict(p.settings), "ephemeris_model": dict(p.ephemeris_model), "mu": p.mu,
                "length_unit_km": p.length_unit_km}
    memo = RowMemo(p.memo_dir or None, f"multi_impulse_{model}", memo_cfg, code=[refine_stage.__file__])
    out = refine_stage.multi_impulse(imp, model, dep, eph, p.mu, p.length_unit_km, dict(p.settings),
                                     dict(p.ephemeris_model), memo=memo)
    log.info(memo.summary())
    n_ok = int(out["feasible"].sum()) if len(out) else 0
    if n_ok:
        d = (out.loc[out.feasible, "dv_total_ms"] - out.loc[out.feasible, "dv_impulsive_ms"]).to_numpy()
        log.info("%d of %d feasible; dV - impulsive dV: median %.3f, p90 %.3f, max %.3f m/s; continuation used %d, "
                 "extra impulses %d", n_ok, len(out), np.median(d), np.percentile(d, 90), d.max(),
                 int(out["continuation"].fillna(False).astype(bool).sum()), int(out["extra_impulses"].fillna(0).sum()))
    cfg = {"settings": dict(p.settings), "model": model, "upstream": read_meta(sm.input.impulsive).get("config_sha256")}
    write_parquet(out, sm.output[0], provenance(f"multi_impulse_{model}", cfg, {"impulsive": sm.input.impulsive},
                                                counts={"rows": len(out), "feasible": n_ok, **memo.counts()}))
    log.info("wrote %s", sm.output[0])
