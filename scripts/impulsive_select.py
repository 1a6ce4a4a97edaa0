"""Rules `impulsive_cr3bp` and `impulsive_ephemeris`: the search rows under the dV budget and the TOF limit."""
from neoflyby.impulsive import stage
from neoflyby.io import read_meta, read_parquet, write_artifact
from neoflyby.runlog import rule_logging

sm = snakemake  # noqa: F821
p = sm.params
name = sm.rule
with rule_logging(sm.log[0], name) as log:
    search = read_parquet(sm.input.search)
    if name == "impulsive_cr3bp":
        out = stage.select_designs(search, p.dv_max_ms, p.tof_max_days)
    else:
        out = stage.select_ephemeris(search, read_parquet(sm.input.cr3bp), p.dv_max_ms, p.tof_max_days)
    n_ok, n_ceil = int(out["feasible"].sum()), int(out["ceiling_feasible"].sum())
    log.info("read %s: %d rows; %d candidates feasible at the ceiling, %d within dV <= %g m/s and TOF <= %g d",
             sm.input.search, len(search), n_ceil, n_ok, p.dv_max_ms, p.tof_max_days)
    # the search's own settings stay beside the filter: a selected table states both (design_quality reads them)
    cfg = {"dv_max_ms": p.dv_max_ms, "tof_max_days": p.tof_max_days, "search": read_meta(sm.input.search).get("config")}
    write_artifact(sm.output[0], name, out, cfg, dict(sm.input.items()),
                   counts={"candidates": len(out), "feasible": n_ok, "feasible_at_ceiling": n_ceil})
    log.info("wrote %s", sm.output[0])
