"""Tours and mass stage (study 03): each numerical piece against an independent result."""

import numpy as np
import pytest

from neoflyby import elements
from neoflyby import timescales as ts
from neoflyby.constants import AU_KM, DAY_S, GM_SUN
from neoflyby.dynamics import nbody
from neoflyby.tours import approach as ap
from neoflyby.mass import dual_flyby as dfm
from neoflyby.tours import initial_orbits as iog
from neoflyby.mass import lidar as L
from neoflyby.tours import phasing, search


def _random_neas(n, seed):
    rng = np.random.default_rng(seed)
    a = rng.uniform(0.7, 2.2, n)
    q = rng.uniform(0.5, 1.3, n)
    q = np.minimum(q, 0.98 * a)
    e = 1 - q / a
    return np.column_stack([a, e, rng.uniform(0, 25, n), rng.uniform(0, 360, n), rng.uniform(0, 360, n)])


def _brute_moid(io_a, io_e, io_w_deg, el_deg, n=1500):
    """Dense two-dimensional scan of the distance between the two orbits (au)."""
    E = np.linspace(0, 2 * np.pi, n, endpoint=False)

    def pts(a, e, i, O, w):
        i, O, w = np.deg2rad([i, O, w])
        x, y = a * (np.cos(E) - e), a * np.sqrt(1 - e * e) * np.sin(E)
        cO, sO, cw, sw, ci, si = np.cos(O), np.sin(O), np.cos(w), np.sin(w), np.cos(i), np.sin(i)
        P = np.array([cO * cw - sO * sw * ci, sO * cw + cO * sw * ci, sw * si])
        Q = np.array([-cO * sw - sO * cw * ci, -sO * sw + cO * cw * ci, cw * si])
        return np.outer(x, P) + np.outer(y, Q)

    A = pts(io_a, io_e, 0.0, 0.0, io_w_deg)
    B = pts(*el_deg)
    d2 = (A[:, None, :] - B[None, :, :]) ** 2
    return float(np.sqrt(d2.sum(axis=2).min()))


def test_io_grid_matches_the_study_definition():
    rp, ra, w, a, e = iog.grid(0.8, 1.2, 0.05, 5.0)
    assert len(rp) == 9 + 36 * 72
    assert np.all(rp <= ra) and np.allclose(a, 0.5 * (rp + ra))
    with pytest.raises(ValueError, match="argp_step_deg"):
        iog.grid(0.8, 1.2, 0.05, 7.0)


def test_annulus_bound_is_a_lower_bound_and_census_is_exact():
    el = _random_neas(60, 3)
    rp, ra, w, a, e = iog.grid(0.9, 1.1, 0.1, 45.0)
    el_rad = np.ascontiguousarray(np.column_stack([el[:, :2], np.deg2rad(el[:, 2:])]))
    pairs = np.unique(np.column_stack([rp, ra]), axis=0)
    lb = iog.annulus_lower_bound(el_rad, np.ascontiguousarray(pairs[:, 0]), np.ascontiguousarray(pairs[:, 1]), 4096)
    D_full, n_full = iog.census(iog.IOGrid(rp, ra, w, a, e), el, 0.05, 96, use_bound=False)
    D_b, n_b = iog.census(iog.IOGrid(rp, ra, w, a, e), el, 0.05, 96, use_bound=True)
    assert n_b < n_full
    # the bound never exceeds the MOID of any IO of its (rp, ra) pair
    for k, (p_rp, p_ra) in enumerate(pairs):
        rows = np.flatnonzero((rp == p_rp) & (ra == p_ra))
        assert np.all(lb[:, k][None, :] <= D_full[rows] + 1e-12)
    # identical counts below the threshold with and without the bound
    assert np.array_equal(np.nan_to_num(D_b, nan=1.0) < 0.05, D_full < 0.05)
    # independent brute-force MOID on a sample of pairs
    rng = np.random.default_rng(0)
    for i, j in zip(rng.integers(0, len(rp), 12), rng.integers(0, len(el), 12)):
        assert D_full[i, j] == pytest.approx(_brute_moid(a[i], e[i], w[i], el[j]), abs=3e-4)


