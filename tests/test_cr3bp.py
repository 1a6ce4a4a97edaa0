"""CR3BP: Jacobi conservation, STM vs finite differences, halo closure/period/size, manifolds, frames."""
import numpy as np
import pytest

from neoflyby.constants import GM_KM3_S2
from neoflyby.cr3bp import halo as halo_mod
from neoflyby.cr3bp import manifolds as mf
from neoflyby.cr3bp import stage
from neoflyby.dynamics import cr3bp, dop853, models

MU = 3.0404234e-6
L = 149597870.7
EXT = (500000.0, 1500000.0, 800000.0)


@pytest.fixture(scope="module")
def halos():
    H, S, objs = stage.compute_halos(["L1", "L2"], "northern", EXT, MU, L, 2001)
    return H, S, objs


def test_lagrange_points_are_equilibria():
    for lp in ("L1", "L2"):
        x, g = cr3bp.collinear_point(lp, MU)
        out = np.empty(6)
        cr3bp.rhs(0.0, np.array([x, 0, 0, 0, 0, 0.0]), out, np.array([MU]))
        assert np.abs(out).max() < 1e-12
        assert 0.009 < g < 0.0102  # about 1.5 million km


def test_jacobi_conserved_on_a_generic_trajectory():
    s0 = np.array([0.985, 0.003, 0.001, 0.002, -0.008, 0.001])
    t = np.linspace(0, 6.0, 500)
    X = cr3bp.sample(s0, t, MU)
    C = cr3bp.jacobi_constant(X, MU)
    assert np.abs(C - C[0]).max() < 1e-12


def test_cr3bp_stm_matches_central_differences():
    # near the L1 halo, 116 days (the flow stretches ~20x); fixed steps so FD sees the same discrete map
    s0 = np.array([0.9889, 0.0, 0.0030, 0.0, 0.0101, 0.0])
    ctx = models.make_ctx(params=[MU])
    n, T = 3000, 2.0
    y = dop853.propagate_fixed(models.CR3BP_STM, ctx, 0.0, np.concatenate([s0, np.eye(6).ravel()]), T, n)
    Phi = y[6:].reshape(6, 6)
    F = np.empty((6, 6))
    for k in range(6):
        d = np.zeros(6)
        d[k] = 1e-7
        F[:, k] = (dop853.propagate_fixed(models.CR3BP, ctx, 0.0, s0 + d, T, n)
                   - dop853.propagate_fixed(models.CR3BP, ctx, 0.0, s0 - d, T, n)) / 2e-7
    assert max(np.linalg.norm(Phi[:, k] - F[:, k]) / np.linalg.norm(F[:, k]) for k in range(6)) < 1e-6
    # and the adaptive propagator gives the same STM
    _, Phi_a = cr3bp.propagate(s0, T, MU, stm=True)
    assert np.abs(Phi_a - Phi).max() / np.abs(Phi).max() < 1e-8


def test_halos_close_conserve_jacobi_and_match_size(halos):
    H, S, objs = halos
    for _, h in H.iterrows():
        assert h.closure_err < 1e-10
        assert h.jacobi_drift < 1e-12
        for ax, target in zip("xyz", EXT):
            assert abs(h[f"extent_{ax}_km"] / target - 1) < 0.05
        assert h.stability_index > 100
    per = dict(zip(H["lpoint"], H["period_days"]))
    assert 177.0 < per["L1"] < 178.0
    assert 179.0 < per["L2"] < 181.0


def test_halo_is_periodic_by_independent_propagation(halos):
    """Propagate the stored initial state one period with plain scipy DOP853 (an independent integrator)."""
    from scipy.integrate import solve_ivp

    H, _, _ = halos
    for _, h in H.iterrows():
        s0 = np.array([h[f"{c}0"] for c in stage.ND])

        def f(t, y):
            out = np.empty(6)
            cr3bp.rhs(t, y, out, np.array([MU]))
            return out

        sol = solve_ivp(f, (0, h.period_nd), s0, method="DOP853", rtol=1e-13, atol=1e-15)
        assert np.abs(sol.y[:, -1] - s0).max() < 1e-8


def test_departures_unstable_direction_is_an_eigenvector_at_every_point(halos):
    _, _, objs = halos
    h = objs[("L2", "northern")]
    d = mf.departure_points(h, 9)
    lam, _ = mf.unstable_eigenvector(h.monodromy)
    assert np.allclose(np.diff(d["phase"]), 1 / 9)
    for k in (0, 4, 7):
        _, M_k = cr3bp.propagate(d["state"][k], h.period, MU, stm=True)
        v = d["unstable_dir"][k]
        Mv = M_k @ v
        assert np.linalg.norm(Mv / lam - v) < 1e-5 * np.linalg.norm(v)


def test_manifolds_leave_away_from_earth(halos):
    H, S, _ = halos
    dep = stage.compute_departures(H, "northern", 9, L)
    man = stage.compute_manifolds(dep, MU, [80.0], 150.0, 1.0, L)
    xL1 = S[(S.lpoint == "L1") & (S.family == "northern")]["x_emb_au"].min()
    xL2 = S[(S.lpoint == "L2") & (S.family == "northern")]["x_emb_au"].max()
    for (lp, k, dv), g in man.groupby(["lpoint", "departure_index", "dv_ms"]):
        assert g["dist_emb_au"].iloc[-1] > 3 * g["dist_emb_au"].iloc[0]
        end_x = g["x_emb_au"].iloc[-1]
        assert (end_x < xL1) if lp == "L1" else (end_x > xL2)
        # impulse size: velocity jump of 80 m/s at t = 0
        d = dep[(dep.lpoint == lp) & (dep.departure_index == k)].iloc[0]
        dv_kms = np.linalg.norm(g[["vx", "vy", "vz"]].iloc[0].to_numpy() - d[["vx", "vy", "vz"]].to_numpy(dtype=float))
        assert abs(dv_kms * stage.units(L)["V_kms"] * 1000 - 80.0) < 1e-6


