"""Navigation numerics: Eq. 7 linear propagation vs full integration, estimator consistency over 2,000 runs,
B-plane frame, percentile vs 3-sigma ellipse, Gates process noise vs sampled execution errors, photometry."""
import numpy as np
import pandas as pd
import pytest

from neoflyby.dynamics.nbody import sample_orbit
from neoflyby.dynamics import nbody
from neoflyby.ephem.de421 import helio_ecl_state
from neoflyby.navigation import bplane
from neoflyby.navigation import montecarlo as mc
from neoflyby.navigation import photometry as ph
from neoflyby.navigation import reference
from neoflyby.navigation import schedule as sch

BODIES = ["mercury", "venus", "earth", "moon", "mars", "jupiter", "saturn", "uranus", "neptune"]
T0 = 7.3e8  # s past J2000 TDB (2023)


def _sc0():
    """A spacecraft 1.5e6 km beyond the Earth on the Sun-Earth line, moving with the Earth (an L2-like start)."""
    e = helio_ecl_state(399, T0)
    u = e[:3] / np.linalg.norm(e[:3])
    s = e.copy()
    s[:3] += 1.5e6 * u
    s[3:] *= 1.0 + 1.5e6 / np.linalg.norm(e[:3])
    return s


def test_linear_stm_propagation_matches_full_integration():
    """Eq. 7 for the study's 3-sigma initial errors (30 km, 30 cm/s) from an L2-like start near the Earth (the
    least linear part of a flyby trajectory): measured here 0.09 km after 30 days (deviation 1,000 km), 2.3 km
    after 60 days (3,900 km) and 86 km after 120 days (27,000 km, 0.3 %). Asserted: < 0.5 km at 30 d, < 5 km
    at 60 d, < 1 % of the deviation at 120 d."""
    ctx = nbody.make_context(bodies=BODIES, gr=True)
    s0 = _sc0()
    rng = np.random.default_rng(1)
    for days, lim_km, lim_rel in ((30, 0.5, 1.0), (60, 5.0, 1.0), (120, np.inf, 0.01)):
        tf = T0 + days * 86400.0
        Y = sample_orbit(ctx, T0, s0, np.array([tf]), stm=True)[0]
        Phi = Y[6:].reshape(6, 6)
        for _ in range(4):
            d = np.concatenate([rng.normal(size=3), rng.normal(size=3)])
            d[:3] *= 30.0 / np.linalg.norm(d[:3])
            d[3:] *= 3e-4 / np.linalg.norm(d[3:])
            full = sample_orbit(ctx, T0, s0 + d, np.array([tf]))[0]
            err = np.linalg.norm(full[:3] - (Y[:3] + Phi[:3] @ d))
            dev = np.linalg.norm(full[:3] - Y[:3])
            assert err < lim_km and err < lim_rel * dev, (days, err, dev)


@pytest.fixture(scope="module")
def synthetic_case(synthetic_inputs):
    """A 60-day flyby: the 'asteroid' crosses the spacecraft's end point at 8 km/s; H = 14 (seen days ahead)."""
    row, blk, grid, p, _ = synthetic_inputs
    ref = reference.build(row, blk, grid, BODIES, True)
    s = sch.build(ref, 14.0, 0.15, p, 11.0)
    P_ast = np.diag([50.0**2] * 3 + [1e-6] * 3)
    return ref, s, mc.Model(ref, s, p, P_ast), p


