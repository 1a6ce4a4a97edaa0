"""Artifacts: provenance round trip and atomic writes."""
import pandas as pd
import pytest

from neoflyby import io


def test_provenance_round_trip(tmp_path):
    df = pd.DataFrame({"a": [1.0, 2.0]})
    meta = io.provenance("x", {"k": 1}, {"catalog": {"sha256": "abc"}}, {"a": "km"}, counts={"rows": 2})
    p = tmp_path / "x.parquet"
    io.write_parquet(df, p, meta)
    m = io.read_meta(p)
    assert m["config_sha256"] == io.config_hash({"k": 1}) and m["units"] == {"a": "km"} and m["counts"]["rows"] == 2
    assert io.read_parquet(p).equals(df)


def test_failed_write_leaves_nothing(tmp_path):
    p = tmp_path / "y.parquet"
    bad = pd.DataFrame({"a": [object()]})
    with pytest.raises(Exception):
        io.write_parquet(bad, p, {})
    assert list(tmp_path.iterdir()) == []


def test_write_artifact_records_inputs_and_carries_the_sources_down(tmp_path):
    """The one artifact writer (issue 35): an upstream artifact is named by artifact, file and config hash; a
    recorded answer file by its sha256; external identities stay as given; every external source reaches the
    downstream artifact's ``sources``; the registry's units, the environment and the extras are there."""
    import hashlib

    cat_ident = {"file": "NEA.txt", "sha256": "f" * 64}
    up = tmp_path / "catalog.parquet"
    io.write_artifact(up, "scratch_up", pd.DataFrame({"designation": ["a"], "a_au": [1.2]}), {"stride": 1},
                      {"catalog": cat_ident}, counts={"kept": 1})
    answer = tmp_path / "answer.json"
    answer.write_text('{"object": "a"}')
    down = tmp_path / "down.parquet"
    m = io.write_artifact(down, "scratch_table", pd.DataFrame({"x_km": [1.0]}), {"k": 2},
                          {"catalog": str(up), "answers": [str(answer)], "de421": {"sha256": "d" * 64}},
                          units={"x_km": "km"}, batch=3)
    assert m == io.read_meta(down)
    assert m["inputs"]["catalog"] == {"artifact": "scratch_up", "file": str(up),
                                      "config_sha256": io.config_hash({"stride": 1})}
    sha = hashlib.sha256(answer.read_bytes()).hexdigest()
    assert m["inputs"]["answers"] == [{"file": str(answer), "sha256": sha}]
    assert m["sources"] == {"catalog": cat_ident, "answer.json": {"file": str(answer), "sha256": sha},
                            "de421": {"sha256": "d" * 64}}
    assert m["config"] == {"k": 2} and m["config_sha256"] == io.config_hash({"k": 2}) and m["batch"] == 3
    assert m["units"] == {"x_km": "km"} and m["environment"]["packages"]["numpy"]
    with pytest.raises(io.ArtifactError, match="catalog.*lacks required column"):       # the contract check
        io.write_artifact(tmp_path / "c.parquet", "catalog", pd.DataFrame({"designation": ["a"]}), {})


def test_merged_shard_meta_sums_counts_and_concatenates_lists():
    de = {"sha256": "d" * 64}
    a = {"artifact": "t", "batch": 0, "counts": {"n": 2, "bad": 1}, "failed": ["x"],
         "sources": {"de421": de, "horizons": {"service": "horizons", "queries": 3}}}
    b = {"artifact": "t", "batch": 1, "counts": {"n": 3, "bad": 0}, "failed": ["y", "z"],
         "sources": {"de421": de, "horizons": {"service": "horizons", "queries": 5}}}
    m = io.merged_shard_meta([a, b])
    assert "batch" not in m and m["counts"] == {"n": 5, "bad": 1} and m["failed"] == ["x", "y", "z"]
    assert "skipped" not in m and a["batch"] == 0          # the shards' own documents are not changed
    # each shard's own service answers are kept; a source all shards share stays one entry
    assert m["sources"]["de421"] == de
    assert m["sources"]["horizons"] == [{"service": "horizons", "queries": 3}, {"service": "horizons", "queries": 5}]
    assert a["sources"]["horizons"] == {"service": "horizons", "queries": 3}
