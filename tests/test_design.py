"""Impulsive design: corrector on a constructed flyby, polish Jacobian vs finite differences, polish feasibility."""
import dataclasses

import numpy as np
import pytest

from neoflyby.interpolation import hermite, hermite_many

from neoflyby.cr3bp import stage
from neoflyby.impulsive import corrector as dc
from neoflyby.impulsive import reach as rs
from neoflyby.impulsive import search
from neoflyby.flyby_problem import reprop_miss_cr3bp
from neoflyby.dynamics import cr3bp, models

MU, L = 3.0404234e-6, 149597870.7
U = stage.units(L)


@pytest.fixture(scope="module")
def departure():
    H, _, _ = stage.compute_halos(["L2"], "northern", (500000, 1500000, 800000), MU, L, 201)
    return stage.compute_departures(H, "northern", 9, L).iloc[2]


def _constructed(departure, dv_ms=30.0, off_rad=0.08, tof_days=110.0):
    """A flyby that exists by construction: a straight asteroid track through a propagated point."""
    s0 = departure[stage.ND].to_numpy(dtype=float)
    vdir = departure[[f"unstable_dir_{c}" for c in ("vx", "vy", "vz")]].to_numpy(dtype=float)
    e, th = dc.angles_of(vdir)
    dv = dc.dv_vector(dv_ms * 1e-3 / U["V_kms"], e + off_rad, th - off_rad)
    s = s0.copy()
    s[3:] += dv
    P = cr3bp.propagate(s, tof_days / U["T_days"], MU)[:3]
    w = np.array([3e-4, -2e-4, 1e-4])  # nd per day, ~50 km/s: a fast crossing
    t = 2460000.0 + np.linspace(-60, 60, 481)
    X = P + np.outer(t - 2460000.0, w)
    V = np.tile(w, (t.size, 1))
    st = search.Setup(model=models.CR3BP, ctx=models.make_ctx(params=[MU]), t0=0.0, s0=s0, v_unstable=vdir,
                         ast_t=t, ast_X=np.ascontiguousarray(X), ast_V=np.ascontiguousarray(V), free_epoch=True,
                         time_scale=U["T_days"], t_dep_fixed=0.0, tof_max=150.0 / U["T_days"],
                         dv_unit=1e-3 / U["V_kms"], dv_max_ms=80.0, rtol=1e-12, atol=np.full(42, 1e-14),
                         tol=0.1 / L)
    return st, P


def test_corrector_converges_on_constructed_flyby(departure):
    st, P = _constructed(departure)
    sol = search.solve_fixed(st, 30.0, False, 0.0, 0.0)
    assert sol.ok, sol.miss * L
    # independent re-propagation reaches the asteroid track point at the encounter epoch
    Pt, _ = hermite(st.ast_t, st.ast_X, st.ast_V, sol.t_enc)
    _, miss = reprop_miss_cr3bp(st.s0, sol.dv1, 0.0, np.zeros(3), sol.tof, MU, Pt)
    assert miss * L < 1.0
    assert abs(np.linalg.norm(sol.dv1) / st.dv_unit - 30.0) < 1e-9  # the magnitude is held


def test_two_impulse_corrector_converges(departure):
    st, P = _constructed(departure)
    sol = search.solve_fixed(st, 28.0, True, 20.0 / U["T_days"], 5.0)
    assert sol.ok
    Pt, _ = hermite(st.ast_t, st.ast_X, st.ast_V, sol.t_enc)
    _, miss = reprop_miss_cr3bp(st.s0, sol.dv1, sol.t2, sol.dv2, sol.tof, MU, Pt)
    assert miss * L < 1.0


def test_polish_constraint_jacobian_matches_finite_differences(departure):
    st, P = _constructed(departure)
    z = np.concatenate([dc.dv_vector(20e-3 / U["V_kms"], 0.1, 0.5), [50.0 / U["T_days"]],
                        dc.dv_vector(8e-3 / U["V_kms"], -0.2, 1.0), [100.0 / U["T_days"]], [2460010.0]])
    c, J, st_ = search._constraint(st, z, True, False)
    h = np.abs(z) * 1e-6 + 1e-9
    for k in range(z.size):
        dz = np.zeros_like(z)
        dz[k] = h[k]
        fd = (search._constraint(st, z + dz, True, False)[0] - search._constraint(st, z - dz, True, False)[0]) / (2 * h[k])
        assert np.linalg.norm(J[:, k] - fd) <= 1e-5 * max(np.linalg.norm(fd), 1e-12), k


def test_polish_is_feasible_and_not_worse(departure):
    st, P = _constructed(departure)
    sol = search.solve_fixed(st, 30.0, False, 0.0, 0.0)
    pol = search.polish(st, sol)
    assert pol is not None
    assert pol.total_ms <= sol.total_ms + 1e-9
    Pt, _ = hermite(st.ast_t, st.ast_X, st.ast_V, pol.t_enc)
    _, miss = reprop_miss_cr3bp(st.s0, pol.dv1, pol.t2, pol.dv2, pol.tof, MU, Pt)
    assert miss * L < 1.0 and pol.tof <= st.tof_max * (1 + 1e-9)


def test_a_second_impulse_after_the_encounter_is_reported_as_not_flown(departure):
    """A polished solution can end with t_dv2 after the encounter (5 rows of a full run); the row must state
    the one-impulse trajectory that is flown, and a fresh propagation must confirm that the dropped impulse
    changes nothing before the encounter."""
    from dataclasses import replace

    from neoflyby.flyby_problem import second_impulse_flown
    from neoflyby.impulsive.stage import as_flown

    st, P = _constructed(departure)
    sol = search.solve_fixed(st, 30.0, False, 0.0, 0.0)
    assert sol.ok
    dv2 = dc.dv_vector(0.5e-3 / U["V_kms"], 0.3, -0.2)
    late = replace(sol, two=True, mag2_ms=0.5, t2=st.t0 + sol.tof + 10.0 / U["T_days"], dv2=dv2)
    flown = as_flown(late, st.t0)
    assert not flown.two and flown.mag2_ms == 0.0 and not np.any(flown.dv2)
    assert flown.total_ms == pytest.approx(30.0, abs=1e-9) and late.total_ms == pytest.approx(30.5, abs=1e-9)
    # independent: the same impulse inside the flight moves the encounter point by thousands of km
    Pt, _ = hermite(st.ast_t, st.ast_X, st.ast_V, sol.t_enc)
    _, miss_flown = reprop_miss_cr3bp(st.s0, flown.dv1, flown.t2, flown.dv2, flown.tof, MU, Pt)
    _, miss_inside = reprop_miss_cr3bp(st.s0, sol.dv1, 0.5 * sol.tof, dv2, sol.tof, MU, Pt)
    assert miss_flown * L < 1.0 and miss_inside * L > 1000.0
    # a second impulse inside (t0, t0 + tof) is flown and kept as it is
    inside = replace(late, t2=st.t0 + 0.5 * sol.tof)
    assert as_flown(inside, st.t0) is inside
    assert second_impulse_flown(0.0, 1.0, 2.0, 0.1) and not second_impulse_flown(0.0, 2.0, 2.0, 0.1)
    assert not second_impulse_flown(0.0, 1.0, 2.0, 0.0) and not second_impulse_flown(5.0, 4.0, 2.0, 0.1)


def test_a_stored_row_with_its_second_impulse_after_the_encounter_is_refused(departure):
    from neoflyby.flyby_problem import FlybyProblem

    st, _ = _constructed(departure)
    pr = FlybyProblem("cr3bp", models.CR3BP, models.make_ctx(params=[MU]), 0.0, st.s0, st.ast_t, st.ast_X, st.ast_V,
                      U["T_days"], L, U["T_s"], U["V_kms"], st.v_unstable, True, mu=MU)
    row = {"designation": "(99942) Apophis", "lpoint": "L2", "departure_index": 1, "n_impulses": 2,
           "t_dv2_days": 146.707, "tof_days": 125.206, "encounter_tdb_jd": 2460000.0,
           **{f"dv{i}_syn_{c}_ms": 0.0 for i in (1, 2) for c in "xyz"}}
    pr.row = row
    with pytest.raises(ValueError, match=r"Apophis.*t_dv2_days 146.707 is not inside \(0, tof_days 125.206"):
        pr.reference()
    pr.row = {**row, "t_dv2_days": 60.0}
    assert pr.reference()["t2"] == pytest.approx(60.0 / U["T_days"])