@pytest.fixture(scope="module")
def synthetic_inputs():
    """The synthetic case's trajectory row, asteroid ephemeris block, 30-min grid, navigation settings and a
    post-campaign entry (epoch = the flyby, asteroid state there, 50 km / 1 mm/s 1-sigma covariance)."""
    ctx = nbody.make_context(bodies=BODIES, gr=True)
    s0 = _sc0()
    tof = 60 * 86400.0
    sf = sample_orbit(ctx, T0, s0, np.array([T0 + tof]))[0]
    af = sf.copy()
    af[3:] += np.array([0.0, 6.0, 5.3])
    tt = T0 + tof + np.linspace(-2, 2, 9) * 86400.0
    A = sample_orbit(ctx, T0 + tof, af, tt)
    from neoflyby import timescales as ts

    blk = pd.DataFrame({"tdb_jd": ts.et_to_jd(tt), **{c: A[:, i] for i, c in enumerate(
        ["x_km", "y_km", "z_km", "vx_kms", "vy_kms", "vz_kms"])}})
    row = {"departure_tdb_jd": float(ts.et_to_jd(T0)), "tof_days": 60.0, "n_impulses": 1, "t_dv2_days": np.nan,
           **{f"dep_{c}": s0[i] for i, c in enumerate(["x_km", "y_km", "z_km", "vx_kms", "vy_kms", "vz_kms"])},
           **{f"dv1_in_{c}_ms": 0.0 for c in "xyz"}, **{f"dv2_in_{c}_ms": 0.0 for c in "xyz"}}
    grid = np.linspace(T0, T0 + tof, 60 * 48 + 1)
    import yaml

    from conftest import ROOT

    p = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())["navigation"]
    row |= {"designation": "synthetic", "ca_tdb_jd": float(ts.et_to_jd(T0 + tof)), "lpoint": "L2", "case": "min_dv",
            "H": 14.0, "G": 0.15}
    post = (T0 + tof, af, np.diag([50.0**2] * 3 + [1e-6] * 3))
    return row, blk, grid, p, post


def test_reference_reaches_the_asteroid_and_schedule_is_sane(synthetic_case):
    ref, s, _, _ = synthetic_case
    assert ref.nominal_miss_km < 1e-3
    assert 6.0 < s.visible_h < 60 * 24
    assert s.tcm1_idx.size >= 3 and s.tcm2_idx.size >= 1
    assert set(s.kind) >= {"asteroid"} and s.planet_share > 0.5
    assert np.all(np.diff(s.obs_idx) >= 0)


def test_estimator_covariance_matches_the_scatter_of_its_estimates(synthetic_case):
    """2,000 runs without TCMs: the filter's covariance at the flyby against the sample covariance of its errors
    (spacecraft position, asteroid position and the B-plane), within 10 %."""
    ref, s, model, _ = synthetic_case
    o = mc.simulate(model, "no_tcm", 2000, 11, 0.08)
    sd_p = np.sqrt(np.diag(o.P_final))
    sd_s = o.err_final.std(axis=0)
    for i in (0, 1, 2, 6, 7, 8):
        assert abs(sd_s[i] / sd_p[i] - 1) < 0.10, (i, sd_s[i], sd_p[i])
    C = model.C[model.kf]
    b_p = np.sqrt(np.diag(C @ o.P_final @ C.T))
    b_s = (o.err_final @ C.T).std(axis=0)
    assert np.all(np.abs(b_s / b_p - 1) < 0.10)


def test_guidance_beats_no_correction_and_respects_the_budget(synthetic_case):
    ref, s, model, _ = synthetic_case
    no = mc.summarize(mc.simulate(model, "no_tcm", 500, 5, 0.08))
    two = mc.summarize(mc.simulate(model, "two_tcm", 500, 5, 0.08))
    assert tuple(no) == mc.SUMMARY_COLS and tuple(two) == mc.SUMMARY_COLS   # the columns an all-invisible batch gets
    assert two["bplane_sma_3sigma_km"] < 0.1 * no["bplane_sma_3sigma_km"]
    assert two["over_budget_share"] < 0.05


def test_same_seed_same_result(synthetic_case):
    _, _, model, _ = synthetic_case
    a = mc.simulate(model, "two_tcm", 200, 9, 0.08)
    b = mc.simulate(model, "two_tcm", 200, 9, 0.08)
    assert np.array_equal(a.B, b.B)


@pytest.mark.parametrize("strategy", mc.STRATEGIES)
def test_shared_covariance_is_bit_identical_to_one_per_run(synthetic_case, strategy):
    """Until a run's own TCM, every run's covariance is the same matrix, held once; the outcome must equal, bit for
    bit, the simulation that carries a covariance per run from the start (every field of the Outcome); another
    seed must differ, so the comparison itself can fail."""
    _, _, model, _ = synthetic_case
    a = mc.simulate(model, strategy, 300, 21, 0.08)
    b = mc.simulate(model, strategy, 300, 21, 0.08, share_covariance=False)
    assert not mc.differing_fields(a, b), (strategy, mc.differing_fields(a, b))
    assert "B" in mc.differing_fields(a, mc.simulate(model, strategy, 300, 22, 0.08))


