"""The independent impulsive search (neoflyby.diagnostics.independent_search; issue 33): its dynamics, frame, track
and targeting against analytic facts, not against the design stage."""
import numpy as np
import pytest

from neoflyby.diagnostics import independent_search as I

GM_SUN, GM_EMB = 1.32712440041e11, 4.03503233e5   # km^3/s^2 (DE421 to the digits these tests need)


@pytest.fixture(scope="module")
def u():
    return I.Units(GM_SUN, GM_EMB)


def _l1(mu):
    """Sun-EMB L1 on the x axis: the root of the collinear equilibrium condition, by bisection."""
    def f(x):
        return x - (1 - mu) * (x + mu) / abs(x + mu) ** 3 - mu * (x - 1 + mu) / abs(x - 1 + mu) ** 3
    lo, hi = 0.9, 1 - mu - 1e-6
    for _ in range(200):
        m = 0.5 * (lo + hi)
        lo, hi = (m, hi) if f(lo) * f(m) > 0 else (lo, m)
    return 0.5 * (lo + hi)


def _jacobi(s, mu):
    x, y, z, vx, vy, vz = s.T
    r1 = np.sqrt((x + mu) ** 2 + y ** 2 + z ** 2)
    r2 = np.sqrt((x - 1 + mu) ** 2 + y ** 2 + z ** 2)
    return x ** 2 + y ** 2 + 2 * (1 - mu) / r1 + 2 * mu / r2 - (vx ** 2 + vy ** 2 + vz ** 2)


def test_right_hand_side_has_the_collinear_equilibrium_and_conserves_the_jacobi_constant(u):
    xl = _l1(u.mu)
    assert abs(1 - xl - 0.01) < 0.001                          # about 1.5e6 km sunward of the EMB
    f = I.rhs(u.mu)
    assert np.abs(f(0.0, np.array([xl, 0, 0, 0, 0, 0.0]))).max() < 1e-12
    s0 = np.array([[xl + 1e-3, 0.0, 2e-3, 0.0, 5e-3, 0.0], [xl - 2e-3, 1e-3, 0.0, 1e-3, 0.0, 1e-3]])
    S = I.propagate_to(u.mu, s0[0], np.array([[0, 0, 0.0], s0[1, 3:] - s0[0, 3:]]), np.array([2.0, 3.0]), 1e-12)
    # the second trajectory starts from s0[0]'s position with s0[1]'s velocity
    start = np.array([s0[0], np.r_[s0[0, :3], s0[1, 3:]]])
    assert np.abs(_jacobi(S, u.mu) - _jacobi(start, u.mu)).max() < 1e-9


def test_synodic_frame_puts_the_sun_and_the_emb_where_the_cr3bp_has_them(u):
    """Any EMB state: the EMB maps to (1 - mu, 0, 0) and the Sun (the heliocentric origin) to (-mu, 0, 0); and the
    rate of a point fixed in the rotating frame is zero."""
    rng = np.random.default_rng(1)
    r = rng.normal(size=(5, 3)) * 1.5e8
    v = np.cross([0, 0, 1.0], r) / np.linalg.norm(r, axis=1)[:, None] * 29.78 + rng.normal(size=(5, 3)) * 0.3
    emb = np.hstack([r, v])
    X, Xd = I.synodic_positions(emb, emb, u.mu, rates=True)
    assert np.allclose(X, [[1 - u.mu, 0, 0]] * 5, atol=1e-14)
    assert np.allclose(Xd, 0.0, atol=1e-18)
    assert np.allclose(I.synodic_positions(np.zeros((5, 6)), emb, u.mu), [[-u.mu, 0, 0]] * 5, atol=1e-14)


def test_track_interpolates_between_samples_to_metres(u):
    """A uniformly moving point on a circle of the synodic plane, sampled every 4 h with exact slopes: the spline
    between samples within 1 m (a 4-hour Hermite cubic of a 0.1-au circle)."""
    t = 2460000.0 + np.arange(0, 60, 1 / 6)
    w = 2 * np.pi / 365.25
    X = np.stack([1 + 0.1 * np.cos(w * (t - t[0])), 0.1 * np.sin(w * (t - t[0])), 0 * t], axis=1)
    dX = np.stack([-0.1 * w * np.sin(w * (t - t[0])), 0.1 * w * np.cos(w * (t - t[0])), 0 * t], axis=1)
    tr = I.Track(t, X, dX)
    tm = t[:-1] + 1 / 12
    exact = np.stack([1 + 0.1 * np.cos(w * (tm - t[0])), 0.1 * np.sin(w * (tm - t[0])), 0 * tm], axis=1)
    assert np.abs(tr(tm) - exact).max() * u.L < 1e-3
    assert np.abs(tr.rate(t) - dX).max() < 1e-12


def test_targeting_recovers_a_known_single_impulse_flyby(u):
    """A target placed on a trajectory flown with a known 20 m/s impulse (the 'asteroid' crosses that point at
    5 km/s): the grid plus local solve finds a flyby within 1 km at no more than the known impulse."""
    xl = _l1(u.mu)
    s0 = np.array([xl, 0.0, 1e-3, 0.0, 8e-3, 0.0])
    dv_true = np.array([[0.6, -0.3, 0.74]]) / np.linalg.norm([0.6, -0.3, 0.74]) * (20e-3 / u.V)
    tau = 90.0 / u.T_d
    hit = I.propagate_to(u.mu, s0, dv_true, np.array([tau]), 1e-12)[0, :3]
    t_enc = 2460100.0
    t = t_enc + np.arange(-30, 30, 1 / 6)
    vel = np.array([0.3, -1.0, 0.2]) / np.linalg.norm([0.3, -1.0, 0.2]) * (5.0 / u.V) * (86400 / u.T_s)
    X = hit[None, :] + (t - t_enc)[:, None] * vel[None, :]
    tr = I.Track(t, X, np.repeat(vel[None, :], len(t), axis=0))
    r = I.solve_candidate(s0, tr, u, I.Search(I.fibonacci_sphere(200), [5, 10, 20, 30, 40], 150.0, 100.0, 12, 1.0))
    assert r["feasible"] and r["miss_km"] < 1.0
    assert r["dv_ms"] <= 20.0 + 1e-6, r
