"""Reproduction table: every study row has a measure, statuses follow the numbers, missing artifacts are named."""
import numpy as np
import pytest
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


def test_every_row_states_its_criterion_and_what_kind_of_check_its_diagnosis_is(tmp_path):
    """Issue 33's table rules: a row says how it compares and whether its diagnosis is independent of the stage,
    re-runs the stage's own code, or only reads the artifacts; a row without them is refused by name."""
    for r in rp.load_spec():
        assert r["criterion"].strip() and r["check"] in rp.CHECKS, r["key"]
    bad = tmp_path / "spec.yaml"
    bad.write_text("- key: near_manifold_asteroids\n  study: '01'\n  section: '3'\n  item: x\n  study_value: '200'\n"
                   "  diagnosis: d\n  check: artifact\n")
    with pytest.raises(ValueError, match="near_manifold_asteroids.*criterion"):
        rp.load_spec(bad)
    bad.write_text("- key: near_manifold_asteroids\n  study: '01'\n  section: '3'\n  item: x\n  study_value: '200'\n"
                   "  diagnosis: d\n  criterion: c\n  check: maybe\n")
    with pytest.raises(ValueError, match="near_manifold_asteroids.*check"):
        rp.load_spec(bad)


def test_a_study_bound_agrees_only_when_ours_does_not_pass_it():
    assert rp._within(2.62, 3.0, "<=") and not rp._within(3.01, 3.0, "<=")
    assert rp._within(95.0, 50.0, ">=") and not rp._within(49.0, 50.0, ">=")
    assert rp._within(0.0651, 0.0655, "<=") and rp._within(0.03, 0.0655, "<=") and not rp._within(0.0175, 0.0165, "<=")


def test_short_arc_row_takes_the_studys_encounter_not_the_best_one(tmp_path):
    """2018 CC14 is the study's case at its 2024-04-04 encounter: the row shows that one, not the encounter with
    the smallest post-campaign uncertainty."""
    from neoflyby.timescales import utc_to_tdb_jd

    jd = [float(utc_to_tdb_jd(d)) for d in ("2024-04-04", "2027-04-03", "2030-04-05")]
    g = pd.DataFrame({"designation": ["2018 CC14"] * 3, "ca_tdb_jd": jd, "lpoint": ["L1"] * 3,
                      "sigma3_before_km": [692974.0, 952960.0, 1074616.0], "sigma3_after_km": [73.0, 32.0, 23.0],
                      "observable": [True] * 3})
    g.to_parquet(tmp_path / "g.parquet")
    text, _ = rp.MEASURES["ground_short_arc"]({"ground_campaign": str(tmp_path / "g.parquet")}, {})
    assert "2018 CC14 2024-04-04 (L1): 692974 -> 73 km" in text and "-> 23 km" not in text
    assert "2017 XC62: not analysed" in text


def test_study_01_rows_from_a_small_design_table(tmp_path):
    """TOF >= 125 d share per pair, 2011 GA's departure points and ranges, and the flyby speed range."""
    cr = pd.DataFrame({"designation": ["2011 GA"] * 3 + ["X"] * 2 + ["2011 GAX"],
                       "lpoint": ["L1", "L1", "L1", "L2", "L2", "L1"],
                       "feasible": [True, True, True, True, True, False],
                       "tof_days": [99.5, 150.0, 130.0, 126.0, 140.0, 90.0],
                       "dv_total_ms": [10.0, 55.2, 30.0, 20.0, 21.0, np.nan],
                       "v_flyby_kms": [5.2, 6.0, 7.0, 34.3, 20.0, 3.0],
                       "departure_index": [0, 3, 5, 1, 2, 4]})
    cr.to_parquet(tmp_path / "cr.parquet")
    inp = {"impulsive_cr3bp": str(tmp_path / "cr.parquet")}
    text, share = rp.MEASURES["long_tof_share"](inp, {})
    assert share == 50.0 and "1 of 2 pairs" in text          # X needs >= 125 d, 2011 GA does not
    text, n = rp.MEASURES["asteroid_2011ga"](inp, {"departures": {"n_points": 9}})
    assert n == 3.0 and "L1: 3 of 9 departure points, 10.0-55.2 m/s, 99.5-150.0 d" == text
    text, _ = rp.MEASURES["flyby_speeds"](inp, {})
    assert text.startswith("5.2-34.3 km/s (5 feasible rows)")


def test_thruster_row_is_the_smallest_budget_that_recovers_the_baseline_count(tmp_path):
    """nav_thruster_accuracy: the baseline scenario (the run's V_lim and budget) against each thruster scenario by
    the study's criterion (best case 3-sigma < accurate_km); reached at the first budget whose count matches it,
    infinite (so 'differs', not 'compare') when no budget tried does."""
    def oc(label, sma):
        return [{"scenario": label, "designation": f"A{i}", "lpoint": "L1", "best_sma_3sigma_km": v,
                 "outcome": "all" if v < 100 else "none"} for i, v in enumerate(sma)]

    rows = oc("vlim11", [50, 60, 70, 500]) + oc("thruster5_dv80", [50, 300, 400, 500]) + \
        oc("thruster5_dv110", [50, 60, 99, 500])
    pd.DataFrame(rows).to_parquet(tmp_path / "sc.parquet")
    cfg = {"navigation": {"vlim": 11, "accurate_km": 100, "dv_magnitude_pct": 1, "dv_budget_ms": 80,
                          "scenarios": {"thruster_pct": [5], "thruster_dv_budget_ms": [80, 110]}}}
    spec = [r for r in rp.load_spec() if r["key"] == "nav_thruster_accuracy"]
    inp = {"navigation_scenarios": str(tmp_path / "sc.parquet")}
    text, num = rp.MEASURES["nav_thruster_accuracy"](inp, cfg)
    assert num == 110 and "80 m/s 1 (1), 110 m/s 3 (3)" in text and "3 (3)" in text
    assert rp.table(inp, cfg, spec).loc[0, "status"] == "agrees"
    pd.DataFrame(oc("vlim11", [50, 60, 70, 500]) + oc("thruster5_dv80", [50, 300, 400, 500]) +
                 oc("thruster5_dv110", [50, 160, 400, 500])).to_parquet(tmp_path / "sc.parquet")
    text, num = rp.MEASURES["nav_thruster_accuracy"](inp, cfg)
    assert num == float("inf") and "no budget tried" in text
    assert rp.table(inp, cfg, spec).loc[0, "status"] == "differs"
