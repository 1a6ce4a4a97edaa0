"""Reproduction table: every study row has a measure, statuses follow the numbers, missing artifacts are named."""
import numpy as np
import pandas as pd

from neoflyby.report import reproduction as rp


def _candidates(tmp_path, n_l1, n_l2):
    rows = [{"designation": f"A{i}", "lpoint": "L1"} for i in range(n_l1)]
    rows += [{"designation": f"B{i}", "lpoint": "L2"} for i in range(n_l2)]
    p = tmp_path / f"cand_{n_l1}_{n_l2}.parquet"
    pd.DataFrame(rows).to_parquet(p)
    return p


def test_every_study_row_has_a_measure_and_a_diagnosis():
    spec = rp.load_spec()
    assert len(spec) >= 20
    assert {r["study"] for r in spec} == {"01", "02", "03"}
    for r in spec:
        assert r["key"] in rp.MEASURES and r["diagnosis"] and r["study_value"]


def test_status_follows_the_numbers(tmp_path):
    spec = [r for r in rp.load_spec() if r["key"] in ("near_manifold_asteroids", "ephemeris_survival")]
    near = spec[0]
    assert near["study_number"] == 200 and near["agree_within"] == "20 %"
    t = rp.table({"candidates": str(_candidates(tmp_path, 110, 100))}, {}, spec)
    assert t.loc[0, "status"] == "agrees" and t.loc[0, "ours"].startswith("210 (L1: 110, L2: 100)")
    t = rp.table({"candidates": str(_candidates(tmp_path, 60, 60))}, {}, spec)
    assert t.loc[0, "status"] == "differs"
    assert t.loc[1, "status"] == "not built" and "results/impulsive/cr3bp.parquet" in t.loc[1, "ours"]


def test_ephemeris_survival_counts_rows(tmp_path):
    cr = pd.DataFrame({"feasible": [True] * 4 + [False] * 2})
    ep = pd.DataFrame({"feasible": [True, True, True, False], "dv_total_ms": [10.0, 20.0, 40.0, np.nan],
                       "dv_total_cr3bp_ms": [12.0, 50.0, 41.0, 30.0], "tof_days": [100.0, 90.0, 80.0, np.nan],
                       "tof_cr3bp_days": [100.1, 90.5, 80.0, 70.0]})
    cr.to_parquet(tmp_path / "cr.parquet")
    ep.to_parquet(tmp_path / "ep.parquet")
    inp = {"impulsive_cr3bp": str(tmp_path / "cr.parquet"), "impulsive_ephemeris": str(tmp_path / "ep.parquet")}
    text, share = rp.MEASURES["ephemeris_survival"](inp, {})
    assert share == 75.0 and "3 of 4" in text
    _, within = rp.MEASURES["ephemeris_dv_within_15"](inp, {})
    assert abs(within - 200.0 / 3) < 1e-9
    _, tof = rp.MEASURES["ephemeris_tof_within_02"](inp, {})
    assert abs(tof - 200.0 / 3) < 1e-9
