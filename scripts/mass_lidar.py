"""Rule `lidar`: SPAD LIDAR model runs - direct asteroid ranging and two-way ISR noise (study 03 §5.1-5.3.1)."""
import dataclasses

from neoflyby.io import write_artifact
from neoflyby.mass import lidar as L
from neoflyby.mass import stage
from neoflyby.runlog import rule_logging

sm = snakemake  # noqa: F821
p = sm.params
with rule_logging(sm.log[0], "lidar"):
    lid = L.Lidar(**p.lidar)
    ranging, maxr, isr_df = stage.lidar_tables(lid, p.ranging, p.isr, p.seed, sm.threads)
    cfg = {"lidar": dataclasses.asdict(lid), "ranging": dict(p.ranging), "isr": dict(p.isr), "seed": p.seed}
    write_artifact(sm.output.isr, "lidar_isr", isr_df, cfg)
    write_artifact(sm.output.ranging, "lidar_ranging", ranging, cfg)
    write_artifact(sm.output.max_range, "lidar_max_range", maxr, cfg)
