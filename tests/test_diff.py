"""`neoflyby diff` on hand-made pairs of artifacts: identical, within tolerance, changed value, dropped row,
schema change, large-table statistics, summary JSON round trip, and error exits."""
import json

import numpy as np
import pandas as pd
import pytest

from neoflyby import cli
from neoflyby.io import provenance, write_parquet


def _imp(n=6, seed=0):
    rng = np.random.default_rng(seed)
    return pd.DataFrame({
        "designation": [f"2019 A{i}" for i in range(n)], "ca_tdb_jd": 2458800.5 + np.arange(n) * 10.0,
        "lpoint": ["L1", "L2"] * (n // 2), "departure_index": np.arange(n) % 3,
        "feasible": [True] * n, "ceiling_feasible": [True] * n, "dv_total_ms": rng.uniform(1, 80, n), "tof_days": rng.uniform(50, 150, n),
        "miss_km": rng.uniform(0, 1, n), "v_flyby_kms": rng.uniform(1, 20, n),
        "reason": [""] * n, "imp_t_days": [list(rng.uniform(0, 1, 3)) for _ in range(n)], "solve_wall_s": rng.uniform(0, 9, n),
    })


def _write(root, df, name="impulsive/cr3bp.parquet", big=None, artifact="impulsive_cr3bp"):
    write_parquet(df, root / name, provenance(artifact, {"x": 1}, {"catalog": {"sha256": "abc"}},
                                              {"dv_total_ms": "m/s"}))
    if big is not None:
        write_parquet(big, root / "ingest/ephemerides.parquet", provenance("ephemerides", {}, {}, {}))


def _big(n=2000, shift=0.0):
    t = np.arange(n, dtype=float)
    return pd.DataFrame({"designation": ["X"] * n, "ca_tdb_jd": 2459000.5, "tdb_jd": 2458000.5 + t,
                         "x_km": np.sin(t) * 1e6 + shift,
                         **{c: np.cos(t) for c in ("y_km", "z_km", "vx_kms", "vy_kms", "vz_kms")}})


def _run(*args):
    return cli.main(["diff", *map(str, args)])


@pytest.fixture
def pair(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    df = _imp()
    _write(a, df, big=_big())
    _write(b, df.copy(), big=_big())
    return a, b, df


def test_identical_runs_pass(pair, capsys, tmp_path):
    a, b, _ = pair
    assert _run(a, b, "--report", tmp_path / "r.json") == 0
    rep = json.loads((tmp_path / "r.json").read_text())
    assert rep["ok"] and len(rep["artifacts"]) == 2
    assert "WITHIN TOLERANCE" in capsys.readouterr().out
    # --json: the same report on stdout, instead of the text (as --json means in every command)
    assert _run(a, b, "--json") == 0
    out = capsys.readouterr().out
    assert "WITHIN TOLERANCE" not in out and json.loads(out)["ok"] is True and "units" in json.loads(out)
    # the report file is strict JSON as well (a NaN would be null, named under non_finite)
    json.loads((tmp_path / "r.json").read_text(), parse_constant=lambda c: (_ for _ in ()).throw(ValueError(c)))


def test_change_within_and_beyond_tolerance(pair, tmp_path, capsys):
    a, b, df = pair
    tol = tmp_path / "tol.yaml"
    tol.write_text("default: {abs: 0.0, rel: 1.0e-9}\ncolumns:\n  dv_total_ms: {abs: 0.01, unit: m/s}\n")
    d2 = df.copy()
    d2.loc[2, "dv_total_ms"] += 0.005
    _write(b, d2)
    assert _run(a, b, "--tolerances", tol) == 0
    d2.loc[2, "dv_total_ms"] += 0.5
    _write(b, d2)
    assert _run(a, b, "--tolerances", tol, "--report", tmp_path / "r.json") == 1
    out = capsys.readouterr().out
    assert "dv_total_ms: 1 row(s) beyond abs 0.01" in out
    rep = json.loads((tmp_path / "r.json").read_text())
    v = [r for r in rep["artifacts"] if r["artifact"] == "impulsive/cr3bp.parquet"][0]["values"][0]
    assert v["column"] == "dv_total_ms" and v["n_differ"] == 1 and abs(v["max_abs_diff"] - 0.505) < 1e-9


def test_ignored_timing_columns_do_not_count(pair):
    a, b, df = pair
    d2 = df.copy()
    d2["solve_wall_s"] = d2["solve_wall_s"] * 3
    _write(b, d2)
    assert _run(a, b) == 0


def test_dropped_row_is_caught_by_key(pair, capsys):
    a, b, df = pair
    _write(b, df.drop(index=3).reset_index(drop=True))
    assert _run(a, b) == 1
    out = capsys.readouterr().out
    assert "1 only in A" in out and "2019 A3" in out


def test_schema_change_is_caught(pair, capsys):
    a, b, df = pair
    # an older version's table (its name unknown to the registry, so the write contract does not stop it)
    _write(b, df.drop(columns=["tof_days"]).assign(new_col=1.0), artifact="impulsive_cr3bp_v0")
    assert _run(a, b) == 1
    out = capsys.readouterr().out
    assert "column 'tof_days' removed in B" in out and "column 'new_col' added in B" in out


def test_list_columns_are_compared_element_wise(pair):
    a, b, df = pair
    d2 = df.copy()
    d2.at[1, "imp_t_days"] = list(np.asarray(d2.at[1, "imp_t_days"]) + 1e-3)
    _write(b, d2)
    assert _run(a, b) == 1


def test_summary_json_round_trip_and_large_table_statistics(pair, tmp_path, capsys):
    a, b, _ = pair
    s = tmp_path / "expected.json"
    assert _run(a, "--write-summary", s) == 0
    d = json.loads(s.read_text())
    assert "rows" in d["artifacts"]["impulsive/cr3bp.parquet"]
    assert "stats" in d["artifacts"]["ingest/ephemerides.parquet"]  # 2,000 rows: statistics only
    assert _run(b, s) == 0
    _write(b, _imp(), big=_big(shift=5.0))
    assert _run(b, s) == 1
    assert "x_km.min" in capsys.readouterr().out


def test_missing_artifact_and_errors(pair, tmp_path, capsys):
    a, b, _ = pair
    (b / "ingest/ephemerides.parquet").unlink()
    assert _run(a, b) == 1
    assert "only in A" in capsys.readouterr().out
    assert _run(a, tmp_path / "nowhere") == 2
    bad = tmp_path / "bad.yaml"
    bad.write_text("defaults: {abs: 1}\n")
    assert _run(a, b, "--tolerances", bad) == 2
    assert "unknown key(s) ['defaults']" in capsys.readouterr().err


def test_a_table_breaking_its_registry_entry_is_not_written(tmp_path):
    """Required columns and unique row keys are checked at the write boundary, naming the file and columns."""
    from neoflyby.io import ArtifactError

    df = _imp()
    with pytest.raises(ArtifactError, match=r"lacks required column\(s\) \['tof_days'\]"):
        _write(tmp_path, df.drop(columns=["tof_days"]))
    with pytest.raises(ArtifactError, match="1 row\\(s\\) with a repeated key"):
        _write(tmp_path, pd.concat([df, df.iloc[:1]], ignore_index=True))
    assert not list(tmp_path.rglob("*.parquet"))


def test_rows_in_another_order_are_paired_by_key_and_a_change_is_found_at_its_key(pair, capsys, tmp_path):
    """The hash join (rows not in the same order on both sides) pairs each row with its key, not its position."""
    a, b, df = pair
    d2 = df.sample(frac=1.0, random_state=3).reset_index(drop=True)
    _write(b, d2)
    assert _run(a, b) == 0
    i = int(np.nonzero(d2["designation"].to_numpy() == "2019 A4")[0][0])
    d2.loc[i, "miss_km"] += 1.0
    d2.at[(i + 1) % len(d2), "imp_t_days"] = [0.1, 0.2]          # ragged: a list of another length
    _write(b, d2)
    assert _run(a, b, "--report", tmp_path / "r.json") == 1
    rep = json.loads((tmp_path / "r.json").read_text())
    art = [r for r in rep["artifacts"] if r["artifact"] == "impulsive/cr3bp.parquet"][0]
    vals = {v["column"]: v for v in art["values"]}
    assert vals["miss_km"]["n_differ"] == 1 and vals["miss_km"]["examples"][0]["key"].startswith("2019 A4|")
    assert vals["imp_t_days"]["n_differ"] == 1
    assert set(vals) == {"miss_km", "imp_t_days"}


def test_large_float_keys_and_julian_dates_match_through_json(tmp_path):
    """Float keys are matched to 1e-6 after a JSON round trip, also where v * 1e6 leaves the int64 range
    (masses of 1e13 kg: a key made by scaling to integers would overflow and collide)."""
    from neoflyby import diff

    fa = pd.DataFrame({"designation": ["A"] * 4 + ["B"] * 4,
                       "true_mass_kg": [1e9, 1e11, 1e13, 3.2e13] * 2, "v": np.arange(8.0)})
    fb = pd.DataFrame(json.loads(json.dumps(fa.to_dict("records"))))
    m = diff._match_rows(fa, fb, ["designation", "true_mass_kg"])
    assert m["dup"] == 0 and m["n_only_a"] == 0 and list(m["ia"]) == list(range(8))
    fb2 = fb.iloc[::-1].reset_index(drop=True)
    fb2.loc[0, "true_mass_kg"] = 3.3e13
    m = diff._match_rows(fa, fb2, ["designation", "true_mass_kg"])
    assert m["n_only_a"] == m["n_only_b"] == 1
    assert m["only_a"] == ["B|32000000000000.000000"]
    assert sorted(zip(m["ia"], m["ib"])) == [(i, 7 - i) for i in range(7)]


def test_vectorised_list_comparison_equals_the_row_by_row_rule():
    from neoflyby import diff

    rng = np.random.default_rng(1)
    a = [list(rng.normal(size=int(rng.integers(0, 5)))) for _ in range(200)] + [None, None, [1.0], ["x", "y"]]
    b = [list(v) if v is not None else None for v in a]
    for i in rng.choice(200, 30, replace=False):
        if b[i]:
            b[i][0] += float(rng.choice([1e-12, 1e-3]))
    b[200], b[202], b[203] = [1.0], None, ["x", "z"]
    sa, sb = pd.Series(a, dtype=object), pd.Series(b, dtype=object)
    got = diff._lists_close_many(sa, sb, 0.0, 1e-9)
    want = np.array([diff._lists_close(x, y, 0.0, 1e-9) for x, y in zip(a, b)])
    assert (got == want).all() and (~want).sum() >= 10


def test_environment_is_recorded_and_its_difference_printed_first(pair, tmp_path, capsys):
    """Every artifact records the numerical stack and the commit; diff prints their difference before the
    artifacts and does not fail on it alone."""
    import copy
    from importlib.metadata import version

    from neoflyby.io import read_meta

    a, b, df = pair
    env = read_meta(a / "impulsive/cr3bp.parquet")["environment"]
    from neoflyby.environment import environment

    mine = environment()
    mine["packages"]["numpy"] = "edited"            # a caller's copy: the next artifact keeps the real version
    assert environment()["packages"]["numpy"] == np.__version__
    assert env["packages"]["numpy"] == np.__version__ and env["packages"]["scipy"] == version("scipy")
    assert env["commit"] == "not a git checkout" or len(env["commit"].split("+")[0]) == 40
    assert _run(a, b) == 0
    assert capsys.readouterr().out.splitlines()[0].startswith("environment: the same")
    # B as if computed with another numpy and at another commit
    meta = provenance("impulsive_cr3bp", {"x": 1}, {"catalog": {"sha256": "abc"}}, {"dv_total_ms": "m/s"})
    meta["environment"] = copy.deepcopy(meta["environment"])
    meta["environment"]["packages"]["numpy"] = "1.0.0"
    meta["environment"]["commit"] = "0" * 40
    write_parquet(df, b / "impulsive/cr3bp.parquet", meta)
    assert _run(a, b, "--json") == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["environment"]["numpy"] == [np.__version__, "1.0.0"] and "commit" in rep["environment"]
    assert rep["environments_per_side"] == [1, 2]      # B: two artifacts, two environments (a partial rerun)
    assert _run(a, b) == 0
    first = capsys.readouterr().out.splitlines()[0]
    assert first.startswith("environment (A -> B):") and f"numpy {np.__version__} -> 1.0.0" in first


def test_provenance_names_a_changed_external_source_downstream():
    """A downstream artifact records its upstreams by config hash and the external inputs under ``sources``:
    a changed catalogue file shows in the compared provenance of every artifact derived from it."""
    from neoflyby import diff

    def meta(sha):
        return {"inputs": {"targets": {"artifact": "targets", "file": "results/ingest/targets.parquet",
                                       "config_sha256": "c" * 64}},
                "sources": {"catalog": {"file": "NEA.txt", "sha256": sha}}}

    a, b = diff._prov(meta("a" * 64)), diff._prov(meta("b" * 64))
    assert a["inputs"] == b["inputs"] == {"targets": "c" * 64}
    assert a["sources"] == {"catalog": "a" * 64} and a["sources"] != b["sources"]
