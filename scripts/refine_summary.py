"""Rule `refine_summary`: the comparison tables of the thrusting models and per-asteroid dV/TOF figures."""
import json
import re
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

from neoflyby.refine import summary as rs  # noqa: E402
from neoflyby.io import provenance, read_meta, read_parquet, write_parquet, write_text_atomic  # noqa: E402
from neoflyby.runlog import rule_logging  # noqa: E402

sm = snakemake  # noqa: F821
with rule_logging(sm.log[0], "refine_summary") as log:
    comp, facts, per = [], [], []
    for model in ("cr3bp", "ephemeris"):
        tabs = {k: read_parquet(getattr(sm.input, f"{k}_{model}")) for k in ("impulsive", "multi", "quasi", "lt")}
        log.info("%s: read %s", model, {k: len(v) for k, v in tabs.items()})
        comp += rs.compare(model, tabs["impulsive"], tabs["multi"], tabs["quasi"], tabs["lt"])
        facts.append(rs.low_thrust_facts(model, tabs["impulsive"], tabs["lt"]))
        per.append(rs.per_departure(model, tabs["impulsive"], tabs["multi"], tabs["quasi"], tabs["lt"]))
    comp = pd.DataFrame(comp)
    per = pd.concat(per, ignore_index=True)
    for _, r in comp.iterrows():
        log.info("%s %s: %d/%d computed; dV diff median %.3f p85 %.3f p90 %.3f max %.3f m/s; TOF diff median %.3f d",
                 r["model"], r["comparison"], r["n_computed"], r["n_reference"], r["dv_diff_median_ms"],
                 r["dv_diff_p85_ms"], r["dv_diff_p90_ms"], r["dv_diff_max_ms"], r["tof_diff_median_days"])
    for f in facts:
        log.info("low thrust facts: %s", f)
    inputs = {k: read_meta(v).get("config_sha256") for k, v in sm.input.items()}
    write_text_atomic(sm.output.comparisons_csv, comp.to_csv(index=False))
    write_parquet(comp, sm.output.comparisons, provenance("refine_comparisons", {}, inputs,
                                                          counts={"rows": len(comp)}))
    write_text_atomic(sm.output.facts, json.dumps(facts, indent=1, default=float))
    write_text_atomic(sm.output.per_departure, per.to_csv(index=False))
    fig_dir = Path(sm.output.figures)
    tmp = fig_dir.with_name(fig_dir.name + ".tmp")
    tmp.mkdir(parents=True, exist_ok=True)
    n = 0
    for (model, des, ca, lp), block in per.groupby(["model", "designation", "ca_tdb_jd", "lpoint"]):
        fig, (a1, a2) = plt.subplots(2, 1, figsize=(6.4, 5.6), sharex=True)
        rs.plot_asteroid(a1, a2, block, f"{des} from {lp}, {model} model (encounter JD {ca:.1f} TDB)")
        a1.legend(fontsize=6)
        fig.tight_layout()
        safe = re.sub(r"[^A-Za-z0-9]+", "_", f"{model}_{lp}_{des}_{ca:.0f}").strip("_")
        fig.savefig(tmp / f"{safe}.png", dpi=90)
        plt.close(fig)
        n += 1
    if fig_dir.exists():
        import shutil

        shutil.rmtree(fig_dir)
    tmp.rename(fig_dir)
    log.info("wrote %s, %s, %s, %s and %d figures under %s", sm.output.comparisons, sm.output.comparisons_csv,
             sm.output.facts, sm.output.per_departure, n, fig_dir)