def test_quasi_impulsive_refuses_an_impulse_after_the_encounter():
    from neoflyby.refine import quasi_impulsive as qi

    imps = qi.Impulses(np.array([0.0, 2.5]), np.zeros((2, 3)), np.array([1, 2]))
    with pytest.raises(ValueError, match=r"not inside \[t0 0, tf 2\)"):
        qi.quasi_impulsive(qi.Flight(models.CR3BP, None, 0.0, np.zeros(6), 2.0, np.zeros(3)), imps, 14.0, 1e-3, 0.01,
                           1e-9)


@pytest.mark.parametrize("two", [False, True])
def test_both_intermediate_approaches_reach_a_constructed_encounter(departure, two):
    """Approach (a) (per-impulse shadowing corrector) and (b) (Appendix-2 minimum energy) from an exact
    impulsive reference: 1.5 m/s cap and 40-min spacing held, same encounter point within 0.1 km when
    re-propagated independently, and a dV no more than 5 % above the reference's."""
    from neoflyby.flyby_problem import ImpulsiveDesign
    from neoflyby.refine import quasi_impulsive as qi

    s0 = departure[stage.ND].to_numpy(dtype=float)
    vdir = departure[[f"unstable_dir_{c}" for c in ("vx", "vy", "vz")]].to_numpy(dtype=float)
    e, th = dc.angles_of(vdir)
    unit = 1e-3 / U["V_kms"]
    dv1 = dc.dv_vector(12.0 * unit, e + 0.05, th - 0.05)
    t2 = 30.0 / U["T_days"]
    dv2 = dc.dv_vector(4.0 * unit, 0.3, 1.2) if two else np.zeros(3)
    tf = 100.0 / U["T_days"]
    ref = qi.Impulses(np.array([0.0, t2]) if two else np.array([0.0]),
                      np.array([dv1, dv2]) if two else np.array([dv1]), np.array([1, 2]) if two else np.array([1]))
    ctx = models.make_ctx(params=[MU])
    atol = np.full(42, 1e-14)
    P = qi.fly_impulses(qi.Flight(models.CR3BP, ctx, 0.0, s0, tf, None, 1e-12, atol), ref, want_stm=False)[0][:3]
    cap, spacing = 1.5 * unit, 2400.0 / U["T_s"]
    fl = qi.Flight(models.CR3BP, ctx, 0.0, s0, tf, P, 1e-12, atol)
    design = ImpulsiveDesign(dv1, t2, dv2, tf)
    for solve in (qi.shadowing, qi.intermediate):
        ok, imps, miss, _ = solve(fl, design, qi.Split(cap, spacing, 0.1 / L, time_unit_s=U["T_s"]))
        assert ok
        mags = np.linalg.norm(imps.dv, axis=1)
        assert mags.max() <= cap * (1 + 1e-6)
        for g in (1, 2):
            assert np.all(np.diff(np.sort(imps.t[imps.group == g])) >= spacing * (1 - 1e-9))
        # independent re-propagation: impulse by impulse with the plain CR3BP propagator
        s, t = s0.copy(), 0.0
        for k in np.argsort(imps.t):
            s = cr3bp.propagate(s, imps.t[k] - t, MU) if imps.t[k] > t else s
            s = s.copy()
            s[3:] += imps.dv[k]
            t = imps.t[k]
        s = cr3bp.propagate(s, tf - t, MU)
        assert np.linalg.norm(s[:3] - P) * L < 0.1
        total = mags.sum() / unit
        assert total < (16.0 if two else 12.0) * 1.05  # the reference is not optimal, so only an upper bound


def _ephemeris_constructed(departure, tof_days, reselect, dv_ms=30.0, off_rad=0.05):
    """Ephemeris-model flyby that exists by construction (fixed departure epoch, straight fast asteroid track)."""
    import pandas as pd

    from neoflyby import timescales as ts
    from neoflyby.constants import STATE_COLS
    from neoflyby.dynamics import nbody
    from neoflyby.flyby_problem import FlybyProblem, departure_inertial, synodic_vector_to_inertial

    bodies = ["emb", "mars", "jupiter", "saturn"]
    t_dep = 2461000.5
    s0 = departure_inertial(departure, t_dep)
    vdir_syn = departure[[f"unstable_dir_{c}" for c in ("vx", "vy", "vz")]].to_numpy(dtype=float)
    vdir = synodic_vector_to_inertial(vdir_syn, t_dep)
    e, th = dc.angles_of(vdir)
    s = s0.copy()
    s[3:] += dc.dv_vector(dv_ms * 1e-3, e + off_rad, th - off_rad)
    ctx = nbody.make_context(bodies=bodies, gr=False)
    t0 = float(ts.jd_to_et(t_dep))
    P = nbody.propagate_state(ctx, t0, s, t0 + tof_days * 86400.0)[:3]
    w = np.array([6.0, -7.0, 3.0])  # km/s relative to the Sun: a fast crossing
    t_enc = t_dep + tof_days
    t = t_enc + np.arange(-120.0, 120.0 + 1e-9, 0.25)
    X = P + np.outer((t - t_enc) * 86400.0, w)
    eph = pd.DataFrame(np.column_stack([t, X, np.tile(w, (t.size, 1))]), columns=["tdb_jd"] + STATE_COLS)
    st = search.Setup.from_problem(FlybyProblem.ephemeris(departure, eph, t_dep, bodies, False), 80.0, 150.0,
                                   reselect_iters=reselect)
    return st, P, ctx


@pytest.mark.parametrize("tof_days", [60.0, 95.0, 140.0])
def test_fixed_epoch_reselection_finds_short_flybys(departure, tof_days):
    """With the TOF re-selected to the closest simultaneous approach the corrector reaches a constructed
    flyby of any TOF; re-propagated independently it passes the asteroid within 1 km at the same epoch."""
    from neoflyby.flyby_problem import reprop_miss_nbody

    st, P, ctx = _ephemeris_constructed(departure, tof_days, reselect=4)
    sol = search.solve_fixed(st, 30.0, False, 0.0, 0.0)
    assert sol.ok
    Pt, _ = hermite(st.ast_t, st.ast_X, st.ast_V, st.t_dep_fixed + sol.tof)
    _, miss = reprop_miss_nbody(ctx, st.t0, st.s0, sol.dv1, 0.0, np.zeros(3), sol.tof, Pt)
    assert miss < 1.0
    assert abs(sol.tof / 86400.0 - tof_days) < 2.0


def test_fixed_epoch_start_at_tof_max_misses_short_flybys(departure):
    """The diagnosis behind the re-selection: started at TOF = 150 d the corrector cannot reach a 60-day flyby."""
    st, _, _ = _ephemeris_constructed(departure, 60.0, reselect=0)
    assert not search.solve_fixed(st, 30.0, False, 0.0, 0.0).ok


def _warm_row(st, departure, dv_ms=30.0, off_rad=0.05, tof_days=95.0):
    """A CR3BP-like row whose mapped impulse is the constructing one of _ephemeris_constructed (m/s, days)."""
    from neoflyby.flyby_problem import synodic_vector_to_inertial

    vdir = synodic_vector_to_inertial(departure[[f"unstable_dir_{c}" for c in ("vx", "vy", "vz")]]
                                      .to_numpy(dtype=float), 2461000.5)
    e, th = dc.angles_of(vdir)
    dv = dc.dv_vector(dv_ms, e + off_rad, th - off_rad)
    row = {"n_impulses": 1, "dv1_ms": dv_ms, "dv2_ms": 0.0, "t_dv2_days": np.nan, "tof_days": tof_days}
    row.update({f"dv1_in_{a}_ms": v for a, v in zip("xyz", dv)})
    row.update({f"dv2_in_{a}_ms": 0.0 for a in "xyz"})
    return row


