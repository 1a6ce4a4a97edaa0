"""Analytic Jacobians of the services' element sets against central differences, and the element maps
against the pipeline's independent Keplerian -> Cartesian conversion."""
import numpy as np
import pytest

from neoflyby import element_covariance as ec
from neoflyby import elements
from neoflyby.constants import AU_KM, GM_SUN


def _fd(kind, el, epoch, steps):
    J = np.empty((6, 6))
    for k in range(6):
        d = np.zeros(6)
        d[k] = steps[k]
        J[:, k] = (ec.to_cartesian(kind, el + d, epoch, GM_SUN)[0] - ec.to_cartesian(kind, el - d, epoch, GM_SUN)[0]) \
            / (2 * steps[k])
    return J


CASES = {
    # Apophis-like, Eros-like, a high-e high-i NEA
    "keplerian": [np.array([0.9224, 0.1912, 3.34, 203.9, 126.7, 312.8]),
                  np.array([1.458, 0.2227, 10.83, 304.3, 178.8, 67.96]),
                  np.array([1.9, 0.83, 64.0, 12.0, 300.0, 179.0])],
    "cometary": [np.array([0.1912, 0.7461, 2459300.25, 203.9, 126.7, 3.34]),
                 np.array([0.83, 0.323, 2460000.5, 12.0, 300.0, 64.0])],
    "equinoctial": [np.array([1.5881, -0.03776, 0.42835, 0.018137, 0.021743, 14.939]),
                    np.array([1.1, 0.3, -0.2, -0.25, 0.1, 250.0])],
    "cartesian": [np.array([0.9, -0.5, 0.01, 0.008, 0.015, 0.0004])],
}
STEPS = {"keplerian": [1e-7, 1e-7, 1e-5, 1e-5, 1e-5, 1e-5], "cometary": [1e-7, 1e-7, 1e-3, 1e-5, 1e-5, 1e-5],
         "equinoctial": [1e-7, 1e-7, 1e-7, 1e-7, 1e-7, 1e-5], "cartesian": [1e-7] * 3 + [1e-9] * 3}


@pytest.mark.parametrize("kind", list(CASES))
def test_analytic_jacobian_matches_central_differences(kind):
    for el in CASES[kind]:
        _, J = ec.to_cartesian(kind, el, 2459400.5, GM_SUN)
        Jn = _fd(kind, el, 2459400.5, STEPS[kind])
        scale = np.abs(Jn).max(axis=0)                 # per column: the size of that element's partials
        assert np.all(np.abs(J - Jn) <= 1e-6 * scale), (kind, el, np.max(np.abs(J - Jn) / scale))


def test_element_maps_agree_with_the_keplerian_conversion():
    """Cometary and equinoctial sets built from one Keplerian orbit give that orbit's state."""
    a, e, i, node, peri, M = 1.3, 0.35, 12.0, 80.0, 40.0, 100.0
    ref = elements.kepler_to_cartesian(a * AU_KM, e, i, node, peri, M, GM_SUN)[0]
    epoch = 2459000.5
    n_day = np.sqrt(GM_SUN / (a * AU_KM) ** 3) * 86400.0
    tp = epoch - np.radians(M) / n_day
    com = ec.to_cartesian("cometary", [e, a * (1 - e), tp, node, peri, i], epoch, GM_SUN)[0]
    vp, t = np.radians(node + peri), np.tan(np.radians(i) / 2)
    equ = ec.to_cartesian("equinoctial", [a, e * np.sin(vp), e * np.cos(vp), t * np.sin(np.radians(node)),
                                          t * np.cos(np.radians(node)), M + node + peri], epoch, GM_SUN)[0]
    assert np.allclose(com, ref, rtol=0, atol=1e-6 * np.abs(ref))
    assert np.allclose(equ, ref, rtol=0, atol=1e-6 * np.abs(ref))


def test_marginal_block_and_bad_covariances():
    el = CASES["keplerian"][0]
    C7 = np.diag([1e-16, 1e-14, 1e-12, 1e-10, 1e-10, 1e-10, 1e-6])
    C7[6, 0] = C7[0, 6] = 1e-12
    x, P = ec.covariance_to_cartesian("keplerian", el, C7, 0.0, GM_SUN)
    _, J = ec.to_cartesian("keplerian", el, 0.0, GM_SUN)
    assert np.allclose(P, J @ C7[:6, :6] @ J.T)
    with pytest.raises(ValueError, match="not symmetric"):
        bad = C7.copy()
        bad[0, 1] = 1e-15
        ec.covariance_to_cartesian("keplerian", el, bad, 0.0, GM_SUN)
    with pytest.raises(ValueError, match="positive semi-definite"):
        ec.covariance_to_cartesian("keplerian", el, -np.eye(6), 0.0, GM_SUN)
    with pytest.raises(ValueError, match="non-finite"):
        ec.covariance_to_cartesian("keplerian", el, np.full((6, 6), np.nan), 0.0, GM_SUN)
    with pytest.raises(ValueError, match="not an ellipse"):
        ec.to_cartesian("cometary", [1.2, 0.5, 2459000.5, 0, 0, 0], 2459000.5, GM_SUN)
    M = ec.upper_triangle_to_full(np.arange(1, 22), 6)
    assert M[0, 5] == 6 and M[5, 0] == 6 and M[1, 1] == 7 and M[5, 5] == 21
