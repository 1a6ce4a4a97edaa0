"""Rule `sequences_batch`: nodal phasing and Lambert tree search for one selected initial orbit."""
from neoflyby.io import read_parquet, write_artifact
from neoflyby.runlog import rule_logging
from neoflyby.tours import stage

sm = snakemake  # noqa: F821
p = sm.params
with rule_logging(sm.log[0], f"sequences {p.slot}"):
    tables = (read_parquet(f) for f in (sm.input.orbits, sm.input.pairs, sm.input.catalog))
    df, counts = stage.sequence_slot(*tables, p.slot, dict(p.seq), p.n_top_pairs)
    write_artifact(sm.output[0], "sequences", df, {"sequences": dict(p.seq), "n_top_pairs": p.n_top_pairs},
                   dict(sm.input.items()), counts=counts)