def test_warm_design_continues_the_mapped_impulse_and_falls_back_to_a_midcourse_impulse(departure, monkeypatch):
    """stage.warm_design: from the constructing impulse (a one-impulse flyby of 30 m/s at 95 d in the n-body
    model) the polish ends on a flyby no dearer, re-propagated within 1 km; when that polish fails (forced
    here), the mid-course re-targetings of the mapped dv1 still give a two-impulse flyby within 1 km."""
    from neoflyby.flyby_problem import reprop_miss_nbody
    from neoflyby.impulsive import stage as imp_stage

    st, P, ctx = _ephemeris_constructed(departure, 95.0, reselect=4)
    row = _warm_row(st, departure)
    p = {"miss_max_km": 1.0}

    def flown_miss(sol):
        Pt, _ = hermite(st.ast_t, st.ast_X, st.ast_V, st.t_dep_fixed + sol.tof)
        return reprop_miss_nbody(ctx, st.t0, st.s0, sol.dv1, sol.t2, sol.dv2, sol.tof, Pt)[1]

    sol, info = imp_stage.warm_design(st, row, p)
    assert sol is not None and sol.source.startswith("warm") and sol.total_ms <= 30.0 + 1e-6
    assert flown_miss(sol) < 1.0
    real = search.polish
    calls = []

    def fail_first(s, start, **kw):
        calls.append(start.source)
        return None if len(calls) == 1 else real(s, start, **kw)

    monkeypatch.setattr(search, "polish", fail_first)
    sol, info = imp_stage.warm_design(st, row, p)
    assert calls[0] == "warm" and info["midcourse_starts"] >= 1
    assert sol is not None and sol.source.startswith("warm midcourse") and flown_miss(sol) < 1.0


def _nearest_pair_plain(Y, X):
    best, bi, bj = np.inf, 0, 0
    for i in range(Y.shape[0]):
        for j in range(X.shape[0]):
            d = (Y[i, 0] - X[j, 0]) ** 2 + (Y[i, 1] - X[j, 1]) ** 2 + (Y[i, 2] - X[j, 2]) ** 2
            if d < best:
                best, bi, bj = d, i, j
    return bi, bj, best


@pytest.mark.parametrize("case", ["track", "ties", "nan"])
def test_nearest_pair_is_the_plain_double_loop(case):
    """The block-pruned closest pair of the encounter search returns exactly the pair of the plain double loop
    (same indices, same distance, the first of tied pairs), on a curved track, on a lattice full of exact ties
    and with non-finite spacecraft samples."""
    rng = np.random.default_rng(7)
    if case == "track":
        s = np.linspace(-3, 3, 1561)
        X = np.column_stack([s, 0.3 * s**2, 0.05 * np.sin(4 * s)])
        Y = rng.normal(0.0, 0.05, (301, 3)) + [0.4, 0.1, 0.0]
    else:
        X = np.array([[i, j, 0.0] for i in range(-4, 5) for j in range(-4, 5)], dtype=float)[rng.permutation(81)]
        Y = np.array([[0.5, 0.5, 0.0], [1.5, -0.5, 0.0], [0.5, 0.5, 0.0], [3.0, 3.0, 1.0]])
        if case == "nan":
            Y[0] = np.nan
    for block in (1, 7, 32, 4096):
        assert dc.nearest_pair(Y, X, block) == _nearest_pair_plain(Y, X)


# --- reachable-set screen (neoflyby.impulsive.reach) ----------------------------------------------------------


@pytest.fixture(scope="module")
def cloud(departure):
    s0 = departure[stage.ND].to_numpy(dtype=float)
    return rs.Reach(s0, MU, 80e-3 / U["V_kms"], 150.0 / U["T_days"], rs.Cloud(400, 150, 151, 11, 12))


def test_reach_gap_bounds_independent_reachable_points(departure, cloud):
    """Points of W drawn independently of both clouds (a third seed) lie within the gap of the cloud, and the
    gap is far smaller than the region the cloud spans (else the screen would be empty)."""
    s0 = departure[stage.ND].to_numpy(dtype=float)
    third = rs.Reach(s0, MU, 80e-3 / U["V_kms"], 150.0 / U["T_days"], rs.Cloud(100, 10, 151, 99, 98))
    d = cloud.tree.query(third.points, k=1)[0]
    assert np.quantile(d, 0.999) <= cloud.gap
    span = np.linalg.norm(cloud.points.max(axis=0) - cloud.points.min(axis=0))
    assert cloud.gap < 0.2 * span


def test_reach_keeps_a_constructed_flyby_and_screens_a_distant_track(departure, cloud):
    """A flyby that exists by construction (30 m/s, TOF 110 d) has a reach ratio below 1, so no factor >= 1
    screens it; the same track moved 0.05 au (7.5 million km) off the L-point region is beyond 3 gaps."""
    st, P = _constructed(departure)
    d = cloud.distance(st.ast_t, st.ast_X, st.ast_V, cloud.gap / 10)
    assert d <= cloud.gap
    far = st.ast_X + np.array([0.0, 0.0, 0.05])
    assert cloud.distance(st.ast_t, far, st.ast_V, cloud.gap / 10) > 3 * cloud.gap


def test_reach_distance_is_a_lower_bound_of_the_dense_distance(cloud):
    """The screen's distance (samples, then only the intervals that can hold a closer point) is never above
    the distance of the track evaluated densely everywhere, and at most one spacing below it."""
    rng = np.random.default_rng(5)
    c = cloud.points.mean(axis=0)
    for _ in range(5):
        w = rng.normal(size=3) * 2e-4   # nd per day
        t = np.linspace(-120, 120, 241)
        X = c + rng.normal(size=3) * 5e-3 + np.outer(t, w) + np.outer(t**2, rng.normal(size=3) * 1e-7)
        V = np.gradient(X, t, axis=0)
        spacing = cloud.gap / 10
        d = cloud.distance(t, X, V, spacing)
        tq = np.linspace(t[0], t[-1], 200001)
        dense = cloud.tree.query(hermite_many(t, X, V, tq, derivative=False), k=1)[0].min()
        assert d <= dense + 1e-15
        assert d >= dense - spacing


def test_reach_draws_respect_the_budget_and_the_ga_range():
    dv1, t2, dv2 = rs.draw_impulses(2000, 2.0, 10.0, np.random.default_rng(3))
    tot = np.linalg.norm(dv1, axis=1) + np.linalg.norm(dv2, axis=1)
    assert tot.max() <= 2.0 + 1e-12 and tot.min() >= 0.0
    one = np.arange(2000) % 2 == 0
    assert np.all(dv2[one] == 0) and np.all(t2[one] == 0)
    assert t2[~one].min() >= 0.2 and t2[~one].max() <= 9.8
    # uniform over the ball of one-impulse vectors: |dv1|^3 / dv_max^3 uniform on [0, 1]
    u = (np.linalg.norm(dv1[one], axis=1) / 2.0) ** 3
    assert abs(u.mean() - 0.5) < 0.03


def test_cr3bp_batches_share_the_searched_candidates():
    """Every candidate lands in exactly one CR3BP batch, and the searched (unscreened) ones are spread evenly."""
    import pandas as pd
    from neoflyby.impulsive.stage import KEY, cr3bp_batch

    n = 103
    cands = pd.DataFrame({"designation": [f"A{i:03d}" for i in range(n)], "ca_tdb_jd": 2460000.5 + np.arange(n),
                          "lpoint": "L2", "departure_index": np.arange(n) % 3})
    reach_rows = cands[KEY].assign(reach_km=1.0, reach_gap_km=1.0, reach_ratio=1.0)
    reach_rows["screened"] = np.arange(n) < 80       # the searched ones all at the end of the key order
    parts = [cr3bp_batch(cands, reach_rows, 4, b) for b in range(4)]
    allk = pd.concat(parts)["designation"]
    assert sorted(allk) == sorted(cands["designation"]) and allk.is_unique
    searched = [int((~p["screened"]).sum()) for p in parts]
    assert max(searched) - min(searched) <= 1 and sum(searched) == 23
    with pytest.raises(KeyError, match="reach table has no row"):
        cr3bp_batch(cands, reach_rows.iloc[1:], 4, 0)