@pytest.mark.parametrize("threshold", [0.01, 0.05])
def test_orbit_bound_is_a_lower_bound_and_keeps_every_pair_below(threshold):
    el = _random_neas(300, 11)
    el[:, 2] = np.linspace(0.2, 12.0, len(el))            # low inclinations: many points near the ecliptic
    rp, ra, w, a, e = iog.grid(0.8, 1.2, 0.1, 20.0)      # up to e = 0.2: the angular term of the bound counts
    m = rp.size
    el_io = np.ascontiguousarray(np.column_stack([a, e, np.zeros(m), np.zeros(m), np.deg2rad(w)]))
    el_rad = np.ascontiguousarray(np.column_stack([el[:, :2], np.deg2rad(el[:, 2:])]))
    D_full, _ = iog.census(iog.IOGrid(rp, ra, w, a, e), el, threshold, 96, use_bound=False)
    lb = iog.orbit_lower_bound(el_io, el_rad, np.ones((m, len(el)), dtype=np.bool_), threshold, 4096)
    above = lb > threshold
    assert above.sum() > 0.3 * above.size             # it excludes most pairs ...
    assert np.all(lb[above] <= D_full[above] + 1e-12)  # ... each with a true lower bound of its MOID
    assert not np.any(above & (D_full < threshold))    # and never a pair below the threshold
    D_b, n_b = iog.census(iog.IOGrid(rp, ra, w, a, e), el, threshold, 96, use_bound=True)
    assert n_b < (~above).sum() + 1
    assert np.array_equal(np.nan_to_num(D_b, nan=1.0) < threshold, D_full < threshold)
    assert np.array_equal(D_b[~np.isnan(D_b)], D_full[~np.isnan(D_b)])


def test_top_pairs_rank_by_the_best_orbit():
    rp = np.array([1.0, 1.0, 1.0, 1.05])
    ra = np.array([1.0, 1.1, 1.1, 1.1])
    below = np.array([[1, 1, 1, 0], [1, 1, 0, 0], [0, 0, 1, 1], [1, 0, 0, 0]], dtype=bool)
    rank, union = iog.top_pairs(rp, ra, below, 2)
    # (1.0, 1.0): one orbit with 3; (1.0, 1.1): best orbit 2, union 4; (1.05, 1.1): 1
    assert list(union) == [3, 4, 4, 1] and list(rank) == [1, 2, 2, 3]


def test_node_passages_are_at_the_nodes():
    el = np.array([[1.3, 0.2, 12.0, 40.0, 70.0, 10.0], [0.9, 0.3, 5.0, 200.0, 300.0, 250.0]])
    ep = np.array([2458666.5, 2458666.5])
    ev = phasing.node_passages(el, ep, 2459000.0, 2460500.0)
    assert ev.t_jd.size >= 6 and np.all(np.diff(ev.t_jd) >= 0)
    for k in range(ev.t_jd.size):
        j = ev.ast[k]
        a, e, i, O, w, M = el[j]
        n_deg = np.rad2deg(np.sqrt(GM_SUN / (a * AU_KM) ** 3) * DAY_S)
        s = elements.kepler_to_cartesian(a * AU_KM, e, i, O, w, M + n_deg * (ev.t_jd[k] - ep[j]), GM_SUN)[0]
        assert abs(s[2]) < 1.0                                  # km: on the ecliptic
        assert np.linalg.norm(s[:3] - ev.r_km[k]) < 1.0
        assert (s[5] > 0) == (ev.node[k] == 0)                  # ascending: moving north


def test_phasing_flags_a_spacecraft_at_the_node():
    el = np.array([[1.0, 0.0001, 8.0, 30.0, 0.0, 0.0]])
    ev = phasing.node_passages(el, np.array([2459000.5]), 2459000.5, 2459400.5)
    k = 0
    # an IO equal to the asteroid's orbit projected: spacecraft exactly at the node point at that time
    lon = np.rad2deg(np.arctan2(ev.r_km[k, 1], ev.r_km[k, 0]))
    n_deg = np.rad2deg(np.sqrt(GM_SUN / AU_KM**3) * DAY_S)
    M0 = lon - n_deg * (ev.t_jd[k] - 2459000.5)
    ph = phasing.phased(ev, 1.0, 0.0, 0.0, np.array([M0, M0 + 10.0]), 2459000.5, 0.01)
    assert ph[0, k] and not ph[1, k]


