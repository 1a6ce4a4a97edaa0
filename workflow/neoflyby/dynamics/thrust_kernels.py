"""Thrust-augmented dynamics (01 Eqs. 7-8): constant thrust vector, mass flow, augmented STM.

Augmented state x_A = [r (3), v (3), m, Tx, Ty, Tz] (10 components);
r' = v, v' = a_cruise(r, v) + c_acc T / m, m' = -c_mdot |T|, T' = Tdot, where
Tdot is a constant thrust rate (N per model time unit) read from the
parameter vector when present (zero otherwise): piecewise-linear thrust
profiles - the interpolated controls of a collocation solution - are then
propagated exactly, one linear piece per call. The STM columns with
respect to T are a uniform shift of the thrust over the piece.
With the STM the state carries a 10x10 matrix (row-major) after x_A, and
Phi' = A Phi with the Jacobian

    A = [[0, I, 0, 0], [da/dr, da/dv, -c_acc T/m^2, c_acc I/m],
         [0, 0, 0, -c_mdot T^T/|T|], [0, 0, 0, 0]].

Units through two scale factors in the parameter vector: thrust in N and
mass in kg everywhere; c_acc converts N/kg to the model's acceleration unit
and c_mdot = (model time unit in s) / (Isp g0) gives kg per model time per N.
CR3BP params: [mu, c_acc, c_mdot(, Tdot_x, Tdot_y, Tdot_z)];
n-body params: [mu_c, gr, gm_sun, c_acc, c_mdot(, Tdot_x, Tdot_y, Tdot_z)].
"""

from __future__ import annotations

import numpy as np
from numba import njit

from . import cr3bp_kernels as ck
from . import nbody_kernels as nk

N_AUG = 10


@njit(cache=True)
def _thrust_terms(y, out, c_acc, c_mdot, params, i_rate):
    m = y[6]
    Tn = np.sqrt(y[7] ** 2 + y[8] ** 2 + y[9] ** 2)
    for i in range(3):
        out[3 + i] += c_acc * y[7 + i] / m
    out[6] = -c_mdot * Tn
    has_rate = params.size >= i_rate + 3
    for i in range(3):
        out[7 + i] = params[i_rate + i] if has_rate else 0.0
    return m, Tn


@njit(cache=True)
def _stm_terms(y, out, J6, m, Tn, c_acc, c_mdot):
    """Phi' = A Phi for the 10x10 block; J6 is the 3x6 cruise acceleration Jacobian.

    A's structural zeros are left out of the products: each entry of A Phi is the sum over k = 0..9 of
    A[r, k] Phi[k, c] in that order with the zero terms dropped, which is bit for bit the dense product
    (a sum that starts at +0.0 is not changed by adding 0 * Phi while Phi is finite); the dense form is
    the test's reference (tests/test_thrust.py). Rows: 0-2 velocity, 3-5 acceleration (J6, then the
    mass and thrust columns), 6 mass flow (thrust columns, when thrusting), 7-9 thrust (zero).
    """
    for c in range(10):
        for i in range(3):
            out[10 + i * 10 + c] = 0.0 + y[10 + (3 + i) * 10 + c]
        for i in range(3):
            acc = 0.0
            for k in range(6):
                acc += J6[i, k] * y[10 + k * 10 + c]
            acc += (-c_acc * y[7 + i] / (m * m)) * y[10 + 60 + c]
            acc += (c_acc / m) * y[10 + (7 + i) * 10 + c]
            out[10 + (3 + i) * 10 + c] = acc
        acc = 0.0
        if Tn > 0.0:
            for i in range(3):
                acc += (-c_mdot * y[7 + i] / Tn) * y[10 + (7 + i) * 10 + c]
        out[10 + 60 + c] = acc
        for i in range(3):
            out[10 + (7 + i) * 10 + c] = 0.0


@njit(cache=True)
def rhs_cr3bp(t, y, out, params, want_stm):
    mu = params[0]
    c_acc = params[1]
    c_mdot = params[2]
    ck.rhs(t, y, out, params)  # fills out[0:6] from y[0:6]
    m, Tn = _thrust_terms(y, out, c_acc, c_mdot, params, 3)
    if want_stm:
        U = ck.jacobian(mu, y[0], y[1], y[2])
        J6 = np.zeros((3, 6))
        for i in range(3):
            for k in range(3):
                J6[i, k] = U[i, k]
        J6[0, 4] = 2.0
        J6[1, 3] = -2.0
        _stm_terms(y, out, J6, m, Tn, c_acc, c_mdot)


@njit(cache=True)
def rhs_nbody(t, y, out, ctx, want_stm):
    params = ctx[6]
    c_acc = params[3]
    c_mdot = params[4]
    J6 = nk.state_derivative(ctx, t, y, out, want_stm)
    m, Tn = _thrust_terms(y, out, c_acc, c_mdot, params, 5)
    if want_stm:
        _stm_terms(y, out, J6, m, Tn, c_acc, c_mdot)
