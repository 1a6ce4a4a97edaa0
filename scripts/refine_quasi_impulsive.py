"""Rule `quasi_impulsive`: 20-min 5 mN thrust arcs at the intermediate impulses' epochs."""
import numpy as np

from neoflyby.refine import stage as refine_stage
from neoflyby.io import provenance, read_meta, read_parquet, write_parquet
from neoflyby.rowmemo import RowMemo
from neoflyby.runlog import rule_logging

sm = snakemake  # noqa: F821
p = sm.params
model = sm.wildcards.model
with rule_logging(sm.log[0], f"quasi_impulsive {model}") as log:
    multi = read_parquet(sm.input.multi)
    imp = read_parquet(sm.input.impulsive)
    dep = read_parquet(sm.input.departures)
    eph = read_parquet(sm.input.ephemerides)
    eph = eph[eph["designation"].isin(set(multi.loc[multi["feasible"], "designation"]))] if len(multi) else eph
    log.info("read %s: %d feasible intermediate rows", sm.input.multi, int(multi["feasible"].sum()) if len(multi) else 0)
    memo_cfg = {"settings": dict(p.settings), "ephemeris_model": dict(p.ephemeris_model), "mu": p.mu,
                "length_unit_km": p.length_unit_km}
    memo = RowMemo(p.memo_dir or None, f"quasi_impulsive_{model}", memo_cfg, code=[refine_stage.__file__])
    out = refine_stage.quasi_impulsive_rows(multi, imp, model, dep, eph, p.mu, p.length_unit_km, dict(p.settings),
                                            dict(p.ephemeris_model), memo=memo) if len(multi) else multi
    log.info(memo.summary())
    n_ok = int(out["feasible"].sum()) if len(out) else 0
    if n_ok:
        d = (out.loc[out.feasible, "dv_total_ms"] - out.loc[out.feasible, "dv_intermediate_ms"]).to_numpy()
        log.info("%d of %d feasible; dV - intermediate dV: median %.3f, p90 %.3f, max %.3f m/s", n_ok, len(out),
                 np.median(d), np.percentile(d, 90), d.max())
    cfg = {"settings": dict(p.settings), "model": model, "upstream": read_meta(sm.input.multi).get("config_sha256")}
    write_parquet(out, sm.output[0], provenance(f"quasi_impulsive_{model}", cfg, {"multi_impulse": sm.input.multi},
                                                counts={"rows": len(out), "feasible": n_ok, **memo.counts()}))
    log.info("wrote %s", sm.output[0])
