"""The artifact registry is the one place artifact facts are written: consistent entries, and the rules,
the gather step and diff take their paths, sort orders and keys from it."""
import re
from pathlib import Path

from conftest import ROOT

from neoflyby import artifacts as A
from neoflyby import diff
from neoflyby.config import load_config


def test_entries_are_consistent():
    cfg = load_config()
    paths = [a.path for a in A.REGISTRY]
    assert len(set(paths)) == len(paths)
    for a in A.REGISTRY:
        assert a.path.startswith("results/") and a.description and a.stage
        if a.is_table:
            assert set(a.sort_by) <= set(a.columns_required()), a.name
        if a.shards:
            assert a.sort_by and a.n_shards and a.shard_count(cfg) >= 1, a.name
            assert "{" + a.batch_wildcard + "}" in a.shards
        assert A.by_relpath(a.path.replace("{model}", "cr3bp")) is a
    assert A.path("low_thrust_ephemeris") == "results/refine/low_thrust_ephemeris.parquet"
    assert A.path("impulsive_{model}") == "results/impulsive/{model}.parquet"


def test_rules_take_every_results_path_from_the_registry():
    """No rule file spells out a results/ path: inputs and outputs go through A() / shard()."""
    for smk in sorted((ROOT / "workflow" / "rules").glob("*.smk")):
        hits = re.findall(r'["\']results/[^"\']*["\']', smk.read_text())
        assert not hits, (smk.name, hits)


def test_diff_matches_rows_by_the_registry_keys():
    import pandas as pd

    a = pd.DataFrame({"designation": ["x", "y"], "ca_tdb_jd": [1.0, 2.0], "lpoint": ["L1", "L1"], "extra": [1, 2]})
    # ground_campaign rows are keyed by (designation, ca_tdb_jd, lpoint) even though a shorter registered key
    # set (designation, ca_tdb_jd) also identifies these two rows uniquely
    assert diff._key_of(a, a, "navigation/ground_campaign.parquet") == ["designation", "ca_tdb_jd", "lpoint"]
    assert diff._key_of(a, a, "tours/sequences.parquet") is None      # no key: stored order
    assert diff._key_of(a, a, "scratch/unknown.parquet") == ["designation", "ca_tdb_jd", "lpoint"]
    assert ["designation", "ca_tdb_jd", "lpoint", "departure_index"] in diff.KEYS


def test_gather_rules_are_generated_from_the_registry():
    text = (ROOT / "workflow" / "rules" / "gather.smk").read_text()
    assert "_artifacts.sharded()" in text and "sort_by=list(_art.sort_by)" in text
    names = {a.rule_name for a in A.sharded()}
    assert names == {"cad_crosscheck", "close_approaches", "ephemerides", "covariances", "impulsive_cr3bp_search",
                     "impulsive_ephemeris_search",
                     "low_thrust", "montecarlo", "nav_scenarios", "sequences"}
    for smk in (ROOT / "workflow" / "rules").glob("*.smk"):
        defined = set(re.findall(r"^rule (\w+):", smk.read_text(), flags=re.M))
        assert not defined & names, (smk.name, defined & names)
    assert Path(ROOT / "scripts" / "gather_shards.py").is_file()
