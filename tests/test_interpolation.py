"""The package's one cubic Hermite interpolant: exact on cubics, fourth order on smooth curves, and the
compiled single-epoch form equal to the vectorised one."""
import numpy as np

from neoflyby.interpolation import hermite, hermite_many


def _curve(t):
    """A cubic in each axis and its derivative."""
    X = np.stack([1 + 2 * t - t**2 + 0.5 * t**3, -3 * t**3 + t, np.full_like(t, 4.0)], axis=1)
    V = np.stack([2 - 2 * t + 1.5 * t**2, -9 * t**2 + 1, np.zeros_like(t)], axis=1)
    return X, V


def test_cubics_are_reproduced_exactly_with_their_derivative():
    t = np.array([0.0, 0.3, 1.1, 1.7, 3.0])
    X, V = _curve(t)
    tq = np.linspace(0, 3, 101)
    Xq, Vq = _curve(tq)
    p, v = hermite_many(t, X, V, tq)
    assert np.allclose(p, Xq, atol=1e-12) and np.allclose(v, Vq, atol=1e-11)
    for q, xq, vq in zip(tq, Xq, Vq):
        p1, v1 = hermite(t, X, V, float(q))
        assert np.allclose(p1, xq, atol=1e-12) and np.allclose(v1, vq, atol=1e-11)


def test_error_on_a_circle_falls_as_h_to_the_fourth():
    errs = []
    for m in (20, 40, 80):
        t = np.linspace(0, 2 * np.pi, m)
        X = np.stack([np.cos(t), np.sin(t), 0 * t], axis=1)
        V = np.stack([-np.sin(t), np.cos(t), 0 * t], axis=1)
        tq = np.linspace(0, 2 * np.pi, 997)
        p = hermite_many(t, X, V, tq, derivative=False)
        errs.append(np.abs(np.linalg.norm(p[:, :2], axis=1) - 1).max())
    rates = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(rates > 3.7), rates


def test_epochs_outside_the_span_extend_the_end_cubic():
    t = np.array([0.0, 1.0, 2.0])
    X, V = _curve(t)
    p, _ = hermite(t, X, V, 2.5)
    assert np.allclose(p, _curve(np.array([2.5]))[0][0])      # the last cubic, extrapolated