def test_an_empty_candidate_table_gives_empty_batches_not_a_merge_error():
    """A selection the prune stage empties (no candidate) gives an empty reach table whose key keeps the
    candidates' types, and empty CR3BP batches: before, the reach table's key columns came out as object and
    the batches' merge on ``ca_tdb_jd`` (float64 against object) raised."""
    import pandas as pd
    from neoflyby.impulsive.stage import KEY, cr3bp_batch, reach_table

    cands = pd.DataFrame({"designation": pd.Series([], dtype=str), "ca_tdb_jd": pd.Series([], dtype=float),
                          "lpoint": pd.Series([], dtype=str), "departure_index": pd.Series([], dtype="int64"),
                          "dv_ms": pd.Series([], dtype=float)})
    p = {"reach": {"enabled": True, "screen": True, "factor": 1.5, "n_check": 10}}
    reach_rows = reach_table(cands, pd.DataFrame(columns=["lpoint", "departure_index"]), pd.DataFrame(
        columns=["designation", "ca_tdb_jd"]), p, MU, L)
    assert len(reach_rows) == 0 and reach_rows["ca_tdb_jd"].dtype == np.float64
    assert reach_rows["departure_index"].dtype == np.int64
    for b in range(2):
        part = cr3bp_batch(cands, reach_rows, 2, b)
        assert len(part) == 0 and list(part.columns[:4]) == KEY


def test_interleaved_batches_partition_the_rows_and_split_every_cluster():
    """batch_interleaved: every row in exactly one batch, sizes within one, and a run of consecutive rows (one
    asteroid's dear candidates) spread over all batches instead of filling one."""
    from neoflyby.sharding import batch_interleaved, batch_slice

    for n, nb in ((0, 4), (3, 4), (103, 8), (169, 4)):
        parts = [batch_interleaved(n, nb, b) for b in range(nb)]
        allr = np.concatenate(parts)
        assert np.array_equal(np.sort(allr), np.arange(n))
        assert max(map(len, parts)) - min(map(len, parts)) <= 1
    cost = np.ones(169)
    cost[120:150] = 20.0                                  # a cluster of 30 dear rows at the end of the key order
    sums = [cost[batch_interleaved(169, 4, b)].sum() for b in range(4)]
    contiguous = [cost[batch_slice(169, 4, b)].sum() for b in range(4)]
    assert max(sums) / min(sums) < 1.15 and max(contiguous) / min(contiguous) > 5
    with pytest.raises(ValueError, match="outside"):
        batch_interleaved(10, 4, 4)


def test_screened_candidates_get_an_infeasible_row_without_a_search():
    """A candidate the reach table screens gets an infeasible row with the screen's reason and distances and no
    corrector call (n_eval 0)."""
    import pandas as pd
    from neoflyby.impulsive.stage import KEY, SCREENED, cr3bp_batch, design_cr3bp

    cands = pd.DataFrame({"designation": ["A", "B"], "ca_tdb_jd": [2460000.5, 2460100.5], "lpoint": "L2",
                          "departure_index": [0, 1]})
    reach_rows = cands[KEY].assign(reach_km=[4.0e6, 5.0e6], reach_gap_km=[1.0e5, 1.0e5], reach_ratio=[40.0, 50.0],
                                   screened=True)
    eph = pd.DataFrame(columns=["designation", "ca_tdb_jd", "tdb_jd"])
    p = {"search_dv_ceiling_ms": 100.0, "search_tof_ceiling_days": 150.0, "tof_levels_days": [120.0]}
    out = design_cr3bp(cr3bp_batch(cands, reach_rows, 1, 0), pd.DataFrame({"lpoint": [], "departure_index": []}),
                       eph, p, MU, L, (0, 1e9))
    assert list(out["reason"]) == [SCREENED] * 4 and not out["feasible"].any()
    assert list(out["tof_level_days"]) == [120.0, 150.0, 120.0, 150.0]
    assert list(out["n_eval"]) == [0] * 4 and list(out["reach_ratio"]) == [40.0, 40.0, 50.0, 50.0]
    assert "screened" not in out.columns


def test_reach_cloud_does_not_depend_on_the_thread_count(departure):
    s0 = departure[stage.ND].to_numpy(dtype=float)
    a = rs.Reach(s0, MU, 80e-3 / U["V_kms"], 150.0 / U["T_days"], rs.Cloud(41, 13, 51, 5, 6), threads=1)
    b = rs.Reach(s0, MU, 80e-3 / U["V_kms"], 150.0 / U["T_days"], rs.Cloud(41, 13, 51, 5, 6), threads=2)
    assert np.array_equal(a.points, b.points) and a.gap == b.gap


def test_tof_levels_each_hold_a_flown_design_within_the_level(departure):
    """The search to the ceiling (search.design_levels) stores, per TOF level, a design whose re-propagated
    flight meets the asteroid within 1 km with a TOF inside the level; a shorter level never costs less, and
    the ceiling's design is the one search.design finds with the same seed. The constructed flyby needs 110 d
    at 30 m/s; its straight track can be met earlier at another epoch, for more dV."""
    st, P = _constructed(departure)
    levels = [100.0 / U["T_days"], 105.0 / U["T_days"]]
    effort = search.Effort(8, 3, 2.0, True, polish_basins=2)
    out = search.design_levels(st, effort, 7, tof_levels=levels)
    best, _ = search.design(st, effort, 7)
    assert len(out) == 3 and out[-1][0].total_ms == best.total_ms and out[-1][0].tof == best.tof
    costs = []
    for (sol, info), lv in zip(out, levels + [st.tof_max]):
        assert sol is not None, lv * U["T_days"]
        assert sol.tof <= lv * (1 + 1e-9)
        Pt, _ = hermite(st.ast_t, st.ast_X, st.ast_V, sol.t_enc)
        _, miss = reprop_miss_cr3bp(st.s0, sol.dv1, sol.t2, sol.dv2, sol.tof, MU, Pt)
        assert miss * L < 1.0
        costs.append(sol.total_ms)
    assert costs[0] >= costs[1] - 1e-9 >= costs[2] - 2e-9
    assert out[-1][0].tof * U["T_days"] > 105.0   # both levels bind: their designs are other ones
    assert costs[0] > costs[1] + 0.01 and costs[1] > costs[2] + 0.01
    # levels the ceiling's design already fits reuse it with its record, so their rows share a row-memo key
    loose = search.design_levels(st, effort, 7, tof_levels=[140.0 / U["T_days"], 145.0 / U["T_days"]])
    assert all(sol is loose[-1][0] and info is loose[-1][1] for sol, info in loose)


def _search_rows():
    import pandas as pd

    rows = []
    # A: cheapest 50 m/s at 140 d; 70 m/s at 120 d; none within 100 d
    for lv, dv, tof, ok in ((100.0, np.nan, np.nan, False), (120.0, 70.0, 118.0, True), (150.0, 50.0, 140.0, True)):
        rows.append({"designation": "A", "ca_tdb_jd": 1.0, "lpoint": "L1", "departure_index": 0, "tof_level_days": lv,
                     "feasible": ok, "reason": "" if ok else "no converged trajectory below the search ceiling",
                     "dv_total_ms": dv, "tof_days": tof})
    # B: 85 m/s at 90 d at every level
    for lv in (100.0, 120.0, 150.0):
        rows.append({"designation": "B", "ca_tdb_jd": 2.0, "lpoint": "L2", "departure_index": 3, "tof_level_days": lv,
                     "feasible": True, "reason": "", "dv_total_ms": 85.0, "tof_days": 90.0})
    return pd.DataFrame(rows)


@pytest.mark.parametrize("dv_max, tof_max, feasible_a, feasible_b, level", [
    (80.0, 150.0, True, False, 150.0), (90.0, 150.0, True, True, 150.0), (60.0, 150.0, True, False, 150.0),
    (45.0, 150.0, False, False, 150.0), (80.0, 120.0, True, False, 120.0), (60.0, 120.0, False, False, 120.0),
    (90.0, 135.0, True, True, 120.0), (90.0, 100.0, False, True, 100.0)])
def test_budget_and_tof_limit_select_search_rows(dv_max, tof_max, feasible_a, feasible_b, level):
    from neoflyby.impulsive.stage import select_designs

    out = select_designs(_search_rows(), dv_max, tof_max)
    assert list(out["designation"]) == ["A", "B"]
    assert list(out["tof_level_days"]) == [level, level]
    assert list(out["feasible"]) == [feasible_a, feasible_b]
    assert list(out["ceiling_feasible"]) == [level != 100.0, True]
    a = out.iloc[0]
    if a["ceiling_feasible"] and not a["feasible"]:
        assert "above the budget impulsive.dv_max_ms" in a["reason"]
    assert (out.loc[out["feasible"], "dv_total_ms"] <= dv_max).all()
    assert (out.loc[out["feasible"], "tof_days"] <= tof_max).all()