def test_case_model_cache_reuses_the_reference_and_changes_nothing(synthetic_inputs):
    """The scenarios' cache: a second V_lim reuses the case's reference (the same object) and yields the model,
    schedule and Monte Carlo outcome of a build without the cache, bit for bit."""
    from neoflyby.navigation import stage as ns

    row, blk, _, p, post = synthetic_inputs
    cache = {}
    a = ns.case_model(pd.Series(row), blk, post, p, 11.0, cache=cache)
    b = ns.case_model(pd.Series(row), blk, post, p, 13.0, cache=cache)
    c = ns.case_model(pd.Series(row), blk, post, p, 13.0)
    assert b[0] is a[0] and len(cache) == 1
    assert np.array_equal(b[1].obs_idx, c[1].obs_idx) and np.array_equal(b[2].P_ast_tf, c[2].P_ast_tf)
    assert np.array_equal(b[2].C, c[2].C)
    ob, oc = mc.simulate(b[2], "two_tcm", 200, 4, 0.08), mc.simulate(c[2], "two_tcm", 200, 4, 0.08)
    assert np.array_equal(ob.B, oc.B) and np.array_equal(ob.tcm2_dv, oc.tcm2_dv)


def test_bplane_frame_hand_built():
    S, T, R = bplane.frame([0.0, 10.0, 0.0])
    np.testing.assert_allclose(S, [0, 1, 0])
    np.testing.assert_allclose(T, [1, 0, 0])
    np.testing.assert_allclose(R, [0, 0, -1])
    np.testing.assert_allclose(bplane.projector([0.0, 10.0, 0.0]) @ np.array([5.0, 7.0, 3.0]), [5.0, -3.0])
    with pytest.raises(ValueError):
        bplane.frame([0.0, 0.0, 3.0])


def test_percentile_and_ellipse_for_gaussian_samples():
    rng = np.random.default_rng(2)
    B = rng.normal(size=(400_000, 2)) * 10.0
    a, b, _ = bplane.ellipse_3sigma(np.cov(B.T))
    assert abs(a / 30.0 - 1) < 0.01 and abs(b / 30.0 - 1) < 0.01
    # isotropic: |B| is Rayleigh, P(|B| <= r) = 1 - exp(-r^2 / 2 sigma^2) -> 99.7 % at 3.409 sigma
    assert abs(bplane.miss_percentile(B) / (10.0 * np.sqrt(-2 * np.log(0.003))) - 1) < 0.01
    B2 = rng.normal(size=(400_000, 2)) * np.array([40.0, 5.0])
    rot = np.array([[np.cos(0.5), -np.sin(0.5)], [np.sin(0.5), np.cos(0.5)]])
    a, b, ang = bplane.ellipse_3sigma(np.cov((B2 @ rot.T).T))
    assert abs(a / 120.0 - 1) < 0.01 and abs(b / 15.0 - 1) < 0.01
    assert abs(np.cos(ang - 0.5)) > 0.9999
    # strongly elongated: the 99.7th percentile of |B| tends to the major axis' 1-D 99.7 % point (2.97 sigma)
    assert 2.9 * 40 < bplane.miss_percentile(B2) < 3.05 * 40


def test_gates_process_noise_matches_sampled_execution_errors(synthetic_case):
    _, _, model, _ = synthetic_case
    rng = np.random.default_rng(4)
    dv = np.tile([0.010, -0.004, 0.002], (200_000, 1))
    err = model.executed(dv, rng) - dv
    Q = model.q_man(dv[:1])[0, 3:6, 3:6]
    S = np.cov(err.T)
    w = np.linalg.eigvalsh(Q)
    ws = np.linalg.eigvalsh(S)
    np.testing.assert_allclose(ws, w, rtol=0.02)


