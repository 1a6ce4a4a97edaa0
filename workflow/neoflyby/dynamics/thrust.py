"""Python wrappers of the thrust-augmented models (see :mod:`.thrust_kernels`).

Thrust arcs: constant thrust vector T (N, in the propagation frame's axes:
synodic for the CR3BP - fixed in inertial direction to 0.014 deg over a
20-minute arc, as the study notes - ECLIPJ2000 for the n-body model), mass
in kg, Isp in s, g0 = 9.80665 m/s^2.
"""

from __future__ import annotations

import numpy as np

from ..constants import GM_SUN
from . import dop853, models, nbody

G0 = 9.80665


def cr3bp_ctx(mu: float, length_unit_km: float, time_unit_s: float, isp_s: float):
    c_acc = 1e-3 / (length_unit_km / time_unit_s**2)
    c_mdot = time_unit_s / (isp_s * G0)
    return models.make_ctx(params=[mu, c_acc, c_mdot])


def nbody_ctx(bodies, gr: bool, isp_s: float):
    base = nbody.make_context(bodies=bodies, gr=gr)
    params = np.array([base[6][0], base[6][1], GM_SUN, 1e-3, 1.0 / (isp_s * G0)])
    return base[:6] + (params,)


ARC_RTOL = 1e-12


def arc(cr3bp: bool, ctx, t0, state6, mass_kg, thrust_n, t1, stm: bool = False):
    """Propagate one constant-thrust arc (``thrust_n`` N in the propagation frame's axes, model time t0 to t1,
    relative tolerance :data:`ARC_RTOL`). Returns (state6, mass) or, with ``stm``, (state6, mass, Phi 10x10)."""
    y = np.concatenate([np.asarray(state6, float), [mass_kg], np.asarray(thrust_n, float)])
    if stm:
        y = np.concatenate([y, np.eye(10).ravel()])
        mid = models.CR3BP_THRUST_STM if cr3bp else models.NBODY_THRUST_STM
    else:
        mid = models.CR3BP_THRUST if cr3bp else models.NBODY_THRUST
    atol = np.full(y.size, 1e-14 if cr3bp else 1e-9)
    if not cr3bp:
        atol[:3] = 1e-6
    y1, n, st = dop853.propagate(mid, ctx, float(t0), y, float(t1), ARC_RTOL, atol, abs(t1 - t0) + 1e-30,
                                 10_000_000)
    if st != 0:
        raise RuntimeError(f"thrust-arc propagation failed (status {st})")
    if stm:
        return y1[:6], y1[6], y1[10:].reshape(10, 10)
    return y1[:6], y1[6]


def with_rate(ctx, cr3bp: bool, rate_n_per_time):
    """The thrust context with a constant thrust rate (N per model time unit) appended to its parameters."""
    base = 3 if cr3bp else 5
    params = np.concatenate([ctx[6][:base], np.asarray(rate_n_per_time, dtype=np.float64)])
    return ctx[:6] + (params,)
