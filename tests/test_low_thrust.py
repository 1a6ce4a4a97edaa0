"""Low-thrust numerics: piecewise-linear thrust propagation, sensitivities, corrector, collocation, trim."""
import numpy as np
import pytest

from neoflyby.cr3bp import halo as halo_mod
from neoflyby.cr3bp.stage import units
from neoflyby.refine import collocation as col
from neoflyby.refine import low_thrust as lt
from neoflyby.dynamics import dop853, models, thrust

MU = 3.0404234e-6
L_KM = 149597870.7
U = units(L_KM)
TN = 100e-6


def _problem(target_seg, tf, tol_km=0.1):
    """A CR3BP problem whose 'asteroid' sits (fixed in the synodic frame) where ``target_seg`` ends."""
    h = halo_mod.halo_for_extents("L2", MU, L_KM, (500_000, 1_500_000, 800_000), "northern")
    s0 = h.state0.copy()
    ctx = thrust.cr3bp_ctx(MU, L_KM, U["T_s"], 2300.0)
    m_dry = 4.0 * np.exp(-80.0 / (2300.0 * thrust.G0))
    pr = lt.Problem(True, ctx, 0.0, s0, 4.0, m_dry, TN, 150 / U["T_days"], np.array([0.0, 1e6]),
                    np.zeros((2, 3)), np.zeros((2, 3)), 10.0, U["T_days"], 1 / U["T_days"], tol_km / L_KM)
    y, _ = lt.fly(pr, target_seg, tf)
    pr.ast_X = np.ascontiguousarray(np.vstack([y[:3], y[:3]]))
    pr.ast_V = np.zeros((2, 3))
    return pr, y


def _two_arc_profile():
    day = 1 / U["T_days"]
    T1 = thrust_vec(0.3, 1.0)
    T2 = thrust_vec(-0.2, 2.5)
    return lt.Segments(np.array([0.0, 40 * day]), np.array([6 * day, 45 * day]), np.array([T1, T2]),
                       np.array([T1, T2])), 120 * day


def thrust_vec(e, th):
    return TN * np.array([np.cos(e) * np.cos(th), np.cos(e) * np.sin(th), np.sin(e)])


def test_linear_thrust_ramp_uses_the_analytic_propellant():
    """m' = -|T| / (Isp g0) with |T| linear in time: m(t1) = m0 - (T0 + T1) / 2 * dt / (Isp g0)."""
    ctx = thrust.cr3bp_ctx(MU, L_KM, U["T_s"], 2300.0)
    dur = 10 / U["T_days"]
    Ta, Tb = np.array([20e-6, 0, 0]), np.array([100e-6, 0, 0])
    cr = thrust.with_rate(ctx, True, (Tb - Ta) / dur)
    y = np.concatenate([[1.01, 0, 0.001, 0, 0.01, 0], [4.0], Ta])
    y1, _, st = dop853.propagate(models.CR3BP_THRUST, cr, 0.0, y, dur, 1e-12, np.full(10, 1e-14), dur, 10**6)
    assert st == 0
    np.testing.assert_allclose(y1[7:10], Tb, rtol=1e-12)
    dm = 0.5 * (20e-6 + 100e-6) * 10 * 86400.0 / (2300.0 * thrust.G0)
    assert abs((4.0 - y1[6]) - dm) < 1e-12


def test_piece_sensitivities_match_finite_differences():
    seg, tf = _two_arc_profile()
    pr, _ = _problem(seg, tf)
    y, G = lt.fly(pr, seg, tf, stm=True)
    for k in range(seg.n):
        for j in range(3):
            h = 1e-4 * TN
            sp = lt.Segments(seg.t0, seg.t1, seg.T0.copy(), seg.T1.copy())
            sm = lt.Segments(seg.t0, seg.t1, seg.T0.copy(), seg.T1.copy())
            for s, sgn in ((sp, 1), (sm, -1)):
                s.T0[k, j] += sgn * h
                s.T1[k, j] += sgn * h
            fd = (lt.fly(pr, sp, tf)[0][:3] - lt.fly(pr, sm, tf)[0][:3]) / (2 * h)
            np.testing.assert_allclose(G[k][:, j], fd, rtol=1e-5, atol=1e-7 * np.abs(fd).max())


