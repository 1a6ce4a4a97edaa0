"""Nominal trajectories and their STMs in the navigation model (02 sections 3-4, Eq. 7).

Navigation model: heliocentric ECLIPJ2000, Sun + the configured DE421
bodies (default: all planets, Earth and Moon separately), 1PN solar term -
02's Eq. 1. Reference trajectory of the spacecraft: the ephemeris-model
impulsive solution (departure state ``dep_*`` at ``departure_tdb_jd``,
impulses ``dv1_in_*`` at departure and ``dv2_in_*`` at ``t_dv2_days``),
re-propagated in the navigation model; because that model has more bodies
than the design model, the first impulse is re-targeted (3x3 Newton on dv1
with the STM) so the nominal still reaches the asteroid at the encounter
epoch (``retarget_dv_ms`` records the change). Asteroid reference: its
ingest ephemeris state at the encounter epoch propagated in the same model.

STMs are precomputed once on the union of every time the navigation and
guidance simulation needs (``times_s``), then used for all propagation
(Eq. 7): ``phi_sc[k] = Phi_sc(t_k, t0)``, ``phi_ast[k] = Phi_ast(t_k, tf)``;
transitions between two grid epochs come from :meth:`.montecarlo.Model.phi12`,
which caches the inverses once per case.

Units: km, km/s, s past J2000 TDB.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..dynamics.nbody import sample_orbit
from ..interpolation import hermite
from ..dynamics import nbody


@dataclass
class Reference:
    t0: float
    tf: float
    t2: float | None               # epoch of the second nominal manoeuvre (None: one impulse)
    dv1: np.ndarray                # km/s (after re-targeting)
    dv2: np.ndarray
    times_s: np.ndarray            # sorted epochs with precomputed states/STMs
    sc: np.ndarray                 # (n, 6) nominal spacecraft states (after dv1; after dv2 from t2 on)
    ast: np.ndarray                # (n, 6) nominal asteroid states
    phi_sc: np.ndarray             # (n, 6, 6) Phi_sc(t_k, t0)
    phi_ast: np.ndarray            # (n, 6, 6) Phi_ast(t_k, tf)
    retarget_dv_ms: float
    nominal_miss_km: float

    def tcm_budget_ms(self, budget_ms: float, dv_nominal_ms: float) -> float:
        """The dV left for the TCMs (m/s; study 02 section 4: the mission budget less the nominal flyby's dV
        and the re-targeting of the reference, :attr:`retarget_dv_ms`). The one definition of it: the
        navigation stage, the CLI and the diagnoses all call this."""
        return float(budget_ms) - float(dv_nominal_ms) - float(self.retarget_dv_ms)


def _fly(ctx, t0, s0, dv1, t2, dv2, times):
    """States and Phi(t, t0) at sorted ``times`` (all >= t0) with impulses dv1 at t0 and dv2 at t2."""
    s = np.array(s0, float)
    s[3:] += dv1
    if t2 is None or not (t0 < t2 < times[-1]):
        Y = sample_orbit(ctx, t0, s, times, stm=True)
        return Y[:, :6], Y[:, 6:].reshape(-1, 6, 6)
    a = times < t2
    ya = sample_orbit(ctx, t0, s, np.array([t2]), stm=True)[0]
    sb = ya[:6].copy()
    sb[3:] += dv2
    Phi_a = ya[6:].reshape(6, 6)
    out_s = np.empty((times.size, 6))
    out_p = np.empty((times.size, 6, 6))
    if a.any():
        Ya = sample_orbit(ctx, t0, s, times[a], stm=True)
        out_s[a], out_p[a] = Ya[:, :6], Ya[:, 6:].reshape(-1, 6, 6)
    if (~a).any():
        Yb = sample_orbit(ctx, t2, sb, times[~a], stm=True)
        out_s[~a] = Yb[:, :6]
        out_p[~a] = Yb[:, 6:].reshape(-1, 6, 6) @ Phi_a
    return out_s, out_p


def build(row, eph_block, times_s, bodies, gr: bool, retarget: bool = True) -> Reference:
    """Reference trajectories for one ephemeris-model impulsive row (see the module docstring)."""
    from .. import timescales as ts

    ctx = nbody.make_context(bodies=bodies, gr=gr)
    t0 = float(ts.jd_to_et(row["departure_tdb_jd"]))
    tf = t0 + float(row["tof_days"]) * 86400.0
    s0 = np.array([row[c] for c in ("dep_x_km", "dep_y_km", "dep_z_km", "dep_vx_kms", "dep_vy_kms", "dep_vz_kms")])
    dv1 = np.array([row[f"dv1_in_{c}_ms"] for c in "xyz"]) * 1e-3
    dv2 = np.array([row[f"dv2_in_{c}_ms"] for c in "xyz"]) * 1e-3
    t2 = t0 + float(row["t_dv2_days"]) * 86400.0 if row["n_impulses"] == 2 and np.linalg.norm(dv2) > 0 else None
    e = eph_block.sort_values("tdb_jd")
    tt = ts.jd_to_et(e["tdb_jd"].to_numpy())
    S = e[["x_km", "y_km", "z_km", "vx_kms", "vy_kms", "vz_kms"]].to_numpy()
    Pf, Vf = hermite(tt, np.ascontiguousarray(S[:, :3]), np.ascontiguousarray(S[:, 3:]), tf)
    ast_f = np.concatenate([Pf, Vf])
    dv1_design = dv1.copy()
    if retarget:
        for _ in range(8):
            sf, Pp = _fly(ctx, t0, s0, dv1, t2, dv2, np.array([tf]))
            F = sf[0, :3] - Pf
            if np.linalg.norm(F) < 1e-3:
                break
            dv1 = dv1 - np.linalg.solve(Pp[0][:3, 3:], F)
    times = np.unique(np.concatenate([np.asarray(times_s, float), [t0, tf]]))
    times = times[(times >= t0) & (times <= tf)]
    sc, phi_sc = _fly(ctx, t0, s0, dv1, t2, dv2, times)
    Ya = sample_orbit(ctx, tf, ast_f, times, stm=True)
    miss = float(np.linalg.norm(sc[-1, :3] - Ya[-1, :3]))
    return Reference(t0, tf, t2, dv1, dv2 if t2 is not None else np.zeros(3), times, sc, Ya[:, :6], phi_sc,
                     Ya[:, 6:].reshape(-1, 6, 6), float(np.linalg.norm(dv1 - dv1_design) * 1e3), miss)