def test_lambert_legs_reach_their_end_point_when_propagated():
    ctx = nbody.make_context(bodies=[], gr=False)
    r1 = np.array([AU_KM, 0.0, 0.0])
    r2 = 1.1 * AU_KM * np.array([np.cos(2.2), np.sin(2.2), 0.02])
    for tof_days, revs in ((150.0, 0), (700.0, 1)):
        opts = search.lambert_options(r1, r2, tof_days * DAY_S, 1)
        assert opts
        for v1, v2, M in opts:
            y = nbody.propagate_state(ctx, 0.0, np.concatenate([r1, v1]), tof_days * DAY_S, rtol=1e-12)
            assert np.linalg.norm(y[:3] - r2) < 1.0                  # km
            assert np.linalg.norm(y[3:] - v2) < 1e-6
        assert max(M for *_, M in opts) == revs


def test_tree_search_respects_its_limits():
    el = np.array([[1.05, 0.05, 6.0, 10.0 * k, 30.0 * k, 20.0 * k] for k in range(8)])
    ev = phasing.node_passages(el, np.full(8, 2459000.5), 2459000.5, 2459900.5, 0.9, 1.2)
    st = search.Settings(dv_max_kms=3.0, vflyby_max_kms=12.0, beam_width=20, tour_max_days=900)
    cache = search.EdgeCache(ev, st)

    def io_state(t):
        return phasing.io_states(1.0, 0.0, 0.0, [0.0], 2459000.5, [t])[0, 0]

    found = search.search(ev, np.arange(ev.t_jd.size), io_state, 2459000.5, st, cache)
    assert found
    for p in found:
        assert p.dv_total < st.dv_max_kms and max(p.vrel) < st.vflyby_max_kms
        assert len({int(ev.ast[k]) for k in p.events}) == len(p.events)
        assert np.all(np.diff(ev.t_jd[p.events]) >= st.leg_min_days)


# ---------------------------------------------------------------- dual flyby


def test_dual_flyby_without_asteroid_matches_two_kepler_orbits():
    r = np.array([AU_KM, 0.0, 0.0])
    v = np.array([1.0, 29.0, 4.0])
    y0 = dfm.state_at_flyby(r, v, 8.0, 1.0)
    t = np.array([2 * 86400.0, 5 * 86400.0])
    R = dfm.ranges_km(y0, 0.0, t, 0.0)
    xa, va = y0[12:15], y0[15:18]
    x2, v2 = xa + y0[0:3], va + y0[3:6]
    x1, v1 = x2 + y0[6:9], v2 + y0[9:12]

    def kep(x, v, dt):
        el = elements.cartesian_to_kepler(np.concatenate([x, v]), GM_SUN)
        n = np.rad2deg(np.sqrt(GM_SUN / el["a_km"][0] ** 3))
        return elements.kepler_to_cartesian(el["a_km"][0], el["e"][0], el["i_deg"][0], el["node_deg"][0],
                                            el["peri_deg"][0], el["M_deg"][0] + n * dt, GM_SUN)[0, :3]

    for k, dt in enumerate(t):
        ref = np.linalg.norm(kep(x1, v1, dt) - kep(x2, v2, dt))
        assert R[k] == pytest.approx(ref, abs=2e-7)      # km; the Kepler reference itself is good to ~1e-8 km


