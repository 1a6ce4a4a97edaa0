"""Rule `refine_summary`: the comparison tables of the thrusting models and per-asteroid dV/TOF figures."""
import json

from neoflyby.io import read_parquet, write_artifact, write_text_atomic
from neoflyby.refine import rules
from neoflyby.runlog import rule_logging

sm = snakemake  # noqa: F821
with rule_logging(sm.log[0], "refine_summary") as log:
    comp, facts, per = rules.summary_tables(lambda model: {k: read_parquet(getattr(sm.input, f"{k}_{model}"))
                                                           for k in ("impulsive", "multi", "quasi", "lt")})
    write_text_atomic(sm.output.comparisons_csv, comp.to_csv(index=False))
    write_artifact(sm.output.comparisons, "refine_comparisons", comp, {}, dict(sm.input.items()),
                   counts={"rows": len(comp)})
    write_text_atomic(sm.output.facts, json.dumps(facts, indent=1, default=float))
    write_text_atomic(sm.output.per_departure, per.to_csv(index=False))
    n = rules.asteroid_figures(per, sm.output.figures)
    log.info("wrote %s, %s, %s, %s and %d figures under %s", sm.output.comparisons, sm.output.comparisons_csv,
             sm.output.facts, sm.output.per_departure, n, sm.output.figures)
