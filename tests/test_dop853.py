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