def test_flyby_deflection_matches_the_hyperbola():
    """Velocity kick of one spacecraft = 2 v_inf / e of its two-body hyperbola about the asteroid."""
    r = np.array([AU_KM, 0.0, 0.0])
    v = np.array([0.0, 29.0, 3.0])
    mass = 1e13
    gm = dfm.G_KM3_KG_S2 * mass
    y0 = dfm.state_at_flyby(r, v, 6.0, 2.0)
    start = dfm.propagate(y0, 0.0, -2000.0, 0.0)       # same state before the flyby for both runs
    a = dfm.propagate(start, -2000.0, 2000.0, gm)
    b = dfm.propagate(start, -2000.0, 2000.0, 0.0)
    kick = np.linalg.norm((a[3:6] + a[15:18]) - (b[3:6] + b[15:18]))
    s, w = y0[0:3], y0[3:6]
    vinf, bimp = np.linalg.norm(w), np.linalg.norm(np.cross(s, w)) / np.linalg.norm(w)
    e = np.sqrt(1 + (bimp * vinf**2 / gm) ** 2)
    assert kick == pytest.approx(2 * vinf / e, rel=2e-3)


def test_mass_fit_recovers_the_mass_from_noise_free_ranges():
    r = np.array([AU_KM, 0.0, 0.0])
    v = np.array([1.0, 29.0, 4.0])
    win = dfm.Window(cadence_s=1800.0)
    grid = dfm.FitGrid(n_coarse=13, n_fine=11, n_refine=3)
    est, signal = dfm.estimate(dfm.Flyby(r, v, 8.0, 1.0, 3e10), 1e-9, win, grid, np.random.default_rng(0), 1)
    assert est[0] == pytest.approx(3e10, rel=0.02)
    assert signal > 1.0                       # mm


def test_model_ranges_interpolant_matches_propagation_at_every_test_mass():
    """The separation interpolated in GM (5 Chebyshev-Lobatto nodes over [0, 1e16 kg]) gives the propagated
    range within 1e-5 mm (a 1e-5 of the ISR noise) from 1e4 to 1e16 kg, at 1 and 10 km at 5 km/s; the
    range itself interpolated the same way is off by metres at 1 km (why the vector is interpolated)."""
    r = np.array([AU_KM, 0.0, 0.0])
    v = np.array([1.0, 29.0, 4.0])
    win = dfm.Window(cadence_s=1800.0)
    t = win.grid()
    for b in (1.0, 10.0):
        y0 = dfm.propagate(dfm.state_at_flyby(r, v, 5.0, b), 0.0, -win.before_s, dfm.G_KM3_KG_S2 * 1e12)
        model = dfm.ModelRanges(y0, -win.before_s, t, 1e16, 5)
        assert model.n_propagations == 5
        for z in (0.0, 1e4, 3.3e9, 1e12, 7e14, 1e16):
            direct = dfm.ranges_km(y0, -win.before_s, t, dfm.G_KM3_KG_S2 * z)
            assert model.deviation_km(z, direct) < 1e-11, (b, z)
        assert np.array_equal(model.unperturbed_km, dfm.ranges_km(y0, -win.before_s, t, 0.0))
        if b == 1.0:
            x = -np.cos(np.pi * np.arange(5) / 4)
            r0 = model.unperturbed_km
            D = [dfm.ranges_km(y0, -win.before_s, t, dfm.G_KM3_KG_S2 * 1e16 * 0.5 * (xi + 1)) - r0 for xi in x]
            C = np.polynomial.chebyshev.chebfit(x, np.array(D), 4)
            z = 7e14
            direct = dfm.ranges_km(y0, -win.before_s, t, dfm.G_KM3_KG_S2 * z)
            assert np.max(np.abs(r0 + np.polynomial.chebyshev.chebval(2 * z / 1e16 - 1, C) - direct)) > 1e-3
    with pytest.raises(ValueError, match="outside the model's range"):
        model(2e16)
    with pytest.raises(ValueError, match="n_nodes"):
        dfm.ModelRanges(y0, -win.before_s, t, 1e16, 2)


