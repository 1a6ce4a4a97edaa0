"""The independent Cramér-Rao bound of the dual-flyby mass (neoflyby.diagnostics.mass_crb; issue 33, study 03
section 5.3.2): its variational sensitivities against a closed form, the bound against its definition and its
1/M law, the Sun's tide as a small correction, the tiers' order, the ode45 sampling emulation."""

import numpy as np
import pytest

from neoflyby.diagnostics import mass_crb as mc

GM8 = mc.G_KM * 1e8           # km^3/s^2 of a 1e8-kg asteroid
T60 = -86400.0 + 60.0 * np.arange(1, 8641)


@pytest.fixture(scope="module")
def study_8_91():
    fb = mc.Flyby.study(8.91)
    return fb, mc.sensitivities(fb, GM8, T60, gm_sun=0.0), mc.sensitivities(fb, GM8, T60)


def test_closed_form_tends_to_the_impulse_limit():
    """Far from the pass the straight-line closed form is the impulse approximation -4 t / (b v) (t >> b/v) and
    zero before it."""
    t = np.array([-5e4, -100.0, 1e3, 1e4, 4e5])
    j = mc.straight_line_dr_dgm(1.0, 8.91, t, 86400.0)
    assert abs(j[0]) < 1e-3 and abs(j[1]) < 1e-2
    assert j[2:] == pytest.approx(-4.0 * t[2:] / 8.91, rel=2e-3)


def test_variational_sensitivity_matches_the_closed_form_without_the_sun(study_8_91):
    fb, nosun, _ = study_8_91
    ref = mc.straight_line_dr_dgm(1.0, 8.91, T60, 86400.0)
    after = T60 > 10.0
    assert np.max(np.abs(nosun["dr_dgm"][after] / ref[after] - 1.0)) < 1e-8
    assert np.max(np.abs(nosun["dr_dgm"][~after] - ref[~after])) < 1e-6 * np.max(np.abs(ref))
    # no Sun: 2 b apart, moved only by the asteroid's own pull on the nominal (GM x |dR/dGM| < 2e-6 km)
    assert nosun["range_km"] == pytest.approx(2.0, abs=2e-6) and nosun["range_km"][0] != 2.0


def test_sensitivity_agrees_with_a_central_difference_of_the_range():
    """dR/dGM of the variational equations against (R(GM + h) - R(GM - h)) / 2h of two propagations from the same
    state at -T_c1 (the Sun on)."""
    fb = mc.Flyby.study(7.89)
    t = np.array([-3600.0, 3600.0, 86400.0, 432000.0])
    s = mc.sensitivities(fb, GM8, t)
    from scipy.integrate import solve_ivp

    y0 = mc.initial_states(fb, GM8)
    h = 1e4 * GM8            # still linear (GM / (b v^2) ~ 1e-9) and far above the propagations' round-off
    rng = []
    for g in (GM8 + h, GM8 - h):
        f = mc._nominal_rhs(g, mc.GM_SUN)
        row = []
        for x in t:          # each sample by its own propagation from -T_c1, the pass resolved
            y = y0
            for a, b in mc._segments(fb):
                if a >= x:
                    break
                b = min(b, x)
                # a state-only propagation needs a step cap after the pass too: its error control lets the
                # mm-level difference between the two runs drift by 4 % over a day with free steps
                y = solve_ivp(f, (a, b), y, method="DOP853", rtol=1e-12, atol=1e-14,
                              max_step=min(mc._max_step(fb, a, b), 600.0)).y[:, -1]
            row.append(np.linalg.norm(y[0:3] - y[6:9]))
        rng.append(np.array(row))
    fd = (rng[0] - rng[1]) / (2 * h)
    assert fd[1:] == pytest.approx(s["dr_dgm"][1:], rel=1e-4)
    assert abs(fd[0]) < 1e-3 * abs(fd[-1])          # before the pass: nothing yet


def test_the_suns_tide_is_a_small_correction(study_8_91):
    """In the study's radial geometry the tide changes the sensitivity by (n t)^2-order terms: < 1 % over 5 days."""
    _, nosun, sun = study_8_91
    after = T60 > 10.0
    d = np.abs(sun["dr_dgm"][after] / nosun["dr_dgm"][after] - 1.0)
    assert 1e-5 < d.max() < 1e-2


