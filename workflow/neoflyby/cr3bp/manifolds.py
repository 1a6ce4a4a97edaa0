"""Departure points along a halo orbit and approximated unstable manifolds.

Non-dimensional synodic frame and units of :mod:`neoflyby.dynamics.cr3bp`;
``time_unit_s`` converts to seconds, ``length_unit_km`` to km.

Departure points (01 section 2): ``n`` points equally spaced in time over one
period, phase 0 being the halo's stored initial state (its x-z plane
crossing where the symmetric corrector worked). At each, the local unstable
direction is the monodromy eigenvector of the largest eigenvalue mapped
along the orbit, v(t_k) = Phi(t_k, 0) v(0), normalised to unit length.

Orientation (the branch that leaves away from Earth): for each point both
signs are tried; a 1e-6 (non-dimensional, about 150 km) displacement along
+v and -v is propagated for one period and the sign whose trajectory ends
farther from the EMB is kept. For L1 that is the Sun-ward branch, for L2
the anti-Sun-ward one.

Approximated unstable manifolds (01 section 3): at each departure point an
impulse of magnitude dv along the velocity components of the oriented
unstable direction (normalised), then 150 days of natural CR3BP motion.
An impulse changes velocity only, hence the velocity part of the 6-vector.
"""

from __future__ import annotations

import numpy as np

from ..dynamics import cr3bp


def unstable_eigenvector(monodromy: np.ndarray) -> tuple[float, np.ndarray]:
    ev, V = np.linalg.eig(monodromy)
    k = int(np.argmax(np.abs(ev)))
    v = np.real(V[:, k])
    return float(np.real(ev[k])), v / np.linalg.norm(v)


def departure_points(halo, n_points: int, away_check_periods: float = 1.0, eps: float = 1e-6):
    """States and oriented unstable directions at n points equally spaced in time.

    Returns dict of arrays: phase (n,), t_nd (n,), state (n, 6), unstable_dir (n, 6).
    """
    mu = halo.mu
    T = halo.period
    t = np.arange(n_points) * T / n_points
    Y = cr3bp.sample(halo.state0, t, mu, stm=True)
    _, v0 = unstable_eigenvector(halo.monodromy)
    emb = np.array([1 - mu, 0.0, 0.0])
    states, dirs = [], []
    for k in range(n_points):
        s = Y[k, :6]
        Phi = Y[k, 6:].reshape(6, 6)
        v = Phi @ v0
        v /= np.linalg.norm(v)
        ends = []
        for sign in (1.0, -1.0):
            end = cr3bp.propagate(s + sign * eps * v, away_check_periods * T, mu)
            ends.append(np.linalg.norm(end[:3] - emb))
        if ends[1] > ends[0]:
            v = -v
        states.append(s)
        dirs.append(v)
    return {"phase": t / T, "t_nd": t, "state": np.array(states), "unstable_dir": np.array(dirs)}


def manifold(state, unstable_dir, dv_nd: float, duration_nd: float, n_samples: int, mu: float):
    """Trajectory after an impulse dv_nd along the unstable direction's velocity part.

    Returns (t_nd (n,), states (n, 6)) starting right after the impulse.
    """
    d = np.asarray(unstable_dir[3:], dtype=float)
    nrm = np.linalg.norm(d)
    if nrm == 0:
        raise ValueError("unstable direction has no velocity component")
    s0 = np.array(state, dtype=float)
    s0[3:] += dv_nd * d / nrm
    t = np.linspace(0.0, duration_nd, n_samples)
    return t, cr3bp.sample(s0, t, mu)


def synodic_to_cr3bp_inertial(t_nd, states):
    """Rotate synodic states to the CR3BP inertial frame aligned with the synodic one at t = 0.

    Barycentric, non-dimensional; rotation angle = t (unit angular rate).
    """
    t = np.asarray(t_nd)
    c, s = np.cos(t), np.sin(t)
    x, y, z, vx, vy, vz = (states[:, k] for k in range(6))
    vxr, vyr = vx - y, vy + x  # add omega x r
    return np.stack([c * x - s * y, s * x + c * y, z, c * vxr - s * vyr, s * vxr + c * vyr, vz], axis=1)