def test_interpolated_model_ranges_give_the_estimates_of_propagated_ones(monkeypatch):
    """Fits against the interpolant and against a propagation per test mass give the same estimates (both
    model sides, same noise draws); past the check tolerance the fits propagate every test mass."""
    r = np.array([AU_KM, 0.0, 0.0])
    v = np.array([1.0, 29.0, 4.0])
    win = dfm.Window(cadence_s=3600.0)
    sides = ("eq16", "noise_free")
    runs = {}
    for n in (5, 0):
        info = {}
        grid = dfm.FitGrid(n_coarse=13, n_fine=7, n_refine=2, n_nodes=n)
        runs[n] = dfm.estimate(dfm.Flyby(r, v, 8.0, 1.0, 3e9), 0.5, win, grid, tuple(np.random.default_rng(k) for k in range(2)),
                               3, sides, info)[0], info
    for s in sides:
        assert np.array_equal(runs[5][0][s], runs[0][0][s])
    assert runs[5][1]["interpolated"] and runs[5][1]["n_propagations"] == 5 and runs[5][1]["model_dev_km"] < 1e-11
    assert not runs[0][1]["interpolated"] and runs[0][1]["n_propagations"] > 13 and runs[0][1]["model_dev_km"] == 0.0
    monkeypatch.setattr(dfm, "INTERPOLANT_TOL_KM", 0.0)          # no interpolant passes: propagate everything
    info = {}
    est = dfm.estimate(dfm.Flyby(r, v, 8.0, 1.0, 3e9), 0.5, win, dfm.FitGrid(n_coarse=13, n_fine=7, n_refine=2),
                       tuple(np.random.default_rng(k) for k in range(2)), 3, sides, info)[0]
    assert not info["interpolated"] and 0.0 < info["model_dev_km"] < 1e-11
    for s in sides:
        assert np.array_equal(est[s], runs[0][0][s])


def test_shared_model_ranges_change_no_estimate_and_save_propagations():
    """Both model sides of one flyby against one ModelRanges give, bit for bit, the estimates of one call per
    side (which propagates every test mass of every fit), with fewer propagations than cost evaluations."""
    r = np.array([AU_KM, 0.0, 0.0])
    v = np.array([1.0, 29.0, 4.0])
    win = dfm.Window(cadence_s=3600.0)
    grid = dfm.FitGrid(n_coarse=13, n_fine=7, n_refine=2)
    sides = ("eq16", "noise_free")
    alone = {s: dfm.estimate(dfm.Flyby(r, v, 8.0, 1.0, 3e10), 0.5, win, grid, np.random.default_rng(k), 3, s)[0]
             for k, s in enumerate(sides)}
    shared, _ = dfm.estimate(dfm.Flyby(r, v, 8.0, 1.0, 3e10), 0.5, win, grid,
                             tuple(np.random.default_rng(k) for k in range(2)), 3, sides)
    for s in sides:
        assert np.array_equal(alone[s], shared[s])
    y0 = dfm.propagate(dfm.state_at_flyby(r, v, 8.0, 1.0), 0.0, -win.before_s, dfm.G_KM3_KG_S2 * 3e10)
    t = win.grid()
    model = dfm.ModelRanges(y0, -win.before_s, t, 1e16, 0)      # every test mass propagated, cached
    meas = model(3e10) + np.random.default_rng(1).normal(0.0, 5e-7, t.size)
    for _ in range(3):
        dfm.fit_mass(y0, -win.before_s, t, meas, grid, model=model)
    assert model.n_calls == 3 * (13 + 2 * 7) + 1 and model.n_propagations < model.n_calls / 2
    assert np.array_equal(model(1e9), dfm.ranges_km(y0, -win.before_s, t, dfm.G_KM3_KG_S2 * 1e9))
    with pytest.raises(ValueError, match="one generator per model side"):
        dfm.estimate(dfm.Flyby(r, v, 8.0, 1.0, 3e10), 0.5, win, grid, (np.random.default_rng(0),), 3, sides)


def test_periapsis_tends_to_the_impact_parameter():
    s = np.array([3.0, 100.0, 0.0])
    w = np.array([0.0, -9.0, 0.0])
    assert dfm.periapsis_km(s, w, 0.0) == pytest.approx(3.0)
    assert dfm.periapsis_km(s, w, 1e-12) == pytest.approx(3.0, rel=1e-6)
    assert dfm.periapsis_km(s, w, 50.0) < 3.0


# ---------------------------------------------------------------- LIDAR


def test_trigger_statistics_sum_to_the_any_trigger_probability():
    lid = L.Lidar(n_px=10)
    sig = np.random.default_rng(1).uniform(0, 0.05, 500)
    m = L.trigger_means(lid, sig, 1e6)
    K = 0.5 * (sig + 1e6 * lid.bin_ps * 1e-12) + lid.dcr_hz * lid.bin_ps * 1e-12
    assert m.sum() == pytest.approx(2 * lid.n_px * (1 - np.exp(-K.sum())), rel=1e-12)