def test_bound_is_its_definition_falls_as_one_over_mass_and_orders_the_tiers(study_8_91):
    _, _, s = study_8_91
    sig = 0.82e-6    # km
    a = mc.crb(s, GM8, sig)
    assert a == pytest.approx(sig / np.sqrt(np.sum(s["dr_dgm"] ** 2)) / GM8, rel=1e-12)
    s9 = mc.sensitivities(mc.Flyby.study(8.91), 10 * GM8, T60)
    assert mc.crb(s9, 10 * GM8, sig) == pytest.approx(a / 10.0, rel=1e-4)
    # the closed form of the impulse limit: sigma / (GM * 4/(b v) * sqrt(sum t_i^2)), t_i > 0
    tp = T60[T60 > 0]
    assert a == pytest.approx(sig / (GM8 * 4.0 / 8.91 * np.sqrt(np.sum(tp ** 2))), rel=2e-2)
    common, rel = mc.crb(s, GM8, sig, "gm+common"), mc.crb(s, GM8, sig, "gm+relative")
    assert a < common < rel
    assert mc.crb(s, GM8, sig, "gm+common", prior_pos_km=1e-6, prior_vel_kms=1e-12) == pytest.approx(a, rel=1e-6)
    with pytest.raises(ValueError):
        mc.crb(s, GM8, sig, "mass only")


def test_ode45_instants_follow_the_step_sequence():
    fb = mc.Flyby.study(8.91)
    one, four = mc.ode45_instants(fb, GM8), mc.ode45_instants(fb, GM8, refine=4)
    assert one[0] == -fb.before_s and one[-1] == pytest.approx(fb.after_s) and np.all(np.diff(one) > 0)
    assert len(four) == 4 * (len(one) - 1) + 1 and set(one) <= set(four)
    assert len(one) < 100          # at RelTol 1e-3 the smooth heliocentric motion needs few steps
    tight = mc.ode45_instants(fb, GM8, rtol=1e-9, atol=1e-12)
    assert len(tight) > len(one)


def test_against_pipeline_puts_each_summary_row_beside_its_bound():
    import pandas as pd

    summ = pd.DataFrame([{"designation": "X", "case": "nominal", "model_side": "noise_free", "true_mass_kg": 1e9,
                          "flyby_km": 1.0, "v_rel_kms": 8.91, "rel_err_rms": 0.01}])
    est = pd.DataFrame([{"designation": "X", "case": "nominal", "isr_sigma_mm": s} for s in (0.8, 0.84)])
    d = mc.against_pipeline(summ, est, cadence_s=600.0)
    fb = mc.Flyby.study(8.91)
    want = mc.crb(mc.sensitivities(fb, mc.G_KM * 1e8, -86400.0 + 600.0 * np.arange(1, 865)), mc.G_KM * 1e9, 0.82e-6)
    assert d.loc[0, "crb_rel"] == pytest.approx(want, rel=1e-9) and d.loc[0, "isr_sigma_mm"] == pytest.approx(0.82)
    assert d.loc[0, "ratio"] == pytest.approx(0.01 / want, rel=1e-9)


def test_the_stages_estimator_at_ode45_instants_reaches_the_bound():
    """Issue 33's sampling hypothesis uses the stage's estimator at other instants: with the noise-free model side
    (ordinary least squares) its RMS error over 40 runs at a mass where the bound is about 3 % must be the bound
    within the scatter of an RMS of 40 draws (+-35 % at about 3 sigma): an estimator that beats the bound, or
    one far above it, is wrong."""
    from neoflyby.diagnostics import mass_figure as mf

    t = mf.instants(8.91, 1.0, "ode45")
    assert 8 <= len(t) <= 40 and np.all(np.diff(t) > 0) and t[0] > -86400.0 and abs(t[-1] - 5 * 86400.0) < 1e-6
    m = 1e9
    bound = mc.crb(mc.sensitivities(mc.Flyby.study(8.91, 1.0), mc.G_KM * 1e8, t), mc.G_KM * m, 0.82e-6)
    assert 0.01 < bound < 0.1
    d = mf.fit_runs(8.91, 1.0, m, 0.82, t, 40, [7], sides=("noise_free",))["noise_free"]
    rms = float(np.sqrt(np.mean(((d["est_kg"] - m) / m) ** 2)))
    assert 0.65 < rms / bound < 1.35, (rms, bound)


def test_floor_is_the_lowest_mass_from_which_every_larger_one_passes():
    from neoflyby.diagnostics import mass_figure as mf

    m = [1e6, 2e6, 4e6, 8e6, 1.6e7]
    assert mf.floor(m, [False, True, False, True, True]) == 8e6      # a lucky low mass does not lower the floor
    assert mf.floor(m[::-1], [True, True, False, True, False]) == 8e6
    assert np.isnan(mf.floor(m, [True, True, True, True, False]))


def test_ranging_reach_counts_a_range_only_when_every_shorter_one_passes():
    from neoflyby.diagnostics.ranging_reach import max_range

    assert max_range([10, 20, 40, 80], [0.99, 0.985, 0.5, 0.99], 0.98) == 20.0
    assert max_range([10, 20], [0.97, 1.0], 0.98) == 0.0