def test_tof_limit_outside_the_levels_is_refused():
    from neoflyby.impulsive.stage import select_designs

    with pytest.raises(ValueError, match="above the search ceiling"):
        select_designs(_search_rows(), 80.0, 160.0)
    with pytest.raises(ValueError, match="below the shortest searched level"):
        select_designs(_search_rows(), 80.0, 90.0)
    rows = _search_rows()
    with pytest.raises(ValueError, match="duplicate candidates"):
        select_designs(__import__("pandas").concat([rows, rows.iloc[[2]]]), 80.0, 150.0)


def test_ephemeris_selection_keeps_the_cr3bp_feasible_rows_only():
    import pandas as pd
    from neoflyby.impulsive.stage import select_designs, select_ephemeris

    cr = select_designs(_search_rows(), 80.0, 150.0)        # A feasible, B over the budget
    eph = pd.DataFrame({"designation": ["A", "B"], "ca_tdb_jd": [1.0, 2.0], "lpoint": ["L1", "L2"],
                        "departure_index": [0, 3], "feasible": [True, True], "reason": ["", ""],
                        "dv_total_ms": [79.0, 84.0], "tof_days": [140.2, 90.1]})
    out = select_ephemeris(eph, cr, 80.0, 150.0)
    assert list(out["designation"]) == ["A"] and out["feasible"].all()
    out = select_ephemeris(eph.assign(dv_total_ms=[81.0, 84.0]), cr, 80.0, 150.0)
    assert not out["feasible"].any() and out["ceiling_feasible"].all()
    with pytest.raises(ValueError, match="no ephemeris-model search row"):
        select_ephemeris(eph.iloc[[1]], cr, 80.0, 150.0)


def _constructed_flyby(departure, dv, tof_days: float):
    """A free-epoch CR3BP Setup (ceiling 30 m/s, 150 days) whose asteroid track passes, on a straight line
    through the synodic frame, the point the departure reaches ``tof_days`` after the impulse ``dv``
    (non-dimensional): a flyby that exists by construction."""
    s0 = departure[stage.ND].to_numpy(dtype=float)
    vdir = departure[[f"unstable_dir_{c}" for c in ("vx", "vy", "vz")]].to_numpy(dtype=float)
    s = s0.copy()
    s[3:] += dv
    P = cr3bp.propagate(s, tof_days / U["T_days"], MU)[:3]
    w = np.array([3e-4, -2e-4, 1e-4])
    t = 2460000.0 + np.linspace(-60, 60, 481)
    return search.Setup(model=models.CR3BP, ctx=models.make_ctx(params=[MU]), t0=0.0, s0=s0, v_unstable=vdir,
                        ast_t=t, ast_X=np.ascontiguousarray(P + np.outer(t - 2460000.0, w)),
                        ast_V=np.ascontiguousarray(np.tile(w, (t.size, 1))), free_epoch=True,
                        time_scale=U["T_days"], t_dep_fixed=0.0, tof_max=150.0 / U["T_days"],
                        dv_unit=1e-3 / U["V_kms"], dv_max_ms=30.0, rtol=1e-12, atol=np.full(42, 1e-14), tol=0.1 / L)


def test_grid_starts_reach_a_flyby_the_unstable_direction_scan_cannot_start_in(departure):
    """A flyby constructed with a 20 m/s impulse 2.2 rad away from the departure's unstable direction (the
    kind of family the independent search found for 2010 XC15 from L1): the scan along the unstable
    direction converges nowhere within 30 m/s, the grid starts converge, and the polish from them reaches the
    track at no more than the constructed 20 m/s; every grid solution re-propagates to the track within 1 km."""
    vdir = departure[[f"unstable_dir_{c}" for c in ("vx", "vy", "vz")]].to_numpy(dtype=float)
    e, th = dc.angles_of(vdir)
    dv = dc.dv_vector(20e-3 / U["V_kms"], e + 1.1, th + 2.0)
    assert np.degrees(np.arccos(dv @ vdir / np.linalg.norm(dv) / np.linalg.norm(vdir))) > 60
    st = _constructed_flyby(departure, dv, 120.0)
    assert search.one_impulse_min(st, 2.0) is None
    # the corrector's basin in this geometry is a few degrees wide: 400 directions (about 10 deg apart)
    sols, n = search.grid_one_impulse(st, 400, [5, 10, 15, 20, 25, 30], 8)
    assert n == 2400 and sols
    for sol in sols:
        Pt, _ = hermite(st.ast_t, st.ast_X, st.ast_V, sol.t_enc)
        assert reprop_miss_cr3bp(st.s0, sol.dv1, 0.0, np.zeros(3), sol.tof, MU, Pt)[1] * L < 1.0
    best = min((p for p in (search.polish(st, s) for s in sols) if p is not None), key=lambda p: p.total_ms)
    assert best.total_ms <= 20.0 + 1e-6, best.total_ms


def test_closest_on_track_caps_equals_a_fresh_flight_to_each_cap(departure):
    """One flight ranked over its prefixes (``corrector.closest_on_track_caps``, the reference's grid
    supplement) gives, for each cap on a sample of the longest flight, exactly what a fresh flight to that
    cap with as many samples finds (``closest_on_track``), and the single-cap case is the grid starts' old
    ranking; a shorter cap never finds a closer approach than a longer one, and never one after itself."""
    vdir = departure[[f"unstable_dir_{c}" for c in ("vx", "vy", "vz")]].to_numpy(dtype=float)
    st = _constructed_flyby(departure, 10e-3 / U["V_kms"] * vdir / np.linalg.norm(vdir), 90.0)
    D, T = st.dynamics(st.atol[:6]), st.track()
    n_sc = st.n_sc
    grid = np.linspace(0.0, st.tof_max, n_sc)
    js = [60, 120, 180, n_sc - 1]                  # caps on samples of the longest flight: 30, 60, 90, 150 days
    for d in search.fibonacci_directions(12):
        dv1 = d * 10.0 * st.dv_unit
        tsc, tast, dist = dc.closest_on_track_caps(D, dv1, grid[js], n_sc, T)
        for k, j in enumerate(js):
            f_tsc, f_tast, f_d = dc.closest_on_track(D, dv1, 0.0, np.zeros(3), False, grid[j], j + 1, T)
            assert dist[k] == pytest.approx(f_d, rel=1e-9, abs=1e-15)
            assert tsc[k] == pytest.approx(f_tsc, rel=1e-9, abs=1e-12) and tsc[k] <= grid[j] + 1e-12
            assert tast[k] == pytest.approx(f_tast, rel=1e-12)
        assert np.all(np.diff(dist) <= 1e-15)
    # one setup: the grid starts' ranking and solutions of the single-limit function
    short = dataclasses.replace(st, tof_max=100.0 / U["T_days"])
    (a, b), n = search.grid_one_impulse_caps([st, short], 60, [5, 10], 4)
    one, n1 = search.grid_one_impulse(st, 60, [5, 10], 4)
    assert n == n1 == 120
    assert [x.total_ms for x in a] == [x.total_ms for x in one]
    assert all(x.tof <= short.tof_max * (1 + 1e-9) for x in b)
    with pytest.raises(ValueError, match="differ only in tof_max"):
        search.grid_one_impulse_caps([st, dataclasses.replace(st, dv_max_ms=20.0)], 10, [5], 1)


@pytest.fixture
def empty_grid_cache():
    """The search's per-process grid flights emptied before and after the test."""
    search._GRID_FLIGHTS.clear()
    yield
    search._GRID_FLIGHTS.clear()