def test_synodic_frame_round_trip_and_emb_fixed():
    from neoflyby.ephem.de421 import helio_ecl_state
    from neoflyby.frames import inertial_to_synodic, inertial_to_synodic_many, synodic_to_inertial

    et = np.array([0.0, 3e8, 9e8])
    emb = helio_ecl_state(3, et)
    k = GM_KM3_S2[3] / (GM_KM3_S2[10] + GM_KM3_S2[3])
    syn = inertial_to_synodic_many(emb, emb, GM_KM3_S2[10], GM_KM3_S2[3])
    assert np.allclose(syn, [[1 - k, 0, 0, 0, 0, 0]] * 3, atol=1e-12)
    sun = inertial_to_synodic_many(np.zeros((3, 6)), emb, GM_KM3_S2[10], GM_KM3_S2[3])
    assert np.allclose(sun[:, :3], [[-k, 0, 0]] * 3, atol=1e-12)
    x = np.array([1.01, 0.002, -0.001, 0.003, 0.01, -0.002])
    back = inertial_to_synodic(synodic_to_inertial(x, emb[1], GM_KM3_S2[10], GM_KM3_S2[3]), emb[1],
                               GM_KM3_S2[10], GM_KM3_S2[3])
    assert np.allclose(back, x, atol=1e-12)
    # the vectorised and single-epoch versions agree
    s = synodic_to_inertial(x, emb[2], GM_KM3_S2[10], GM_KM3_S2[3])
    assert np.allclose(inertial_to_synodic_many(s[None], emb[2:3], GM_KM3_S2[10], GM_KM3_S2[3])[0], x, atol=1e-12)


def test_richardson_guess_is_close_for_small_orbits():
    g, T = halo_mod.richardson_guess(MU, "L1", 1e5 / L)
    s, th, it = halo_mod.correct(g, MU)
    # third order: x0 within 1 % of gamma (~15,000 km), period within 0.2 %; a wrong coefficient sign fails this
    assert abs(s[0] - g[0]) < 1e-4 and abs(2 * th - T) / T < 2e-3 and it <= 6


def test_a_halo_the_family_does_not_reach_is_refused_naming_the_extents():
    """Twice the default size about L2 (1,000,000 x 3,000,000 x 1,600,000 km): the third-order guess at that
    amplitude led the corrector off the family (before: a one-year heliocentric orbit in a run, or a
    'no x-z plane crossing' error here); now the family is continued from a guess at 0.3 gamma and the
    request is refused with the key to change. 1.5 times the default size is reached: a closed halo about
    the point, period 170-181 d, within 2 gamma of it."""
    with pytest.raises(ValueError, match=r"halo\.extents_km"):
        halo_mod.halo_for_extents("L2", MU, L, (1000000.0, 3000000.0, 1600000.0))
    for lp in ("L1", "L2"):
        h = halo_mod.halo_for_extents(lp, MU, L, (750000.0, 2250000.0, 1200000.0))
        xL, g = cr3bp.collinear_point(lp, MU)
        assert h.closure_err < 1e-10 and 170.0 < h.period * 365.25 / (2 * np.pi) < 181.0
        assert np.linalg.norm(h.samples[:, :3] - [xL, 0, 0], axis=1).max() < 2 * g
        assert 1.1 < h.extents_nd[2] * L / 800000.0 < 1.9      # larger than the default's z range


def test_an_orbit_that_is_no_halo_about_the_point_is_refused():
    """The symmetric corrector accepts any x-z-symmetric periodic orbit: a circle about the Sun of radius
    1 (non-dimensional) passes it, and must not pass the halo stage."""
    t = np.linspace(0.0, 2 * np.pi, 401)
    X = np.column_stack([np.cos(t), np.sin(t), np.zeros_like(t), -np.sin(t), np.cos(t), np.zeros_like(t)])
    h = halo_mod.Halo(lpoint="L2", family="northern", mu=MU, state0=X[0], period=2 * np.pi,
                      corrector_iterations=1, extents_nd=X[:, :3].max(0) - X[:, :3].min(0), samples=X)
    with pytest.raises(ValueError, match="not a halo about L2"):
        halo_mod.check_about_the_point(h, "L2", MU, L, (1.0, 2.0, 3.0))


def test_an_orbit_near_the_point_that_crosses_the_barycentre_is_refused():
    """Within 2 gamma of L2 but across the plane x = 1 - mu (a circle of radius 0.5 gamma about the EMB): the
    crossing test alone refuses it."""
    xL, g = cr3bp.collinear_point("L2", MU)
    t = np.linspace(0.0, 2 * np.pi, 401)
    c = np.array([1.0 - MU, 0.0, 0.0])
    X = np.column_stack([c[0] + 0.5 * g * np.cos(t), 0.5 * g * np.sin(t), np.zeros_like(t), np.zeros((len(t), 3))])
    assert np.linalg.norm(X[:, :3] - [xL, 0, 0], axis=1).max() < 2 * g
    h = halo_mod.Halo(lpoint="L2", family="northern", mu=MU, state0=X[0], period=2 * np.pi,
                      corrector_iterations=1, extents_nd=X[:, :3].max(0) - X[:, :3].min(0), samples=X)
    with pytest.raises(ValueError, match="crosses"):
        halo_mod.check_about_the_point(h, "L2", MU, L, (1.0, 2.0, 3.0))