def test_bright_return_is_detected_at_the_right_range():
    lid = L.Lidar(slope_max_deg=0.0, gate_ns=10.0)   # flat target facing the beam: no relief in the footprint
    rng = np.random.default_rng(4)
    thr, _ = L.dark_threshold(lid, 30, 3.0, rng, range_km=10.0, diameter_m=71.0)
    res = [L.simulate_ranging(lid, 1e-3, 10.0, 71.0, rng) for _ in range(15)]
    amp = np.array([a for a, _ in res])
    rng_err_m = np.array([(r - 10.0) * 1e3 for _, r in res])
    assert np.mean(amp > thr) >= 0.8
    assert np.median(np.abs(rng_err_m[amp > thr])) < 0.03         # m: the 100 ps pulse is 1.5 cm of range
    # sloped facets spread the return over the relief inside the footprint: a larger range scatter
    tilted = [L.simulate_ranging(L.Lidar(gate_ns=10.0), 1e-3, 10.0, 71.0, rng)[1] for _ in range(15)]
    assert np.std(tilted) * 1e3 > 3 * np.std(rng_err_m)


def test_isr_noise_is_millimetre_level_and_jitter_limited():
    rng = np.random.default_rng(5)
    # a 4 ns gate holds the unspread return and keeps the fits cheap
    e1 = np.array([L.simulate_isr(L.Lidar(gate_ns=4.0), 1e-6, 2.0, rng)[1] for _ in range(100)])
    e2 = np.array([L.simulate_isr(L.Lidar(gate_ns=4.0, jitter_ps=50.0), 1e-6, 2.0, rng)[1] for _ in range(100)])
    s1, s2 = e1.std() * 1e3, e2.std() * 1e3
    assert 0.1 < s1 < 5.0
    # a 50 ps jitter alone is 7.5 mm one-way; the measured noise must follow it
    assert s2 == pytest.approx(50e-12 * L.C_MS / 2 * 1e3, rel=0.3)


# ---------------------------------------------------------------- approach


def test_v_band_photon_flux_and_exposure_solution():
    v0 = 1.51e7 * 3640.0 * 0.16
    assert v0 == pytest.approx(8.8e9, rel=0.01)
    tot = ap.photon_flux_m2_s(0.0)
    assert tot > v0 and ap.photon_flux_m2_s(5.0) == pytest.approx(tot / 100.0)
    S, B, r = 3.0, 140.0, 5.0
    t = ap.exposure_for_snr(S, B, r, 3.0)
    assert S * t / np.sqrt(B * t + r * r) == pytest.approx(3.0, rel=1e-9)


def test_high_thrust_reachable_set_is_a_sphere_for_short_times():
    ctx = nbody.make_context(bodies=[], gr=False)
    et = float(ts.jd_to_et(2460000.5))
    s = np.array([AU_KM, 0.0, 0.0, 0.0, 29.78, 0.0])
    A, _ = ap.reachable_high(ctx, et, s, 1.0, 0.11, ap.fibonacci_sphere(40))
    sv = np.linalg.svd(A, compute_uv=False)
    assert sv == pytest.approx(np.full(3, 0.11 * 86400.0), rel=0.01)
    assert ap.covered(A, np.eye(3) * (0.11 * 86400.0 / 3.0 * 0.9) ** 2) > 1.0
    assert ap.covered(A, np.eye(3) * (0.11 * 86400.0 / 3.0 * 1.1) ** 2) < 1.0
    # a covariance thin to round-off (indefinite in its last digits) is handled, not refused
    thin = np.diag([1e4, 1e-20, -1e-18])
    assert ap.covered(A, thin) == pytest.approx(0.11 * 86400.0 / 300.0, rel=0.02)