@pytest.mark.parametrize("linear", [False, True])
def test_corrector_recovers_a_known_two_arc_flyby(linear):
    """Aim at the end point of a known two-arc profile from directions 3 deg off and a TOF 2 days off."""
    seg, tf = _two_arc_profile()
    pr, _ = _problem(seg, tf)
    day = pr.day
    arcs = [(0.0, 6 * day), (40 * day, 5 * day)]
    ang0 = np.array([0.3 + 0.05, 1.0 - 0.05, -0.2 + 0.05, 2.5 + 0.05])
    if linear:
        ang0 = np.array([0.35, 0.95, 0.0, 0.0, -0.15, 2.55, 0.0, 0.0])
    sol = lt.correct_arcs(pr, arcs, ang0, tf + 2 * day, 10.0, linear)
    assert sol.ok, sol.miss * L_KM
    y, _ = lt.fly(pr, sol.segments, pr.t0 + sol.tof)
    assert np.linalg.norm(y[:3] - pr.ast_X[0]) * L_KM < 0.1
    assert np.all(np.linalg.norm(sol.segments.T0, axis=1) <= TN * (1 + 1e-12))


def test_corrector_stall_limit_ends_a_hopeless_correction_and_leaves_a_converging_one_alone():
    """``Problem.stall_iters``: a target 0.003 au (450,000 km) off the profile's end along x, out of reach of
    11 days of 100 uN (the arcs give about 0.1 m/s), stalls - its smallest miss, about 376,000 km, comes at
    iteration 3 and is never bettered in the 25; with a limit of 8 the corrector gives up at iteration 11
    with the same verdict and the same reported (smallest) miss, and the converging case of the test above takes the same iterations to the same
    angles with the limit as without it."""
    import dataclasses

    seg, tf = _two_arc_profile()
    pr, y = _problem(seg, tf)
    day = pr.day
    arcs = [(0.0, 6 * day), (40 * day, 5 * day)]
    ang0 = np.array([0.35, 0.95, -0.15, 2.55])
    free = lt.correct_arcs(pr, arcs, ang0, tf + 2 * day, 10.0, False)
    capped = lt.correct_arcs(dataclasses.replace(pr, stall_iters=8), arcs, ang0, tf + 2 * day, 10.0, False)
    assert free.ok and capped.ok
    assert free.iterations == capped.iterations
    np.testing.assert_array_equal(free.ang, capped.ang)
    far = dataclasses.replace(pr, ast_X=pr.ast_X + np.array([0.003, 0.0, 0.0]))
    full = lt.correct_arcs(far, arcs, ang0, tf + 2 * day, 10.0, False)
    assert not full.ok and full.iterations == pr.max_iter
    stalled = lt.correct_arcs(dataclasses.replace(far, stall_iters=8), arcs, ang0, tf + 2 * day, 10.0, False)
    assert not stalled.ok
    assert stalled.iterations == 11, stalled.iterations
    # a failed correction reports its smallest miss (the GA's penalty), here the same with and without the limit
    assert stalled.miss == full.miss
    assert 3e5 < full.miss * L_KM < 4e5


