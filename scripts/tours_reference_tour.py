"""Rule `reference_tour`: low-thrust optimisation of the chosen tour, Earth departure included (study 03 §3)."""
from neoflyby.io import read_parquet, write_artifact
from neoflyby.runlog import rule_logging
from neoflyby.tours.reference_stage import reference_tour

sm = snakemake  # noqa: F821
q = sm.params.settings
with rule_logging(sm.log[0], "reference_tour"):
    df, facts = reference_tour(read_parquet(sm.input.sequences), read_parquet(sm.input.catalog),
                               read_parquet(sm.input.orbits), q)
    write_artifact(sm.output[0], "reference_tour", df, {"settings": dict(q)}, dict(sm.input.items()), facts=facts)