def test_grid_flights_are_kept_per_departure_and_equal_fresh_flights(departure, monkeypatch, empty_grid_cache):
    """The grid trajectories of a departure point are flown once per process (``search.grid_flights``) and
    the kept array is bit-identical to fresh flights (``corrector.grid_flight``; the ranking on it is the
    whole-flight ``closest_on_track_caps``); a second candidate of the same departure point (another
    asteroid track) is served the same array without a flight and gets the ranking and solutions an empty
    cache gives it; a change of anything the flight depends on (departure state, tolerances, samples,
    velocity unit, model parameters, end time, impulse set) is another entry, flown afresh, never a served one."""
    vdir = departure[[f"unstable_dir_{c}" for c in ("vx", "vy", "vz")]].to_numpy(dtype=float)
    st = _constructed_flyby(departure, 10e-3 / U["V_kms"] * vdir / np.linalg.norm(vdir), 90.0)
    other = _constructed_flyby(departure, 12e-3 / U["V_kms"] * vdir / np.linalg.norm(vdir), 80.0)
    assert not np.array_equal(other.ast_X, st.ast_X) and np.array_equal(other.s0, st.s0)
    dirs, mags, t_max = search.fibonacci_directions(20), [5.0, 10.0], float(st.t0 + st.tof_max)

    def fresh(s, dirs=dirs, mags=mags, t_max=t_max):
        D = s.dynamics(s.atol[:6])
        return np.stack([dc.grid_flight(D, d * (m * s.dv_unit), t_max, s.n_sc) for m in mags for d in dirs])

    Y = search.grid_flights(st, dirs, mags, t_max)
    assert np.array_equal(Y, fresh(st)) and not Y.flags.writeable
    D, T = st.dynamics(st.atol[:6]), st.track()
    for i, (m, d) in enumerate((m, d) for m in mags for d in dirs):
        whole = dc.closest_on_track_caps(D, d * (m * st.dv_unit), np.array([t_max]), st.n_sc, T)
        assert [float(x[0]) for x in whole] == [float(x[0]) for x in dc.closest_on_flight_caps(Y[i], st.t0,
                                                                                           np.array([t_max]), T)]
    flown = []
    real = dc.grid_flight
    monkeypatch.setattr(dc, "grid_flight", lambda *a: flown.append(1) or real(*a))
    assert search.grid_flights(other, dirs, mags, t_max) is Y and not flown
    (warm,), n = search.grid_one_impulse_caps([other], 20, mags, 4)
    assert not flown and n == 40                      # served: the same departure point, another asteroid
    search._GRID_FLIGHTS.clear()
    (cold,), _ = search.grid_one_impulse_caps([other], 20, mags, 4)
    assert len(flown) == 40
    assert [(x.total_ms, x.tof, x.t_enc) for x in warm] == [(x.total_ms, x.tof, x.t_enc) for x in cold]
    mu2 = float(st.ctx[6][0]) * (1 + 1e-9)
    changed = [(dataclasses.replace(st, s0=st.s0 + 1e-9), {}), (dataclasses.replace(st, rtol=1e-11), {}),
               (dataclasses.replace(st, atol=st.atol * 2.0), {}), (dataclasses.replace(st, n_sc=st.n_sc - 40), {}),
               (dataclasses.replace(st, dv_unit=st.dv_unit * (1 + 1e-9)), {}),
               (dataclasses.replace(st, ctx=models.make_ctx(params=[mu2])), {}),
               (st, {"t_max": t_max * (1 - 1e-3)}), (st, {"dirs": search.fibonacci_directions(21)}),
               (st, {"mags": [5.0]})]
    for s_, kw in changed:
        flown.clear()
        got = search.grid_flights(s_, **{"dirs": dirs, "mags": mags, "t_max": t_max, **kw})
        args = {"dirs": dirs, "mags": mags, "t_max": t_max, **kw}
        assert len(flown) == len(args["dirs"]) * len(args["mags"]), kw
        assert np.array_equal(got, fresh(s_, **args)), kw


def test_each_tof_level_gets_the_grid_starts_ranked_within_it(departure, monkeypatch):
    """The grid trajectories are ranked at the ceiling and again at every TOF level over their prefix
    (search.grid_one_impulse_caps, one flight each), and a level's design is never dearer than the cheapest
    grid solution of its own ranking (polish off, so the level's pick is among its starts). Before, only the
    ceiling's ranking started the corrector: 2001 WN5 L1 departure 2 of the design reference got 51.5 m/s
    where the 130-d ranking reaches 8.33 m/s at 127 d."""
    st, _ = _constructed(departure)
    levels = [100.0 / U["T_days"], 105.0 / U["T_days"]]
    grid = (40, [5, 10, 20, 30], 3)
    seen = []
    real = search.grid_one_impulse_caps

    def spy(setups, *a):
        seen.append(sorted(s.tof_max for s in setups))
        return real(setups, *a)

    monkeypatch.setattr(search, "grid_one_impulse_caps", spy)
    out = search.design_levels(st, search.Effort(8, 2, 2.0, False, 1, 0.0, grid), 7, tof_levels=levels)
    assert seen == [sorted(levels + [st.tof_max])]
    per_level, _ = real([dataclasses.replace(st, tof_max=lv) for lv in levels], *grid)
    for (sol, _), lv, g in zip(out, levels, per_level):
        assert sol is not None and sol.tof <= lv * (1 + 1e-9)
        if g:
            assert sol.total_ms <= min(x.total_ms for x in g) + 1e-9


def test_a_level_s_own_grid_design_survives_an_empty_ceiling(departure, monkeypatch):
    """When nothing converges at the ceiling (no GA individual, no one-impulse minimum, no ceiling-ranked grid
    start, no mid-course design) but a TOF level's own grid ranking does, that level keeps its design and the
    ceiling gets it too (a shorter TOF satisfies the longer limit). Before, design_levels returned every level
    empty as soon as the ceiling's pool was empty (issue 33). The ceiling's share is removed here by hand, so
    the test reaches the branch whatever the constructed case's own ranking does."""
    st, _ = _constructed(departure)
    levels = [115.0 / U["T_days"], 130.0 / U["T_days"]]
    grid = (40, [5, 10, 20, 30], 3)
    real = search.grid_one_impulse_caps

    def ceiling_blind(setups, *a, **k):
        per_cap, n = real(setups, *a, **k)
        return [[]] + per_cap[1:], n

    monkeypatch.setattr(search, "grid_one_impulse_caps", ceiling_blind)
    monkeypatch.setattr(search, "ga_search", lambda *a, **k: (None, 0, []))
    monkeypatch.setattr(search, "one_impulse_min", lambda *a, **k: None)
    monkeypatch.setattr(search, "grid_midcourse", lambda *a, **k: [])   # no mid-course design at the ceiling
    per_level, _ = real([dataclasses.replace(st, tof_max=lv) for lv in levels], *grid)
    assert any(per_level), "the constructed case must have a grid design within a level"
    out = search.design_levels(st, search.Effort(8, 2, 2.0, False, 1, 0.0, grid), 7, tof_levels=levels)
    for (sol, _), lv, g in zip(out, levels, per_level):
        if g:
            assert sol is not None and sol.tof <= lv * (1 + 1e-9)
            assert sol.total_ms <= min(x.total_ms for x in g) + 1e-9
    found = [sol for sol, _ in out[:-1] if sol is not None]
    assert out[-1][0] is not None and out[-1][0].total_ms <= min(s.total_ms for s in found) + 1e-9
    assert out[-1][0].tof <= st.tof_max * (1 + 1e-9)


def test_stm_to_end_is_the_flight_sensitivity_to_a_velocity_change(departure):
    """corrector.stm_to_end composes Phi(tf, t_k) from pieces restarted at every sample; its position-velocity
    block must be the sensitivity of the encounter position to a velocity change at t_k, measured here by
    central differences of two plain-wrapper flights (cr3bp.propagate), and Phi(tf, t0) the same at t0."""
    st, _ = _constructed(departure)
    sol = search.solve_fixed(st, 30.0, False, 0.0, 0.0)
    assert sol.ok
    times = np.array([0.3, 0.9, 1.4]) * sol.tof
    Phis, Phi0 = dc.stm_to_end(st.dynamics(), sol.dv1, times, sol.tof)
    h = 1e-7
    for t_k, Phi in list(zip(times, Phis)) + [(0.0, Phi0)]:
        s = st.s0.copy()
        s[3:] += sol.dv1
        s_k = cr3bp.propagate(s, t_k, MU) if t_k > 0 else s
        fd = np.empty((3, 3))
        for j in range(3):
            a, b = s_k.copy(), s_k.copy()
            a[3 + j] += h
            b[3 + j] -= h
            fd[:, j] = (cr3bp.propagate(a, sol.tof - t_k, MU)[:3] - cr3bp.propagate(b, sol.tof - t_k, MU)[:3]) / (2 * h)
        assert np.allclose(Phi[:3, 3:6], fd, rtol=1e-5, atol=1e-6 * np.abs(fd).max())