def test_casadi_dynamics_match_the_compiled_kernels():
    """The NLP's right-hand sides (CR3BP and heliocentric n-body) against the numba kernels at random states."""
    import casadi as ca

    from neoflyby.dynamics import nbody_kernels as nk
    from neoflyby.dynamics import thrust_kernels as tk

    rng = np.random.default_rng(3)
    ctx = thrust.cr3bp_ctx(MU, L_KM, U["T_s"], 2300.0)
    Lk, TU, acc, mdot = col._scales(lt.Problem(True, ctx, 0, np.zeros(6), 4.0, 3.9, TN, 1, np.zeros(2),
                                                np.zeros((2, 3)), np.zeros((2, 3)), 0, 1, 1, 1))
    for _ in range(5):
        x = np.concatenate([[1.01, 0.0, 0.002] + rng.normal(0, 1e-3, 3), rng.normal(0, 1e-2, 3), [0.999]])
        uu = rng.uniform(-0.6, 0.6, 3)
        f = np.asarray(ca.DM(col._rhs_cr3bp(ca.DM(x), ca.DM(uu), np.linalg.norm(uu), MU, acc, mdot))).ravel()
        y = np.concatenate([x[:6], [4.0 * x[6]], uu * TN])
        out = np.zeros(10)
        tk.rhs_cr3bp(0.0, y, out, ctx[6], False)
        np.testing.assert_allclose(f[:6], out[:6], rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(f[6] * 4.0, out[6], rtol=1e-12)
    nctx = thrust.nbody_ctx(["emb", "mars", "jupiter"], False, 2300.0)
    pr = lt.Problem(False, nctx, 0, np.zeros(6), 4.0, 3.9, TN, 1, np.zeros(2), np.zeros((2, 3)), np.zeros((2, 3)),
                    0, 1, 86400, 1)
    Lk, TU, acc, mdot = col._scales(pr)
    et = 7.0e8
    B = np.empty((3, 3))
    nk.perturber_positions(nctx, et, B)
    from neoflyby.constants import GM_SUN

    for _ in range(3):
        r = B[0] + rng.normal(0, 2e6, 3)
        v = rng.normal(0, 30, 3)
        uu = rng.uniform(-0.6, 0.6, 3)
        xs = np.concatenate([r / Lk, v * TU / Lk, [1.0]])
        f = np.asarray(ca.DM(col._rhs_nbody(ca.DM(xs), ca.DM(uu), 0.0, nctx[6][0] / GM_SUN,
                                            list(nctx[5] / GM_SUN), ca.DM((B / Lk).ravel()), acc, mdot))).ravel()
        y = np.concatenate([r, v, [4.0], uu * TN])
        out = np.zeros(10)
        tk.rhs_nbody(et, y, out, nctx, False)
        np.testing.assert_allclose(f[3:6] * Lk / TU**2, out[3:6], rtol=1e-10)


def test_mesh_puts_the_requested_share_on_the_arcs():
    nodes = col.mesh(0.0, 100.0, [(10.0, 20.0)], 100, arc_share=0.5, margin=0.5)
    assert nodes[0] == 0.0 and nodes[-1] == 100.0 and np.all(np.diff(nodes) > 0)
    inside = np.sum((nodes[1:] <= 25.0 + 1e-9) & (nodes[:-1] >= 5.0 - 1e-9))
    # 50 intervals on the 20-day window plus the uniform share of it (0.5 * 20 % of 100)
    assert abs(inside - 60) <= 2


def test_collocation_improves_on_a_guess_and_the_trim_meets_every_bound():
    """From a feasible two-arc guess: IPOPT converges, the flown (interpolated, trimmed) profile reaches the
    target within tolerance, never exceeds the thrust bound, uses no more propellant than the guess
    (within the discretisation) and is mostly bang-bang."""
    seg, tf = _two_arc_profile()
    pr, y_guess = _problem(seg, tf)
    res = col.optimise(pr, seg, tf, pr.ast_X[0], n_intervals=60, max_iter=400)
    assert res.ok, res.status
    tr = col.validate_and_trim(pr, res.segments, tf, pr.ast_X[0], pr.tol)
    assert tr.ok
    y, _ = lt.fly(pr, tr.segments, tf)
    assert np.linalg.norm(y[:3] - pr.ast_X[0]) * L_KM < 0.1
    peak = max(np.linalg.norm(tr.segments.T0, axis=1).max(), np.linalg.norm(tr.segments.T1, axis=1).max())
    assert peak <= TN * (1 + 1e-9)
    assert y[6] >= y_guess[6] - 2e-6  # kg; the guess's propellant is 1.7e-2 kg
    assert res.bangbang_share > 0.8


def test_the_propellant_budget_filters_the_rows_of_the_search_to_the_ceiling():
    """low_thrust.dv_budget_ms is a filter over rows flown down to the ceiling's dry mass (issue 32 point 2): the
    dry mass is m0 exp(-dV / (Isp g0)) of the ceiling, a row above the budget becomes infeasible with the reason,
    a budget above the ceiling is refused, and the memo's key holds the ceiling, never the budget."""
    import pandas as pd

    from neoflyby.dynamics.thrust import G0
    from neoflyby.refine import low_thrust_stage as lts

    p = {"mass_kg": 4.0, "isp_s": 2300.0, "dv_budget_ms": 60.0, "search_dv_ceiling_ms": 80.0, "n_batches": 8}
    assert lts.m_dry_kg(p) == pytest.approx(4.0 * np.exp(-80.0 / (2300.0 * G0)), rel=1e-15)
    assert lts.m_dry_kg({**p, "search_dv_ceiling_ms": 60.0}) < lts.m_dry_kg({**p, "search_dv_ceiling_ms": 50.0})
    assert lts.m_dry_kg({k: v for k, v in p.items() if k != "search_dv_ceiling_ms"}) == lts.m_dry_kg(p, 60.0)
    rows = pd.DataFrame({"feasible": [True, True, False], "reason": ["", "", "no guess"],
                         "dv_total_ms": [59.9, 60.5, np.nan], "subopt_feasible": [True, True, False],
                         "subopt_dv_ms": [59.0, 61.0, np.nan]})
    out = lts.apply_budget(rows, p)
    assert out["subopt_feasible"].tolist() == [True, False, False]
    assert out["subopt_ceiling_feasible"].tolist() == [True, True, False]
    assert out["feasible"].tolist() == [True, False, False] and out["ceiling_feasible"].tolist() == [True, True, False]
    assert "above the propellant budget low_thrust.dv_budget_ms = 60" in out.loc[1, "reason"]
    assert out.loc[2, "reason"] == "no guess" and rows["feasible"].tolist() == [True, True, False]
    assert np.allclose(out["m_dry_kg"], 4.0 * np.exp(-60.0 / (2300.0 * G0)))
    with pytest.raises(ValueError, match="above the search ceiling"):
        lts.apply_budget(rows, {**p, "dv_budget_ms": 90.0})
    key = lts.memo_settings(p)
    assert "dv_budget_ms" not in key and "n_batches" not in key and key["search_dv_ceiling_ms"] == 80.0
    assert lts.memo_settings({**p, "dv_budget_ms": 70.0}) == key
    assert lts.memo_settings({**p, "search_dv_ceiling_ms": 90.0}) != key


def test_a_validated_guess_below_the_collocation_is_the_row_s_design():
    """The optimal problem relaxes the guess's, so the row keeps the cheaper of the two validated designs
    (issue 33: run9's 2001 WN5 L1 dep. 1 had a 4.24 m/s guess and a 10.88 m/s collocation); a collocation
    outside a bound or missing leaves the guess; a cheaper collocation within the bounds is kept."""
    from neoflyby.refine import low_thrust_stage as lts

    assert lts.keeps_guess(4.24, {"dv": 10.88, "fault": ""})
    assert not lts.keeps_guess(4.24, {"dv": 4.20, "fault": ""})
    assert lts.keeps_guess(40.0, {"dv": 4.20, "fault": "re-propagated miss 3 km"})
    assert lts.keeps_guess(40.0, None)


def test_bound_faults_and_the_bang_bang_share_of_a_profile():
    """The bounds a validated profile must meet (miss, dry mass, thrust) each named, and the share of piece
    ends at zero or full thrust: the two-arc guess is all full thrust; a half-throttle piece end counts out."""
    from neoflyby.refine import low_thrust_stage as lts

    seg, tf = _two_arc_profile()
    pr, _ = _problem(seg, tf)
    p = {"miss_max_km": 1.0}
    assert lts._bound_fault(pr, seg, 0.5, pr.m_dry_kg + 1e-3, p) == ""
    assert "miss 1.5 km" in lts._bound_fault(pr, seg, 1.5, pr.m_dry_kg + 1e-3, p)
    assert lts._bound_fault(pr, seg, 0.5, pr.m_dry_kg - 1e-6, p) == "propellant bound violated"
    assert "miss nan km" in lts._bound_fault(pr, seg, float("nan"), pr.m_dry_kg + 1e-3, p)   # a failed flight
    assert lts._bound_fault(pr, seg, 0.5, float("nan"), p) == "propellant bound violated"
    hot = lt.Segments(seg.t0, seg.t1, seg.T0 * 1.01, seg.T1)
    assert lts._bound_fault(pr, hot, 0.5, pr.m_dry_kg + 1e-3, p) == "thrust bound violated"
    assert lts._bangbang_share(seg, TN) == 1.0
    half = lt.Segments(seg.t0, seg.t1, seg.T0, np.array([seg.T1[0] * 0.5, seg.T1[1]]))
    assert lts._bangbang_share(half, TN) == 0.75
    assert lts._bangbang_share(lt.Segments(np.zeros(0), np.zeros(0), np.zeros((0, 3)), np.zeros((0, 3))), TN) == 1.0


def test_a_row_that_keeps_its_guess_reports_the_guess_everywhere(monkeypatch):
    """low_thrust_stage._one with the guess and the collocation replaced (the GA by a known feasible two-arc
    profile, IPOPT by a solve that never converges): the row is the validated guess - its dV, profile, source,
    attempt 0 and the reason the guess was kept - and the validation re-flies it (miss, final mass)."""
    from types import SimpleNamespace

    from neoflyby.dynamics.thrust import G0
    from neoflyby.refine import low_thrust_stage as lts

    seg, tf = _two_arc_profile()
    pr, y_end = _problem(seg, tf)
    ref = {"L": L_KM, "time_unit_s": U["T_s"], "V_kms": L_KM / U["T_s"], "dirs": [np.ones(3)], "dv1_ms": 1.0,
           "dv2_ms": 0.0, "t_dv2_days": 0.0, "tof0": tf, "t_enc0": 0.0}
    sol = lt.ArcSolution(True, seg, np.zeros(4), tf, 0.0, 0.0, 3, float(y_end[6]), [(0.0, 1.0)], False)
    info = {"variant": "fixed", "evaluations_fixed": 1, "evaluations_linear": 0, "seconds": 0.0,
            "first_gen_fixed": 1, "first_gen_linear": 0}
    failed = SimpleNamespace(ok=False, status="Stub_Failure", iterations=7, solve_s=0.0)
    monkeypatch.setattr(lts, "build_problem", lambda *a: (pr, ref))
    monkeypatch.setattr(lts.lt, "seeds_from_impulsive", lambda *a: [])
    gens = []
    exits = []
    monkeypatch.setattr(lts.lt, "suboptimal",
                        lambda *a, **k: (gens.append(a[4]), exits.append(k["linear_exit_gen"]), (sol, info))[2])
    monkeypatch.setattr(lts.col, "optimise", lambda *a, **k: failed)
    row = {"designation": "synthetic", "ca_tdb_jd": 0.0, "lpoint": "L2", "departure_index": 0,
           "dv_total_ms": 1.0, "tof_days": 120.0, "departure_tdb_jd": 2460000.0}
    p = {"isp_s": 2300.0, "miss_max_km": 1.0, "ga_pop": 4, "ga_gen": 1, "ga_gen_cr3bp": 2, "linear_direction": False,
         "collocation_intervals": 20, "arc_mesh_share": 0.4, "ipopt_max_iter": 5, "ipopt_tol": 1e-9,
         "collocation_accept_over_guess_ms": 0.1, "linear_exit_gen": 5}
    out = lts._one(row, SimpleNamespace(name="cr3bp"), None, None, p, 1)
    assert gens == [2]      # the CR3BP guess's own generations (ga_gen_cr3bp)
    assert exits == [5]     # low_thrust.linear_exit_gen reaches the linear GA
    lts._one(row, SimpleNamespace(name="cr3bp"), None, None, {k: v for k, v in p.items() if k != "linear_exit_gen"}, 1)
    assert exits == [5, 0]  # settings written before the key: no exit, as they ran
    assert out["feasible"] and out["source"] == "suboptimal guess" and out["collocation_attempt_used"] == 0
    assert "no collocation attempt gave a design" in out["guess_kept_because"] and "Stub_Failure" in out["guess_kept_because"]
    assert out["collocation_attempts"] == 3 and out["ipopt_iterations_all"] == 21
    assert out["dv_total_ms"] == out["subopt_dv_ms"]
    assert out["dv_total_ms"] == pytest.approx(2300.0 * G0 * np.log(4.0 / y_end[6]), rel=1e-9)
    for c in ("t0_days", "t1_days", "T0_x_uN", "T1_z_uN"):
        assert out[f"opt_seg_{c}"] == out[f"sub_seg_{c}"]
    assert out["miss_km"] < 1e-6 and out["bangbang_share"] == 1.0 and out["peak_thrust_un"] == pytest.approx(100.0)


def test_the_cr3bp_guess_has_its_own_generations():
    """ga_gen_cr3bp sets the CR3BP guess's generations, ga_gen the ephemeris model's; settings written before
    the key give the CR3BP guess ga_gen, as before."""
    from neoflyby.refine import low_thrust_stage as lts

    assert lts.ga_generations({"ga_gen": 8, "ga_gen_cr3bp": 16}, "cr3bp") == 16
    assert lts.ga_generations({"ga_gen": 8, "ga_gen_cr3bp": 16}, "ephemeris") == 8
    assert lts.ga_generations({"ga_gen": 8}, "cr3bp") == 8
    # the memo key of a model holds its own count only: the other model's count recomputes none of its rows
    base = {"ga_gen": 8, "ga_gen_cr3bp": 16, "dv_budget_ms": 80.0, "seed": 1}
    for model, other in (("cr3bp", "ga_gen"), ("ephemeris", "ga_gen_cr3bp")):
        assert lts.memo_settings({**base, other: 3}, model) == lts.memo_settings(base, model)
    assert lts.memo_settings({**base, "ga_gen_cr3bp": 3}, "cr3bp") != lts.memo_settings(base, "cr3bp")


def test_an_exit_stops_only_a_ga_without_a_feasible_individual_and_the_linear_exit_only_the_linear_ga():
    """``ga_search(exit_gen=)``: a GA whose seed is the known two-arc flyby (feasible in generation 1) runs all
    its generations with the exit as without it (same evaluations, same best); a GA aimed 0.03 au (4.5 million
    km) off, out of reach of the propellant (80 m/s over at most 150 days moves the end point by about 520,000
    km), stops after the exit's generation. ``suboptimal(linear_exit_gen=)``
    applies the exit to the linear-direction GA alone. The trace's CPU clock grows by generation."""
    import dataclasses

    seg, tf = _two_arc_profile()
    pr, _ = _problem(seg, tf)
    start = lt.Start([thrust_vec(0.3, 1.0), thrust_vec(-0.2, 2.5)], tf, 10.0)
    seeds = [[6.0, 5.0, 40.0]]
    full = lt.ga_search(pr, start, seeds, 4, 3, 7, linear=False)
    cut = lt.ga_search(pr, start, seeds, 4, 3, 7, linear=False, exit_gen=1)
    assert full[0] is not None and full[2] == 1
    assert cut[1] == full[1] and cut[2] == 1 and cut[0].m_final_kg == full[0].m_final_kg
    np.testing.assert_array_equal(cut[0].ang, full[0].ang)
    assert len(full[3]["cpu_s"]) == 3 and np.all(np.diff(full[3]["cpu_s"]) >= 0) and full[3]["cpu_s"][0] > 0
    far = dataclasses.replace(pr, ast_X=pr.ast_X + np.array([0.03, 0.0, 0.0]), stall_iters=3)
    none_full = lt.ga_search(far, start, seeds, 4, 3, 7, linear=False)
    none_cut = lt.ga_search(far, start, seeds, 4, 3, 7, linear=False, exit_gen=1)
    assert none_full[0] is None and none_cut[0] is None and none_cut[2] == 0
    assert len(none_full[3]["miss"]) == 3 and len(none_cut[3]["miss"]) == 1 and none_cut[1] < none_full[1]
    sol, info = lt.suboptimal(far, start, seeds, 4, 3, 7, allow_linear=True, linear_exit_gen=1)
    assert sol is None and info["variant"] == ""
    assert len(info["trace_fixed"]["miss"]) == 3 and len(info["trace_linear"]["miss"]) == 1