def test_photometry_reference_values():
    assert abs(ph.hg_magnitude(15.0, 0.15, 1.0, 1.0, 0.0) - 15.0) < 1e-12
    # phase darkening: 30 deg costs about a magnitude for G = 0.15
    assert 0.9 < ph.hg_magnitude(15.0, 0.15, 1.0, 1.0, np.radians(30)) - 15.0 < 1.4
    # Jupiter at opposition (r 5.2, Delta 4.2 au) is about -2.7
    assert abs(ph.planet_magnitude(5, 5.2, 4.2, 0.0) + 2.7) < 0.1
    assert abs(ph.planet_magnitude(2, 0.72, 0.28, np.radians(90)) - (-4.47 + 5 * np.log10(0.72 * 0.28)
                                                                       + 0.0103 * 90 + 5.7e-5 * 8100)) < 1e-9


def test_ground_campaign_searches_back_to_the_last_catalogued_observation(catalog):
    """2018 CC14 (a 2023-11 departure) is brighter than V 22 at elongation >= 50 deg only in 2020-2021: a
    400-day window before departure misses it; a window back to the catalogue's last observation finds it,
    starts after that observation, and shrinks the 3-sigma. A departure before the first night after the last
    observation has no campaign at all."""
    from conftest import state_of

    from neoflyby import timescales as ts
    from neoflyby.dynamics import nbody
    from neoflyby.navigation import ground
    from neoflyby.navigation.stage import _last_obs_jd

    et0, s0, row = state_of(catalog, "2018 CC14")
    last = _last_obs_jd(row["last_obs"])
    ctx = nbody.make_context()
    t_dep = float(ts.jd_to_et(2460260.0))                       # 2023-11-11 TDB
    P = np.diag([1e10, 1e10, 1e10, 1e-4, 1e-4, 1e-4])          # km^2, km^2/s^2: 1e5 km, 10 m/s (1 sigma)
    p = {"search_days": 400, "v_max": 22, "min_elongation_deg": 50, "n_obs": 10, "sigma_3sigma_arcsec": 0.388}
    known = ground.Known(row["H"], row["G"], row["arc_days"], last)
    short = ground.campaign(ctx, s0, et0, t_dep, P, known, p)
    long = ground.campaign(ctx, s0, et0, t_dep, P, known, p | {"search_days": 4400},
                           not_before_tdb_jd=float(row["epoch_tdb_jd"]))
    assert not short["observable"]
    assert long["observable"] and long["n_campaign_obs"] >= 1
    assert long["window_start_tdb_jd"] > max(last, float(row["epoch_tdb_jd"]))
    assert long["sigma3_after_km"] < 0.95 * long["sigma3_before_km"]
    early = ground.campaign(ctx, s0, et0, float(ts.jd_to_et(last)), P, known, p | {"search_days": 4400})
    assert not early["observable"] and early["sigma3_after_km"] == early["sigma3_before_km"]
    # nothing before the catalogue's date either: a campaign that must end before it has no night at all
    past = ground.campaign(ctx, s0, et0, float(ts.jd_to_et(2459300.0)), P, known, p | {"search_days": 4400},
                           not_before_tdb_jd=2459400.0)
    assert not past["observable"]


def test_navigation_diagnosis_covariance_matches_the_sampled_uncorrected_flyby(synthetic_case):
    """The diagnosis' no-TCM B-plane 3-sigma, from covariances alone, against the 3-sigma of 4,000 sampled runs
    without TCMs (the Monte Carlo's truth), within 5 %; and deep-space navigation never makes knowledge worse."""
    from neoflyby.diagnostics.navigation_cases import case_facts

    _, _, model, _ = synthetic_case
    f = case_facts(model)
    no = mc.summarize(mc.simulate(model, "no_tcm", 4000, 3, 0.08))
    assert abs(f["b3"] / no["bplane_sma_3sigma_km"] - 1) < 0.05, (f["b3"], no["bplane_sma_3sigma_km"])
    assert f["b3"] >= max(f["sc3"], f["ast3"]) * (1 - 1e-9)
    assert f["dsn_gain"] >= 1.0 - 1e-9
    assert 0.0 <= f["inner"] <= 1.0
    # the relative estimation error at the first asteroid observation: an observation never loses knowledge,
    # and before it the knowledge of the miss is no better than the truth's spread without any TCM
    assert np.isfinite(f["rel_first"]) and f["rel_first"] <= f["rel_before"] * (1 + 1e-9)
    assert f["rel_before"] <= f["b3"] * (1 + 1e-6)


