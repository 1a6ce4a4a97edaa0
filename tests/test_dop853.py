"""The compiled integrator against analytic solutions.

Model: the CR3BP with mu = 0, i.e. Kepler motion about the origin seen in a
frame rotating at unit rate. A circular inertial orbit of radius r and rate
w = r^-1.5 appears as a circle traversed at rate (w - 1): an exact solution
with known x-z plane crossing times for the event locator.
"""
import numpy as np

from neoflyby.dynamics import dop853, models

CTX = models.make_ctx(params=[0.0])
ATOL = np.full(6, 1e-14)
R = 0.7
W = R**-1.5 - 1.0  # rate in the rotating frame


def exact(t):
    x, y = R * np.cos(W * t), R * np.sin(W * t)
    return np.stack([x, y, 0 * t, -R * W * np.sin(W * t), R * W * np.cos(W * t), 0 * t], axis=-1)


def _state0():
    # rotating-frame velocity of the circular orbit: v_rot = v_in - omega x r
    return np.array([R, 0.0, 0.0, 0.0, R * W, 0.0])


def test_circular_orbit_matches_analytic():
    y1, n, st = dop853.propagate(models.CR3BP, CTX, 0.0, _state0(), 20.0, 1e-12, ATOL, 1.0, 100000)
    assert st == 0 and n > 10
    assert np.abs(y1 - exact(20.0)).max() < 1e-9


def test_backward_grid_matches_analytic():
    grid = -np.linspace(0.0, 15.0, 31)
    Y, _, st = dop853.propagate_grid(models.CR3BP, CTX, 0.0, _state0(), grid, 1e-12, ATOL, 1.0, 100000)
    assert st == 0
    assert np.abs(Y - exact(grid)).max() < 1e-9


def test_events_locate_x_z_plane_crossings():
    te, ye, yf, tf, n, st = dop853.propagate_events(models.CR3BP, CTX, models.EV_Y_ZERO, 0.1, exact(0.1), 20.0,
                                                    1e-12, ATOL, 1.0, 100000, 0, 20, False, 1e-13)
    expected = np.pi / abs(W) * np.arange(1, 20)
    expected = expected[expected < 20.0]
    assert st == 0 and te.size == expected.size
    assert np.abs(te - expected).max() < 1e-9
    # direction filter: y first decreases through zero at pi/W, then increases at 2 pi/W, ...
    te2, *_ = dop853.propagate_events(models.CR3BP, CTX, models.EV_Y_ZERO, 0.1, exact(0.1), 20.0, 1e-12, ATOL,
                                      1.0, 100000, 1, 20, False, 1e-13)
    assert np.abs(te2 - expected[1::2]).max() < 1e-9


def test_wide_state_step_is_bit_identical_to_the_component_outer_step():
    """The stage-outer step that states of WIDE or more components take (variational equations) returns
    exactly the numbers of the component-outer step - state, derivative and error norm - for the CR3BP STM
    (42) and the thrust-augmented STM (110)."""
    from neoflyby.cr3bp.stage import units
    from neoflyby.dynamics import thrust

    rng = np.random.default_rng(8)
    mu, L = 3.0404234e-6, 149597870.7
    cases = [(models.CR3BP_STM, models.make_ctx(params=[mu]),
              np.concatenate([[1.0078, 0.0, -0.0023, 0.0, 0.0118, 0.0], np.eye(6).ravel()])),
             (models.CR3BP_THRUST_STM, thrust.cr3bp_ctx(mu, L, units(L)["T_s"], 2300.0),
              np.concatenate([[1.0078, 0.0, -0.0023, 0.0, 0.0118, 0.0, 4.0, 60e-6, -50e-6, 30e-6],
                              np.eye(10).ravel()]))]
    for model, ctx, y0 in cases:
        n = y0.size
        assert n >= dop853.WIDE
        for h in (1e-3, 0.05, 0.4):
            y = y0 + rng.normal(0, 1e-6, n) * (np.abs(y0) + 1e-3)
            f0 = np.empty(n)
            models.rhs(model, 0.0, y, f0, ctx)
            atol = np.full(n, 1e-12)
            outs = []
            for step in (dop853._dop_step_narrow, dop853._dop_step_wide):
                K, ynew, fnew, ytmp = np.empty((dop853.N_STAGES + 1, n)), np.empty(n), np.empty(n), np.empty(n)
                err = step(model, ctx, 0.0, y, f0, h, K, ynew, fnew, 1e-12, atol, ytmp, dop853._A, dop853._B,
                           dop853._C, dop853._E3, dop853._E5)
                outs.append((err, ynew.copy(), fnew.copy()))
            (e1, y1, g1), (e2, y2, g2) = outs
            assert e1 == e2 and e1 > 0.0
            assert np.array_equal(y1, y2) and np.array_equal(g1, g2)
