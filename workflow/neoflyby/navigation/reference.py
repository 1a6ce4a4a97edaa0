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

from dataclasses import dataclass, replace

import numpy as np

from ..dynamics.nbody import sample_orbit
from ..flyby_problem import EPHEMERIS, FlybyProblem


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


def build(row, eph_block, times_s, bodies, gr: bool, retarget: bool = True) -> Reference:
    """Reference trajectories for one ephemeris-model impulsive row (see the module docstring)."""
    pr = FlybyProblem.from_row(row, EPHEMERIS, None, eph_block, np.nan, np.nan, bodies, gr)
    imp = pr.impulses()
    t0, tf, t2 = pr.t0, imp.tf, imp.t2
    Pf, Vf = pr.target(tf)
    ast_f = np.concatenate([Pf, Vf])
    dv1 = imp.dv1.copy()
    if retarget:
        for _ in range(8):
            sf, Pp = pr.fly(np.array([tf]), replace(imp, dv1=dv1), stm=True)
            F = sf[0, :3] - Pf
            if np.linalg.norm(F) < 1e-3:
                break
            dv1 = dv1 - np.linalg.solve(Pp[0][:3, 3:], F)
    times = np.unique(np.concatenate([np.asarray(times_s, float), [t0, tf]]))
    times = times[(times >= t0) & (times <= tf)]
    sc, phi_sc = pr.fly(times, replace(imp, dv1=dv1), stm=True)
    Ya = sample_orbit(pr.ctx, tf, ast_f, times, stm=True)
    miss = float(np.linalg.norm(sc[-1, :3] - Ya[-1, :3]))
    return Reference(t0, tf, t2, dv1, imp.dv2, times, sc, Ya[:, :6], phi_sc,
                     Ya[:, 6:].reshape(-1, 6, 6), float(np.linalg.norm(dv1 - imp.dv1) * 1e3), miss)
