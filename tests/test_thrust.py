"""Thrust-augmented dynamics: augmented STM vs finite differences, mass flow, rocket equation."""
import numpy as np

from neoflyby.cr3bp.stage import units
from neoflyby.dynamics import dop853, models, thrust
from neoflyby.ephem.de421 import helio_ecl_state

MU, L = 3.0404234e-6, 149597870.7
U = units(L)


def _fd_check(model, model_stm, ctx, t0, y0, t1, n, steps):
    y = dop853.propagate_fixed(model_stm, ctx, t0, np.concatenate([y0, np.eye(10).ravel()]), t1, n)
    Phi = y[10:].reshape(10, 10)
    F = np.empty((10, 10))
    for k in range(10):
        d = np.zeros(10)
        d[k] = steps[k]
        F[:, k] = (dop853.propagate_fixed(model, ctx, t0, y0 + d, t1, n)
                   - dop853.propagate_fixed(model, ctx, t0, y0 - d, t1, n)) / (2 * steps[k])
    err = [np.linalg.norm(Phi[:, k] - F[:, k]) / max(np.linalg.norm(F[:, k]), 1e-300) for k in range(10)]
    return max(err), Phi


def test_augmented_stm_cr3bp_matches_finite_differences():
    ctx = thrust.cr3bp_ctx(MU, L, U["T_s"], 2300.0)
    y0 = np.array([1.0078, 0.0, -0.0023, 0.0, 0.0118, 0.0, 4.0, 60e-6, -50e-6, 30e-6])
    err, Phi = _fd_check(models.CR3BP_THRUST, models.CR3BP_THRUST_STM, ctx, 0.0, y0, 0.8, 1500,
                         [1e-7] * 6 + [1e-5] + [1e-8] * 3)  # thrust step 1e-4 of |T|: truncation-free
    assert err < 1e-6
    assert np.abs(Phi[3:6, 7:10]).max() > 0  # thrust columns are really populated


def test_augmented_stm_nbody_matches_finite_differences():
    ctx = thrust.nbody_ctx(["emb", "mars", "jupiter", "saturn"], False, 70.0)
    t0 = 7.0e8
    s = helio_ecl_state(3, t0)
    s[:3] += np.array([1.2e6, 0.3e6, 0.2e6])
    y0 = np.concatenate([s, [4.0, 3e-3, -2e-3, 3e-3]])
    err, _ = _fd_check(models.NBODY_THRUST, models.NBODY_THRUST_STM, ctx, t0, y0, t0 + 4 * 86400.0, 400,
                       [10.0] * 3 + [1e-5] * 3 + [1e-3] + [1e-5] * 3)
    assert err < 1e-6


def test_mass_flow_and_rocket_equation_over_a_duty_cycle_arc():
    """5 mN for 20 min on 4 kg at Isp 70 s: the study's 1.5 m/s per arc, and the exact mass drop."""
    ctx = thrust.nbody_ctx(["emb", "mars", "jupiter", "saturn"], False, 70.0)
    t0 = 7.0e8
    s = helio_ecl_state(3, t0)
    s[:3] += np.array([1.5e6, 0.0, 0.0])
    T = np.array([5e-3, 0.0, 0.0])
    s1, m1 = thrust.arc(False, ctx, t0, s, 4.0, T, t0 + 1200.0)
    s0, m0 = thrust.arc(False, ctx, t0, s, 4.0, np.zeros(3), t0 + 1200.0)
    assert abs(m1 - (4.0 - 5e-3 * 1200.0 / (70.0 * thrust.G0))) < 1e-12
    assert m0 == 4.0
    dv_ms = np.linalg.norm(s1[3:] - s0[3:]) * 1e3
    rocket = 70.0 * thrust.G0 * np.log(4.0 / m1)
    assert abs(dv_ms - rocket) < 1e-4 and abs(dv_ms - 1.5) < 5e-3


def test_augmented_stm_product_equals_the_dense_product():
    """The sparse Phi' = A Phi of the kernels against A built entry by entry from 01 Eq. 8 and multiplied
    densely (sums over k = 0..9 in order): bit for bit, thrusting and coasting, and within 1e-13 of
    numpy's matrix product."""
    from neoflyby.dynamics import thrust_kernels as tk

    rng = np.random.default_rng(5)
    c_acc, c_mdot = 0.37, 1.9
    for T in (np.array([60e-6, -50e-6, 30e-6]), np.zeros(3)):
        y = np.concatenate([rng.normal(0, 1, 6), [3.7], T, rng.normal(0, 1, 100)])
        J6 = rng.normal(0, 1, (3, 6))
        m, Tn = y[6], float(np.sqrt(np.sum(T**2)))
        A = np.zeros((10, 10))
        for i in range(3):
            A[i, 3 + i] = 1.0
            A[3 + i, :6] = J6[i]
            A[3 + i, 6] = -c_acc * y[7 + i] / (m * m)
            A[3 + i, 7 + i] = c_acc / m
            if Tn > 0:
                A[6, 7 + i] = -c_mdot * y[7 + i] / Tn
        Phi = y[10:].reshape(10, 10)
        dense = np.zeros((10, 10))
        for r in range(10):
            for c in range(10):
                acc = 0.0
                for k in range(10):
                    acc += A[r, k] * Phi[k, c]
                dense[r, c] = acc
        out = np.zeros(110)
        tk._stm_terms(y, out, J6, m, Tn, c_acc, c_mdot)
        assert np.array_equal(out[10:].reshape(10, 10), dense)
        np.testing.assert_allclose(out[10:].reshape(10, 10), A @ Phi, rtol=1e-13, atol=1e-13)
