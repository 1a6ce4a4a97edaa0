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
