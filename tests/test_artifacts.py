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




def _code_strings(src: str) -> list[str]:
    """String constants of a module's code (docstrings excluded), including the literal parts of f-strings."""
    import ast

    tree = ast.parse(src)
    docs = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)) and node.body:
            first = node.body[0]
            if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant):
                docs.add(id(first.value))
    return [n.value for n in ast.walk(tree)
            if isinstance(n, ast.Constant) and isinstance(n.value, str) and id(n) not in docs]


def test_the_package_locates_artifacts_through_the_registry():
    """No string in the package's code (docstrings aside) names an artifact's file (``targets.parquet``,
    ``impulsive/cr3bp.parquet``...) outside the registry itself: a run's files are found with
    ``artifacts.locate`` by registry name. The check can fail: the pattern catches both a relative path and a
    bare file name of any registered table."""
    import neoflyby

    pkg = Path(neoflyby.__file__).parent
    files = {a.path.rsplit("/", 1)[-1] for a in A.REGISTRY if a.is_table and "{" not in a.path}
    files |= {a.path.rsplit("/", 1)[-1].format(model=m) for a in A.REGISTRY if "{model}" in a.path
              for m in A.MODELS}
    bad = {}
    for p in sorted(pkg.rglob("*.py")):
        if p.name == "artifacts.py" and p.parent == pkg:
            continue
        hits = [s for s in _code_strings(p.read_text()) if any(s.endswith(f) for f in files)]
        if hits:
            bad[str(p.relative_to(pkg))] = hits
    assert not bad, bad
    # the pattern itself finds what it must
    assert [s for s in _code_strings('x = root / "ingest/targets.parquet"\n') if s.endswith("targets.parquet")]


def test_locate_accepts_the_run_directory_or_its_results_folder(tmp_path):
    (tmp_path / "run" / "results").mkdir(parents=True)
    assert A.locate(tmp_path / "run", "targets") == tmp_path / "run" / "results" / "ingest" / "targets.parquet"
    assert A.locate(tmp_path / "run" / "results", "targets") == tmp_path / "run/results/ingest/targets.parquet"
    assert A.locate(tmp_path / "run", "low_thrust_{model}", model="cr3bp").name == "low_thrust_cr3bp.parquet"