def test_primer_vector_predicts_the_first_order_cost_of_a_second_impulse(departure):
    """Primer-vector theory (search.primer_magnitudes, Lion & Handelsman 1968): p(t0) is the first impulse's
    direction, and a second impulse eps p/|p| at t_k with dv1 re-targeted by -Phi_rv(tf,t0)^-1 Phi_rv(tf,t_k) dv2
    meets the old encounter point to second order in eps (flown: the miss falls about 4x when eps halves) and
    changes |dv1| by -eps |p(t_k)| to first order (the rest falls about 4x too) - so the total falls exactly
    where |p| > 1."""
    st, _ = _constructed(departure)
    sol = search.solve_fixed(st, 30.0, False, 0.0, 0.0)
    times, mag, p, Ak, A0 = search.primer_magnitudes(st, sol, n_t=24)
    u1 = sol.dv1 / np.linalg.norm(sol.dv1)
    assert np.allclose(np.linalg.solve(A0.T, u1) @ A0, u1)                  # p(t0) = u1 by construction
    D = st.dynamics(st.atol[:6])
    r_enc = dc.fly(D, sol.dv1, 0.0, np.zeros(3), False, sol.tof, False)[0][:3]
    for k in (3, 12, 20):
        miss, dcost = [], []
        for eps in (1.0, 0.5):
            dv2 = eps * st.dv_unit * p[k] / mag[k]
            dv1 = sol.dv1 - np.linalg.solve(A0, Ak[k] @ dv2)
            rf = dc.fly(D, dv1, times[k], dv2, True, sol.tof, False)[0][:3]
            miss.append(np.linalg.norm(rf - r_enc))
            dcost.append((np.linalg.norm(dv1) - np.linalg.norm(sol.dv1)) / st.dv_unit + eps * mag[k])
        assert 2.5 < miss[0] / miss[1] < 6.0, (k, miss)
        # the first-order error of the cost change: second order in eps (about 4x smaller at half eps)
        assert abs(dcost[0]) < 0.05 * mag[k] and abs(dcost[1]) < 0.4 * abs(dcost[0]) + 1e-9, (k, dcost)


def test_primer_polish_opens_a_second_impulse_where_one_impulse_is_not_optimal(departure):
    """Where |p| > 1 on a converged one-impulse design, the primer starts' polish ends cheaper than that design
    with two impulses and its re-propagated flight meets the track within 1 km; where |p| <= 1 throughout
    there are no starts."""
    st, _ = _constructed(departure)
    sol = search.solve_fixed(st, 30.0, False, 0.0, 0.0)
    _, mag, _, _, _ = search.primer_magnitudes(st, sol)
    starts = search.primer_starts(st, sol)
    assert (mag.max() > 1.0) == bool(starts)
    info = {}
    best = search.primer_polished(st, [sol], sol, info)
    assert info["primer_starts"] == len(starts)
    if starts:
        assert best is not sol and best.two and best.total_ms < sol.total_ms - 1e-6
        Pt, _ = hermite(st.ast_t, st.ast_X, st.ast_V, best.t_enc)
        _, miss = reprop_miss_cr3bp(st.s0, best.dv1, best.t2, best.dv2, best.tof, MU, Pt)
        assert miss * L < 1.0


def test_midcourse_designs_retarget_the_fixed_epoch_encounter(departure):
    """search.midcourse_designs on a fixed-epoch problem (the CR3BP flyby of _constructed with the encounter
    epoch tied to the TOF, as in the ephemeris model): with the constructing impulse the correction is nil;
    with that impulse turned by 0.01 rad (a miss of thousands of km) Newton on dv2 converges at each t2, and
    the design re-propagated by the plain wrappers meets the point within 1 km; a free-epoch problem without
    an encounter epoch is refused, and so is one given to a fixed-epoch problem."""
    st, P = _constructed(departure)
    tof = 110.0 / U["T_days"]
    fixed = dataclasses.replace(st, free_epoch=False, t_dep_fixed=2460000.0 - 110.0)
    vdir = departure[[f"unstable_dir_{c}" for c in ("vx", "vy", "vz")]].to_numpy(dtype=float)
    e, th = dc.angles_of(vdir)
    dv = dc.dv_vector(30.0 * st.dv_unit, e + 0.08, th - 0.08)
    (exact,) = search.midcourse_designs(fixed, dv, tof, [0.5 * tof])
    assert exact.mag2_ms < 1e-3 and exact.miss * L < 1.0
    bent = dc.dv_vector(30.0 * st.dv_unit, e + 0.09, th - 0.08)
    s_miss = st.s0.copy()
    s_miss[3:] += bent
    assert np.linalg.norm(cr3bp.propagate(s_miss, tof, MU)[:3] - P) * L > 1000.0
    sols = search.midcourse_designs(fixed, bent, tof, [0.3 * tof, 0.5 * tof, 0.7 * tof])
    assert len(sols) == 3
    for sol in sols:
        assert sol.two and sol.mag2_ms > 0.1
        _, miss = reprop_miss_cr3bp(st.s0, sol.dv1, sol.t2, sol.dv2, sol.tof, MU, P)
        assert miss * L < 1.0
    with pytest.raises(ValueError, match="needs t_enc"):
        search.midcourse_designs(st, dv, tof, [0.5 * tof])
    with pytest.raises(ValueError, match="no t_enc"):
        search.midcourse_designs(fixed, dv, tof, [0.5 * tof], t_enc=2460000.0)


def test_grid_midcourse_retargets_the_free_epoch_encounter_of_a_grid_trial(departure):
    """search.grid_midcourse in the free-epoch CR3BP: a grid trial whose impulse is turned 0.01 rad from the one
    that builds the flyby (so its flight misses the track point by thousands of km) gets a second impulse at
    0.3, 0.5 and 0.7 of its TOF that meets the track at the trial's epoch: three two-impulse designs whose
    plain-wrapper re-propagation meets the constructed point within 1 km, with the trial's impulse and TOF."""
    st, P = _constructed(departure)
    tof = 110.0 / U["T_days"]
    vdir = departure[[f"unstable_dir_{c}" for c in ("vx", "vy", "vz")]].to_numpy(dtype=float)
    e, th = dc.angles_of(vdir)
    bent = dc.dv_vector(1.0, e + 0.09, th - 0.08)
    s_miss = st.s0.copy()
    s_miss[3:] += bent * 30.0 * st.dv_unit
    assert np.linalg.norm(cr3bp.propagate(s_miss, tof, MU)[:3] - P) * L > 1000.0
    sols = search.grid_midcourse(st, [(0.0, 30.0, bent, tof, 2460000.0)])
    assert len(sols) == 3
    for sol, f in zip(sols, search.MIDCOURSE_FRACTIONS):
        assert sol.two and sol.mag2_ms > 0.1 and abs(sol.mag1_ms - 30.0) < 1e-9
        assert abs(sol.t2 - (st.t0 + f * tof)) < 1e-12 and abs(sol.tof - tof) < 1e-12 and sol.t_enc == 2460000.0
        _, miss = reprop_miss_cr3bp(st.s0, sol.dv1, sol.t2, sol.dv2, sol.tof, MU, P)
        assert miss * L < 1.0