def test_tcm2_bound_straight_line_agrees_with_the_stms_and_matches_the_sampled_deviation(synthetic_case):
    """The per-case TCM2 bound (issue 33): the deviation over the time to go (no model) within 10 % of the exact
    linear value from the state transition matrices; and the post-TCM1 3-sigma at detection, from covariances
    alone, within 10 % of the sampled 3-sigma of a Monte Carlo whose single TCM fires at the end of deep-space
    navigation with the same knowledge (no_relnav)."""
    from neoflyby.diagnostics.navigation_bound import tcm2_bound

    _, s, model, p = synthetic_case
    b = tcm2_bound(model, p["accurate_km"])
    assert abs(b["dv_straight_ms"] / b["dv_cancel_ms"] - 1) < 0.10, b
    nr = mc.summarize(mc.simulate(model, "no_relnav", 4000, 7, 10.0))
    assert abs(b["a3_at_detection_km"] / nr["bplane_sma_3sigma_km"] - 1) < 0.10, (b, nr["bplane_sma_3sigma_km"])


def test_first_tcm2_candidate_at_detection_sees_no_asteroid_observation(synthetic_inputs):
    """navigation.tcm2_first_at_detection: the candidates are the default ones with the detection epoch in front;
    a single TCM that cannot wait fires there with the deep-space knowledge only, so its B-plane 3-sigma is
    that of the no-relative-navigation strategy (same knowledge, a TCM one day later), within 10 %."""
    row, blk, grid, p, _ = synthetic_inputs
    ref = reference.build(row, blk, grid, BODIES, True)
    P_ast = np.diag([50.0**2] * 3 + [1e-6] * 3)
    s0 = sch.build(ref, 14.0, 0.15, p, 11.0)
    s1 = sch.build(ref, 14.0, 0.15, dict(p, tcm2_first_at_detection=True), 11.0)
    assert s1.tcm2_idx[0] == s1.det_idx and np.array_equal(s1.tcm2_idx[1:], s0.tcm2_idx)
    assert np.all(s1.obs_idx[s1.kind == "asteroid"] > s1.det_idx)      # nothing of the asteroid before it
    m1 = mc.Model(ref, s1, dict(p, tcm2_first_at_detection=True), P_ast)
    # a budget the next candidate exceeds: the single TCM fires at its first candidate
    one_det = mc.simulate(m1, "one_tcm", 2000, 5, 1e-9)
    assert np.all(np.isclose(one_det.tcm2_t, ref.tf - ref.times_s[s1.det_idx]))
    nr = mc.summarize(mc.simulate(m1, "no_relnav", 2000, 5, 1e-9))["bplane_sma_3sigma_km"]
    a_det = mc.summarize(one_det)["bplane_sma_3sigma_km"]
    assert abs(a_det / nr - 1) < 0.10, (a_det, nr)


def test_tcm1_threshold_counts_pairs_by_the_reproduction_rule():
    """The diagnostic's count: accurate (asteroid, L-point) pairs among visible rows, budget-respecting
    separately; a pair counts once however many of its cases are accurate; invisible rows never count."""
    import pandas as pd

    from neoflyby.diagnostics.tcm1_threshold import counts

    rows = pd.DataFrame({"designation": ["A", "A", "B", "C", "D"], "lpoint": ["L1", "L1", "L2", "L1", "L1"],
                         "visible": [True, True, True, True, False],
                         "bplane_sma_3sigma_km": [50.0, 20.0, 80.0, 150.0, 1.0],
                         "over_budget_share": [0.5, 0.0, 0.2, 0.0, 0.0]})
    assert counts(rows, 100.0, 0.1) == (2, 1)
    assert counts(rows, 60.0, 0.1) == (1, 1) and counts(rows, 100.0, 0.3) == (2, 2)


