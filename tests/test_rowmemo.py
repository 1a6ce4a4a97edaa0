"""The row memo (neoflyby.rowmemo): exact round trip, keys that see every input, detection of bad entries."""
import json
import logging

import numpy as np
import pandas as pd
import pytest

from neoflyby import rowmemo
from neoflyby.rowmemo import RowMemo, row_part


def _record():
    return {"designation": "Apophis", "ca_tdb_jd": 2462240.4, "feasible": True, "reason": "", "n": np.int64(7),
            "x": np.float64(0.1) + np.float64(0.2), "tiny": 5e-324, "big": 1.7976931348623157e308,
            "nan": float("nan"), "inf": -np.inf, "none": None, "flag": np.bool_(False),
            "profile": [np.float64(1) / 3, 2.0], "arr": np.array([np.pi, np.e])}


def test_round_trip_is_exact(tmp_path):
    calls = []
    memo = RowMemo(tmp_path, "stage", {"a": 1})
    rec = _record()
    first = memo.get(("row",), lambda: calls.append(1) or rec)
    second = RowMemo(tmp_path, "stage", {"a": 1}).get(("row",), lambda: calls.append(1) or rec)
    assert len(calls) == 1 and first is rec
    for k, v in rec.items():
        w = second[k]
        if isinstance(v, (np.ndarray, list)):
            assert isinstance(w, list) and np.array_equal(np.asarray(v, float), np.asarray(w, float))
        elif isinstance(v, float) and np.isnan(v):
            assert np.isnan(w)
        else:
            assert w == v and type(w) in (bool, int, float, str, type(None)), k
    # the served values give the same DataFrame (dtypes and bits) as the computed ones
    cols = ["designation", "ca_tdb_jd", "feasible", "n", "x", "tiny", "big", "nan", "inf", "flag"]
    a = pd.DataFrame([{k: rec[k] for k in cols}])
    b = pd.DataFrame([{k: second[k] for k in cols}])
    pd.testing.assert_frame_equal(a, b, check_exact=True)


def test_key_sees_settings_code_and_every_part(tmp_path):
    base = RowMemo(tmp_path, "s", {"a": 1}, code=[rowmemo.__file__])
    row = pd.Series({"designation": "X", "dv_total_ms": 12.5, "feasible": True, "reason": "", "solve_wall_s": 3.0})
    block = pd.DataFrame({"t": [1.0, 2.0], "x": [3.0, 4.0]})
    k = base.key(row, block, np.arange(3.0))
    assert RowMemo(tmp_path, "s", {"a": 1}, code=[rowmemo.__file__]).key(row, block, np.arange(3.0)) == k
    assert RowMemo(tmp_path, "s", {"a": 2}, code=[rowmemo.__file__]).key(row, block, np.arange(3.0)) != k
    assert RowMemo(tmp_path, "t", {"a": 1}, code=[rowmemo.__file__]).key(row, block, np.arange(3.0)) != k
    assert RowMemo(tmp_path, "s", {"a": 1}).key(row, block, np.arange(3.0)) != k   # no code digest
    row2 = row.copy()
    row2["dv_total_ms"] = np.nextafter(12.5, 13.0)
    assert base.key(row2, block, np.arange(3.0)) != k
    block2 = block.copy()
    block2.loc[1, "x"] = 4.0 + 1e-12
    assert base.key(row, block2, np.arange(3.0)) != k
    assert base.key(row, block, np.arange(3.0) + 1e-15 * 0 + np.array([0, 0, 1e-13])) != k
    # the filter's verdict and wall timers do not enter a key
    row3 = row.copy()
    row3["feasible"], row3["reason"], row3["solve_wall_s"] = False, "dV above the budget", 99.0
    assert base.key(row3, block, np.arange(3.0)) == k
    assert "feasible" not in row_part(row) and "solve_wall_s" not in row_part(row)
    # a number spelt 90 or 90.0 (YAML, --config, a float column) is one key; 90.5 and True are others
    assert RowMemo(tmp_path, "s", {"a": 1.0}, code=[rowmemo.__file__]).key(row, block, np.arange(3.0)) == k
    assert RowMemo(tmp_path, "s", {"a": True}, code=[rowmemo.__file__]).key(row, block, np.arange(3.0)) != k
    assert RowMemo(tmp_path, "s", {"a": 1.5}, code=[rowmemo.__file__]).key(row, block, np.arange(3.0)) != k
    assert base.key({"v": [90, 2.0]}) == base.key({"v": [90.0, 2]}) != base.key({"v": [90.0, 2.5]})


def test_code_digest_follows_imports():
    from neoflyby.impulsive import stage

    closure = {p.name for p in rowmemo.module_closure(stage.__file__)}
    assert {"stage.py", "search.py", "corrector.py", "flyby_problem.py"} <= closure


@pytest.mark.parametrize("damage", ["truncate", "tamper", "other_key", "garbage"])
def test_bad_entry_is_recomputed_and_named(tmp_path, caplog, damage):
    memo = RowMemo(tmp_path, "stage", {})
    memo.get(("r",), lambda: {"dv": 1.25})
    key = memo.key("r")
    path = tmp_path / "stage" / key[:2] / f"{key}.json"
    raw = path.read_bytes()
    if damage == "truncate":
        path.write_bytes(raw[: len(raw) // 2])
    elif damage == "tamper":
        path.write_bytes(raw.replace(b"1.25", b"1.26"))
    elif damage == "other_key":
        body = json.dumps({"format": 1, "key": "0" * 64, "stage": "stage", "value": {"dv": 9.0}}).encode()
        import hashlib

        path.write_bytes(hashlib.sha256(body).hexdigest().encode() + b"\n" + body)
    else:
        path.write_bytes(b"\x00\x01garbage")
    again = RowMemo(tmp_path, "stage", {})
    with caplog.at_level(logging.WARNING, logger="neoflyby"):
        out = again.get(("r",), lambda: {"dv": 1.25})
    assert out == {"dv": 1.25} and again.counts() == {"memo_served": 0, "memo_computed": 1, "memo_rejected": 1}
    assert key in caplog.text and "recomputed" in caplog.text
    # the entry was rewritten: a third run is served
    third = RowMemo(tmp_path, "stage", {})
    assert third.get(("r",), lambda: pytest.fail("recomputed a sound entry")) == {"dv": 1.25}


def test_off_computes_and_writes_nothing(tmp_path):
    memo = RowMemo(None, "stage", {})
    assert memo.get(("r",), lambda: {"a": 1}) == {"a": 1}
    assert memo.get(("r",), lambda: {"a": 2}) == {"a": 2}
    assert memo.counts()["memo_computed"] == 2 and not any(tmp_path.iterdir())


def test_unstorable_value_is_refused(tmp_path):
    with pytest.raises(TypeError, match="cannot store"):
        RowMemo(tmp_path, "stage", {}).get(("r",), lambda: {"a": object()})