def test_grid_midcourse_polishes_a_retargeting_dearer_than_the_ceiling(departure):
    """A mid-course re-targeting dearer than the ceiling is a polish start, not a design (issue 33: 2011 LJ19
    L2 departure 4, 98.94 m/s by the independent two-impulse search, where every re-targeting of the stage
    was above its 100-m/s ceiling and was dropped). Here a 40-m/s grid trial turned 0.3 rad off the
    constructing impulse re-targets at 65-94 m/s, above a 40-m/s ceiling; the designs made of it end within
    the ceiling and the TOF limit and meet the track within 1 km by the plain wrappers. A trial whose
    re-targetings are all dearer than MIDCOURSE_START_FACTOR times the ceiling gives nothing."""
    st, _ = _constructed(departure)
    st = dataclasses.replace(st, dv_max_ms=40.0)
    tof = 110.0 / U["T_days"]
    vdir = departure[[f"unstable_dir_{c}" for c in ("vx", "vy", "vz")]].to_numpy(dtype=float)
    e, th = dc.angles_of(vdir)
    bent = dc.dv_vector(1.0, e + 0.38, th - 0.08)
    t2s = [st.t0 + f * tof for f in search.MIDCOURSE_FRACTIONS]
    wide = dataclasses.replace(st, dv_max_ms=1e6)
    raw = search.midcourse_designs(wide, bent * 40.0 * st.dv_unit, tof, t2s, t_enc=2460000.0)
    assert raw and all(r.total_ms > st.dv_max_ms for r in raw)              # none is a design by itself
    assert not search.midcourse_designs(st, bent * 40.0 * st.dv_unit, tof, t2s, t_enc=2460000.0)
    sols = search.grid_midcourse(st, [(0.0, 40.0, bent, tof, 2460000.0)])
    assert sols
    for sol in sols:
        assert sol.source == "midcourse polish" and sol.total_ms <= st.dv_max_ms
        assert sol.tof <= st.tof_max * (1 + 1e-9)
        Pt, _ = hermite(st.ast_t, st.ast_X, st.ast_V, sol.t_enc)
        _, miss = reprop_miss_cr3bp(st.s0, sol.dv1, sol.t2, sol.dv2, sol.tof, MU, Pt)
        assert miss * L < 1.0
    low = dataclasses.replace(st, dv_max_ms=min(r.total_ms for r in raw) / search.MIDCOURSE_START_FACTOR - 1.0)
    assert search.grid_midcourse(low, [(0.0, 40.0, bent, tof, 2460000.0)]) == []


def test_grid_picks_feed_the_midcourse_in_their_own_layout(departure):
    """The trials grid_one_impulse_caps hands out through ``picks`` are what grid_midcourse reads: per setup the
    started trials (closest distance, |dv1| m/s, unit direction, TOF model time, track time), each within its
    setup's limits; every design grid_midcourse makes of them keeps its trial's impulse and TOF and meets the
    track at its trial's epoch, within 1 km by the plain wrappers."""
    st, _ = _constructed(departure)
    short = dataclasses.replace(st, tof_max=100.0 / U["T_days"])
    picks = []
    _, n = search.grid_one_impulse_caps([st, short], 40, [20.0, 40.0], 6, picks)
    assert n == 80 and len(picks) == 2 and all(len(p) == 6 for p in picks)
    for setup, started in zip((st, short), picks):
        for dmin, m, d, tof, t_ast in started:
            assert dmin >= 0 and m in (20.0, 40.0) and abs(np.linalg.norm(d) - 1.0) < 1e-12
            assert 0 < tof <= setup.tof_max * (1 + 1e-12) and st.ast_t[0] <= t_ast <= st.ast_t[-1]
    sols = search.grid_midcourse(st, picks[0])
    assert sols                   # the constructed flyby's neighbourhood: some trial re-targets within 100 m/s
    for sol in sols:
        tof, t_ast = next((tof, t_ast) for _, m, d, tof, t_ast in picks[0]
                          if np.allclose(d * (m * st.dv_unit), sol.dv1, rtol=0, atol=1e-15))
        assert abs(sol.tof - tof) < 1e-12 and sol.t_enc == t_ast
        P = hermite(st.ast_t, st.ast_X, st.ast_V, t_ast)[0]
        _, miss = reprop_miss_cr3bp(st.s0, sol.dv1, sol.t2, sol.dv2, sol.tof, MU, P)
        assert miss * L < 1.0


def _cr3bp_rhs_plain(t, y, mu):
    """The CR3BP equations written out again (synodic, nd), independent of the package's kernels."""
    x, yy, z, vx, vy, vz = y
    r1 = np.sqrt((x + mu) ** 2 + yy ** 2 + z ** 2)
    r2 = np.sqrt((x - 1 + mu) ** 2 + yy ** 2 + z ** 2)
    ax = 2 * vy + x - (1 - mu) * (x + mu) / r1 ** 3 - mu * (x - 1 + mu) / r2 ** 3
    ay = -2 * vx + yy - (1 - mu) * yy / r1 ** 3 - mu * yy / r2 ** 3
    az = -(1 - mu) * z / r1 ** 3 - mu * z / r2 ** 3
    return [vx, vy, vz, ax, ay, az]


def _two_impulse_problem(departure, t2_days=40.0, tof_days=110.0):
    from neoflyby.flyby_problem import FlybyProblem

    st, _ = _constructed(departure)
    pr = FlybyProblem("cr3bp", models.CR3BP, models.make_ctx(params=[MU]), 0.0, st.s0, st.ast_t, st.ast_X, st.ast_V,
                      U["T_days"], L, U["T_s"], U["V_kms"], st.v_unstable, True, mu=MU)
    dv1, dv2 = np.array([12.0, -20.0, 5.0]), np.array([-3.0, 4.0, 2.5])     # m/s, synodic axes
    pr.row = {"designation": "constructed", "lpoint": "L2", "departure_index": 2, "n_impulses": 2,
              "t_dv2_days": t2_days, "tof_days": tof_days, "encounter_tdb_jd": 2460000.0,
              **{f"dv1_syn_{c}_ms": v for c, v in zip("xyz", dv1)}, **{f"dv2_syn_{c}_ms": v for c, v in zip("xyz", dv2)}}
    return pr, dv1 * pr.dv_unit, dv2 * pr.dv_unit


def test_fly_matches_an_independent_piecewise_integration(departure):
    """FlybyProblem.fly of a stored two-impulse row against scipy's DOP853 on the CR3BP equations written out
    in the test: dv1 at departure, dv2 at t_dv2, samples before and after it."""
    from scipy.integrate import solve_ivp

    pr, dv1, dv2 = _two_impulse_problem(departure)
    t2, tf = 40.0 / U["T_days"], 110.0 / U["T_days"]
    times = np.linspace(0.0, tf, 23)
    S = pr.fly(times)
    s = pr.s0.copy()
    s[3:] += dv1
    a = solve_ivp(_cr3bp_rhs_plain, (0.0, t2), s, args=(MU,), method="DOP853", rtol=1e-12, atol=1e-14,
                  dense_output=True)
    sb = a.y[:, -1].copy()
    sb[3:] += dv2
    b = solve_ivp(_cr3bp_rhs_plain, (t2, tf), sb, args=(MU,), method="DOP853", rtol=1e-12, atol=1e-14,
                  dense_output=True)
    ref = np.array([a.sol(t) if t < t2 else b.sol(t) for t in times])
    assert np.max(np.abs(S[:, :3] - ref[:, :3])) * L < 1.0          # km, over 110 days
    assert np.linalg.norm(pr.final_state()[:3] - ref[-1, :3]) * L < 1.0
    assert np.linalg.norm(pr.final_state()[:3] - S[-1, :3]) * L < 1e-2
    assert len(pr.path(50)) == 52          # 51 evenly spaced samples and the epoch of dv2


def test_fly_stm_is_the_finite_difference_of_the_flight(departure):
    """Phi(tf, t0) of fly(..., stm=True) across the second impulse equals central differences of the flown
    final state in the departure state."""
    from dataclasses import replace

    pr, _, _ = _two_impulse_problem(departure)
    tf = 110.0 / U["T_days"]
    _, Phi = pr.fly(np.array([tf]), stm=True)
    imp = pr.impulses()
    h = 1e-7
    fd = np.empty((6, 6))
    for j in range(6):
        e = np.zeros(6)
        e[j] = h
        hi = replace(pr, s0=pr.s0 + e).fly(np.array([tf]), imp)[0]
        lo = replace(pr, s0=pr.s0 - e).fly(np.array([tf]), imp)[0]
        fd[:, j] = (hi - lo) / (2 * h)
    assert np.allclose(Phi[0], fd, rtol=1e-4, atol=1e-4 * np.abs(fd).max())


def test_fly_refuses_a_second_impulse_outside_the_flight(departure):
    pr, _, _ = _two_impulse_problem(departure, t2_days=130.0, tof_days=110.0)
    with pytest.raises(ValueError, match="t_dv2_days 130.0 is not inside"):
        pr.fly(np.array([0.0, 1.0]))
