"""The compiled integrator against analytic solutions."""
import numpy as np
from numba import njit

from neoflyby.dynamics import dop853


@njit(cache=True)
def oscillator(t, y, out, ctx):
    out[0] = y[1]
    out[1] = -ctx[0] * ctx[0] * y[0]


@njit(cache=True)
def first_component(t, y, ctx):
    return y[0]


ATOL = np.full(2, 1e-14)


def test_oscillator_matches_analytic():
    w = np.array([2.0])
    y1, n, st = dop853.propagate(oscillator, w, 0.0, np.array([1.0, 0.0]), 10.0, 1e-12, ATOL, 1.0, 100000)
    assert st == 0 and n > 10
    assert abs(y1[0] - np.cos(20.0)) < 1e-10
    assert abs(y1[1] + 2.0 * np.sin(20.0)) < 1e-10


def test_backward_and_grid_agree_with_analytic():
    w = np.array([1.0])
    grid = -np.linspace(0.0, 7.0, 15)
    Y, _, st = dop853.propagate_grid(oscillator, w, 0.0, np.array([1.0, 0.0]), grid, 1e-12, ATOL, 1.0, 100000)
    assert st == 0
    assert np.abs(Y[:, 0] - np.cos(grid)).max() < 1e-10
    assert np.abs(Y[:, 1] + np.sin(grid)).max() < 1e-10


def test_events_locate_zeros_of_cosine():
    w = np.array([1.0])
    te, ye, yf, tf, n, st = dop853.propagate_events(
        oscillator, w, first_component, 0.0, np.array([1.0, 0.0]), 12.0, 1e-12, ATOL, 1.0, 100000,
        0, 10, False, 1e-12)
    expected = np.pi / 2 + np.pi * np.arange(4)
    assert st == 0 and te.size == 4
    assert np.abs(te - expected).max() < 1e-9
    # direction filter: increasing crossings of cos are at 3pi/2, 7pi/2
    te, *_ = dop853.propagate_events(oscillator, w, first_component, 0.0, np.array([1.0, 0.0]), 12.0, 1e-12,
                                     ATOL, 1.0, 100000, 1, 10, False, 1e-12)
    assert np.abs(te - expected[1::2]).max() < 1e-9