def test_low_thrust_reachable_set_follows_half_a_t_squared():
    from neoflyby.dynamics import thrust

    ctx = nbody.make_context(bodies=[], gr=False)
    tctx = thrust.nbody_ctx([], False, 3000.0)
    et = float(ts.jd_to_et(2460000.5))
    s = np.array([AU_KM, 0.0, 0.0, 0.0, 29.78, 0.0])
    A, _ = ap.reachable_low(tctx, ctx, et, s, 1.0, 3e-3, 24.0, ap.fibonacci_sphere(30))
    expect = 0.5 * 3e-3 / 24.0 / 1000.0 * 86400.0**2          # km
    assert np.linalg.svd(A, compute_uv=False) == pytest.approx(np.full(3, expect), rel=0.02)


# ---------------------------------------------------------------- reference tour


def test_reference_tour_collocation_coasts_when_the_points_are_on_one_orbit():
    from neoflyby.tours import reference_tour as rt

    t = np.array([2460000.5, 2460200.5, 2460350.5, 2460500.5])
    n = np.rad2deg(np.sqrt(GM_SUN / (1.05 * AU_KM) ** 3) * DAY_S)
    S = elements.kepler_to_cartesian(1.05 * AU_KM, 0.05, 0, 0, 30, 10 + n * (t - t[0]), GM_SUN)
    earth = S[0, [0, 1, 3, 4]]
    io = S[1, [0, 1, 3, 4]]
    pts = [S[k, :2] for k in range(4)]
    res = rt.optimise(rt.Tour(t, pts, io), earth, rt.Engine(3e-3, 3000.0, 24.0), 6.0, 500, 1e-8)
    assert res.status == "Solve_Succeeded"
    assert res.dv_kms < 1e-3                                  # no thrust needed: < 1 m/s
    assert res.misses_km.max() < 2000.0                       # discretisation error of 6-day intervals
    # move the last two points off the orbit: thrust is needed, within its 1/r^2 bound
    pts2 = [p.copy() for p in pts]
    pts2[2] = pts2[2] + 0.01 * AU_KM
    pts2[3] = pts2[3] - 0.005 * AU_KM
    res2 = rt.optimise(rt.Tour(t, pts2, io), earth, rt.Engine(3e-3, 3000.0, 24.0), 6.0, 500, 1e-8)
    assert res2.status == "Solve_Succeeded" and res2.dv_kms > 0.1
    assert np.all(np.hypot(res2.u[:, 0], res2.u[:, 1]) <= 1 + 1e-6)
    assert res2.misses_km.max() < 2000.0
    assert np.all(np.diff(res2.state[:, 4]) <= 1e-9)          # mass never increases


def test_most_likely_distance_is_the_density_maximum():
    x = np.random.default_rng(1).rayleigh(8.0, 2000)           # mode of a Rayleigh distribution = its scale
    assert dfm.most_likely(x, 400) == pytest.approx(8.0, rel=0.1)


def test_eq16_model_side_noise_doubles_the_expected_cost_at_the_true_mass():
    """Eq. 15 at the true mass: E[cost] = N sigma^2 with a noise-free model, 2 N sigma^2 with Eq. 16's
    fresh model-side noise (independent draws); checked over 200 draws to 3 %."""
    r = np.array([1.4e8, 0.0, 0.0])
    va, vs = np.array([0.0, 25.0, 1.0]), np.array([0.0, 33.9, 1.0])
    win = dfm.Window(86400.0, 86400.0, 3600.0)
    t = win.grid()
    mass, sigma = 1e10, 1e-6                      # kg, km (1 mm)
    gm = dfm.G_KM3_KG_S2 * mass
    y0 = dfm.propagate(dfm.state_at_flyby(r, va, vs, 1.0), 0.0, -win.before_s, gm)
    truth = dfm.ranges_km(y0, -win.before_s, t, gm)
    rng = np.random.default_rng(5)
    c_free, c_eq16 = [], []
    for _ in range(200):
        meas = truth + rng.normal(0.0, sigma, truth.size)
        c_free.append(dfm.cost(y0, -win.before_s, t, meas, mass))
        c_eq16.append(dfm.cost(y0, -win.before_s, t, meas, mass, sigma, rng))
    n = t.size * 200
    assert abs(np.sum(c_free) / (n * sigma**2) - 1.0) < 0.03
    assert abs(np.sum(c_eq16) / (n * sigma**2) - 2.0) < 0.06
    with pytest.raises(ValueError, match="model_side"):
        dfm.estimate(dfm.Flyby(r, va, vs, 1.0, mass), 1.0, win, dfm.FitGrid(), rng, 1, "both")


