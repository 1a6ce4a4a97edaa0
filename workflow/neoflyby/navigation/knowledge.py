"""What the on-board estimator knows, from covariances alone (study 02 sections 4.2, 5; no sampling).

Functions of a case's linear model (:class:`neoflyby.navigation.montecarlo.Model`): the estimator's covariance
at a grid index with or without the scheduled observations, the B-plane 3-sigma semi-major axis of a
covariance, and the fall of the relative estimation error at the first asteroid observation (02 section 5: the
relative navigation's knowledge of the flyby miss improves sharply at detection). Used by the navigation stage
(per-case facts of the Monte Carlo table) and its diagnostics.

Units: km, km/s (the model's state: spacecraft 0:6, asteroid 6:12, in the model's inertial axes); grid
indices of the model's time grid (seconds past the reference's departure, TDB).
"""

from __future__ import annotations

import numpy as np

from .montecarlo import cov_update


def bplane_sma3(C: np.ndarray, P: np.ndarray) -> float:
    """3-sigma semi-major axis (km) of the B-plane projection C P C^T (C: 2 x n, km per state unit)."""
    w = np.linalg.eigvalsh(0.5 * (C @ P @ C.T + (C @ P @ C.T).T))
    return 3.0 * float(np.sqrt(max(w[-1], 0.0)))


def covariance_at(model, k_to: int, observe: bool) -> np.ndarray:
    """Estimator covariance (12 x 12; spacecraft and asteroid, km, km/s) of a case's model at grid index
    ``k_to``, from the Monte Carlo's own a priori (initial errors, asteroid a priori, the nominal manoeuvres'
    execution errors), with every scheduled observation up to ``k_to`` processed (``observe``) or none; no TCM."""
    ref, p = model.ref, model.p
    sr, sv = p["initial_pos_3sigma_km"] / 3.0, p["initial_vel_3sigma_kms"] / 3.0
    P = np.zeros((12, 12))
    P[:3, :3] = np.eye(3) * sr**2 / 3.0
    P[3:6, 3:6] = np.eye(3) * sv**2 / 3.0
    phi_0f = ref.phi_ast[0]
    Pa0 = phi_0f @ model.P_ast_tf @ phi_0f.T
    P[6:, 6:] = 0.5 * (Pa0 + Pa0.T)
    P = P + model.q_man(ref.dv1[None, :])[0]
    k2 = int(np.argmin(np.abs(ref.times_s - ref.t2))) if ref.t2 is not None else None
    k_prev = 0
    for k in sorted({kk for kk in (k2, k_to) if kk is not None and kk <= k_to}):
        F = model.phi12(k, k_prev)
        P = F @ P @ F.T
        if observe:
            _, L, _ = model.block(k_prev, k, k)
            if L.shape[1]:
                P = cov_update(P[None], L)[0][0]
        if k == k2 and ref.dv2 is not None:
            P = P + model.q_man(ref.dv2[None, :])[0]
        k_prev = k
    return P


def detection_fall(model) -> tuple[float, float]:
    """The B-plane 3-sigma relative estimation error (km; the knowledge of the flyby miss, spacecraft and
    asteroid together, every observation processed, no TCM) at the grid point just before the first asteroid
    observation and at it; (NaN, NaN) when the schedule has no asteroid observation after the first grid point.
    Their ratio is the fall at detection (02 section 5)."""
    s = model.s
    first = s.obs_idx[s.kind == "asteroid"][:1]
    if not first.size or int(first[0]) <= 0:
        return np.nan, np.nan
    k1 = int(first[0])
    return (bplane_sma3(model.C[k1 - 1], covariance_at(model, k1 - 1, True)),
            bplane_sma3(model.C[k1], covariance_at(model, k1, True)))