def test_tcm_budget_has_one_definition():
    """The dV left for the TCMs (budget - nominal dV - re-targeting) is computed by Reference.tcm_budget_ms
    only: no other module of the package subtracts the re-targeting dV itself (issue 35)."""
    import re
    from pathlib import Path

    import neoflyby
    from neoflyby.navigation.reference import Reference

    pkg = Path(neoflyby.__file__).parent
    pat = re.compile(r"-\s*(?:\w+\.)?retarget_dv_ms|retarget_dv_ms\s*[-+]")
    offenders = [str(p.relative_to(pkg)) for p in pkg.rglob("*.py")
                 if p.name != "reference.py" and pat.search(p.read_text())]
    assert not offenders, offenders
    ref = Reference.__new__(Reference)
    ref.retarget_dv_ms = 2.5
    assert ref.tcm_budget_ms(110.0, 47.5) == 60.0


def test_thruster_accuracy_scenarios_replace_the_magnitude_accuracy_only(synthetic_case):
    """navigation.scenarios.thruster_pct (02 Table 2): one two-TCM scenario per (accuracy, budget), labelled
    thruster<P>_dv<B> and drawing the baseline V_lim scenario's errors; the other scenarios' memo key parts are
    those of runs before the key existed; the scenario's settings differ from the run's in dv_magnitude_pct
    alone; and a 5 % thruster scatters the corrected flyby more than the 1 % one on the same draws."""
    from neoflyby.navigation import stage as ns

    ref, s, _, p = synthetic_case
    q = {**p, "scenarios": {**p["scenarios"], "thruster_pct": [5], "thruster_dv_budget_ms": [80, 110]}}
    scs = ns.Scenario.sensitivity(q)
    th = [x for x in scs if x.dv_magnitude_pct is not None]
    assert [(x.label, x.budget_ms, x.dv_magnitude_pct) for x in th] == [("thruster5_dv80", 80, 5), ("thruster5_dv110", 110, 5)]
    old = [x for x in ns.Scenario.sensitivity({**p, "scenarios": {k: v for k, v in p["scenarios"].items()
                                                                   if not k.startswith("thruster")}})]
    assert [x.key() for x in scs if x.dv_magnitude_pct is None] == [x.key() for x in old]
    assert all(len(x.key()) == 7 for x in old) and th[0].key()[-2:] == [5.0, f"vlim{p['vlim']:g}"]
    diff = {k for k in set(p) | set(th[0].settings(p)) if th[0].settings(p).get(k) != p.get(k)}
    assert diff == {"dv_magnitude_pct"} and old[0].settings(p) is p
    P_ast = np.diag([50.0**2] * 3 + [1e-6] * 3)
    one = mc.summarize(mc.simulate(mc.Model(ref, s, p, P_ast), "two_tcm", 2000, 3, 0.08))["bplane_sma_3sigma_km"]
    five = mc.summarize(mc.simulate(mc.Model(ref, s, th[0].settings(p), P_ast), "two_tcm", 2000, 3, 0.08))[
        "bplane_sma_3sigma_km"]
    assert five > 1.2 * one, (one, five)


def test_detection_fall_matches_the_information_form_of_the_least_squares_update(synthetic_case):
    """navigation.knowledge.detection_fall (the Monte Carlo table's rel_3s_*_detection_km): the B-plane 3-sigma
    knowledge just before and at the first asteroid observation, against the study's own update equation
    (02 section 4.2: P_new = (P_old^-1 + sum T^T Q^-1 T)^-1), evaluated in the a priori's whitened coordinates
    without any truncation, from the no-observation covariance at the same epoch: within 1 % (the model's
    information blocks drop eigen-directions below 1e-14 of the largest: 0.6 % at detection here). One grid
    step apart the two values differ by 3 %, so a wrong index fails; the knowledge never worsens."""
    from neoflyby.navigation import knowledge as kn

    _, s, model, _ = synthetic_case
    before, at = kn.detection_fall(model)
    k1 = int(s.obs_idx[s.kind == "asteroid"][0])
    for k, got in ((k1 - 1, before), (k1, at)):
        P = kn.covariance_at(model, k, False)
        J, _, _ = model.block(0, k, k)
        D = np.sqrt(np.diag(P))
        Pe = np.linalg.inv(np.linalg.inv(P / np.outer(D, D)) + J * np.outer(D, D)) * np.outer(D, D)
        exact = kn.bplane_sma3(model.C[k], Pe)
        assert abs(got / exact - 1) < 0.01, (k, got, exact)
    assert at <= before * (1 + 1e-9) and before / at > 1.02