def test_reference_tour_controls_close_on_the_flown_trajectory_within_10_m():
    """The collocation's 6-day intervals miss by hundreds of km when re-flown; after the closure the stored
    controls, flown once from the Earth by the independent validator, pass the initial orbit (position and
    velocity) and both flyby points within 0.01 km, with a control change far below the throttle."""
    from neoflyby.tours import reference_tour as rt

    t = np.array([2460000.5, 2460200.5, 2460350.5, 2460500.5])
    n = np.rad2deg(np.sqrt(GM_SUN / (1.05 * AU_KM) ** 3) * DAY_S)
    S = elements.kepler_to_cartesian(1.05 * AU_KM, 0.05, 0, 0, 30, 10 + n * (t - t[0]), GM_SUN)
    earth, io = S[0, [0, 1, 3, 4]], S[1, [0, 1, 3, 4]]
    pts = [S[k, :2] for k in range(4)]
    pts[2] = pts[2] + 0.01 * AU_KM
    pts[3] = pts[3] - 0.005 * AU_KM
    res = rt.optimise(rt.Tour(t, pts, io), earth, rt.Engine(3e-3, 3000.0, 24.0), 6.0, 500, 1e-8)
    assert res.misses_cum_km.max() > 10.0                        # the open-loop discretisation error
    closed, cl = rt.closed(res, rt.Tour(t, pts, io), rt.Engine(3e-3, 3000.0, 24.0))
    again = rt.validate(closed.t_jd, closed.state[0], closed.u, rt.Engine(3e-3, 3000.0, 24.0), rt.Tour(t, pts, io))
    assert again.max() < 0.02 and cl.misses_km.max() < 0.01, (again, cl.misses_km)
    assert cl.io_dv_miss_kms < 1e-6                              # 1 mm/s at the junction
    assert np.all(np.hypot(closed.u[:, 0], closed.u[:, 1]) <= 1 + 1e-6)     # IPOPT's own feasibility tolerance
    assert cl.du_max < 0.05 and abs(closed.dv_kms - res.dv_kms) < 0.02


def test_pmap_keeps_order_and_counts_progress_whatever_the_workers():
    from neoflyby.parallel import pmap

    for workers in (1, 2):
        calls = []
        out = pmap(lambda x: (x, x * x), list(range(9)), workers, lambda: calls.append(1))
        assert out == [(x, x * x) for x in range(9)]
        assert len(calls) == 9


def test_flyby_distance_read_100_s_before_equals_the_propagation_to_the_flyby():
    """The Monte Carlo's periapsis read PERIAPSIS_EVAL_S before T0 matches the one at T0 (full propagation
    through the encounter zones) to 1e-6 km (a millimetre), for masses of 1e9 to 1e20 kg."""
    r = np.array([1.02 * AU_KM, 0.0, 0.0])
    va, vs = np.array([0.0, 29.5, 1.0]), np.array([3.0, 33.9, 2.0])
    win = dfm.Window()
    for mass in (1e9, 1e16, 1e20):
        a = dfm.flyby_distances(dfm.Flyby(r, va, vs, 1.0, mass), 5.0, 1e-4, win, np.random.default_rng(3), 4)
        b = dfm.flyby_distances(dfm.Flyby(r, va, vs, 1.0, mass), 5.0, 1e-4, win, np.random.default_rng(3), 4, eval_before_s=0.0)
        assert np.max(np.abs(a - b)) < 1e-6 and np.all(b > 0.5), (mass, a - b)
        # read far out (20,000 s) the Sun's tide does show: the reading time is the one asked for
        c = dfm.flyby_distances(dfm.Flyby(r, va, vs, 1.0, mass), 5.0, 1e-4, win, np.random.default_rng(3), 4, eval_before_s=2e4)
        assert np.max(np.abs(c - b)) > 1e-5
