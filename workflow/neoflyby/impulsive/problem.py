"""Build corrector set-ups for a candidate in the CR3BP and in the ephemeris model.

CR3BP: synodic non-dimensional units (:func:`neoflyby.cr3bp.stage.units`);
the asteroid track is the ingest ephemeris converted to the DE421 pulsating
synodic frame, with velocities per day (synodic velocity x instantaneous
angular rate). Ephemeris model: heliocentric ECLIPJ2000 km, km/s, seconds
past J2000 TDB; the asteroid track is the ingest ephemeris itself.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from .. import timescales as ts
from ..constants import DAY_S, GM_EMB, GM_SUN, STATE_COLS
from ..cr3bp.stage import ND, units
from ..dynamics import models, nbody
from ..ephem.de421 import helio_ecl_state
from ..frames import inertial_to_synodic_many, synodic_basis, synodic_to_inertial
from .search import Setup



def synodic_track(eph: pd.DataFrame):
    """(t_jd, X nd, V nd/day) of an asteroid ephemeris block in the DE421 pulsating synodic frame."""
    e = eph.sort_values("tdb_jd")
    t = e["tdb_jd"].to_numpy()
    S = e[STATE_COLS].to_numpy()
    emb = helio_ecl_state(3, ts.jd_to_et(t))
    syn = inertial_to_synodic_many(S, emb, GM_SUN, GM_EMB)
    r = np.linalg.norm(emb[:, :3], axis=1)
    omega = np.linalg.norm(np.cross(emb[:, :3], emb[:, 3:]), axis=1) / r**2
    return t, np.ascontiguousarray(syn[:, :3]), np.ascontiguousarray(syn[:, 3:] * (omega * DAY_S)[:, None])


def cr3bp_setup(dep: pd.Series, eph: pd.DataFrame, mu: float, length_unit_km: float, dv_max_ms: float,
                tof_max_days: float, miss_tol_km: float = 0.1) -> Setup:
    u = units(length_unit_km)
    t, X, V = synodic_track(eph)
    s0 = dep[ND].to_numpy(dtype=float)
    vdir = dep[[f"unstable_dir_{c}" for c in ("vx", "vy", "vz")]].to_numpy(dtype=float)
    return Setup(model=models.CR3BP, ctx=models.make_ctx(params=[mu]), t0=0.0, s0=s0, v_unstable=vdir, ast_t=t,
                 ast_X=X, ast_V=V, free_epoch=True, time_scale=u["T_days"], t_dep_fixed=0.0,
                 tof_max=tof_max_days / u["T_days"], dv_unit=1e-3 / u["V_kms"], dv_max_ms=dv_max_ms, rtol=1e-12,
                 atol=np.full(42, 1e-14), tol=miss_tol_km / length_unit_km)


def departure_inertial(dep: pd.Series, t_dep_tdb_jd: float) -> np.ndarray:
    """Halo departure state mapped to heliocentric ECLIPJ2000 (km, km/s) at the departure epoch."""
    emb = helio_ecl_state(3, float(ts.jd_to_et(t_dep_tdb_jd)))
    return synodic_to_inertial(dep[ND].to_numpy(dtype=float), emb, GM_SUN, GM_EMB)


def synodic_vector_to_inertial(v_syn: np.ndarray, t_tdb_jd: float) -> np.ndarray:
    """Rotate a synodic-axes vector (e.g. an impulse) to ECLIPJ2000 axes at the epoch (same units)."""
    emb = helio_ecl_state(3, float(ts.jd_to_et(t_tdb_jd)))
    C, _, _, _, _ = synodic_basis(emb, GM_SUN, GM_EMB)
    return C.T @ np.asarray(v_syn, dtype=float)


def ephemeris_setup(dep: pd.Series, eph: pd.DataFrame, t_dep_tdb_jd: float, bodies, gr: bool, dv_max_ms: float,
                    tof_max_days: float, cr3bp_dv1_dir_syn=None, miss_tol_km: float = 0.1,
                    reselect_iters: int = 4) -> Setup:
    """Fixed-departure-epoch set-up (01 section 4.1): t_dep TDB JD, halo state mapped to ECLIPJ2000 at t_dep.

    ``reselect_iters``: corrector iterations that reset the TOF to the closest
    simultaneous approach (:func:`neoflyby.impulsive.corrector.correct`); 0 keeps
    the start at TOF = tof_max.
    """
    e = eph.sort_values("tdb_jd")
    t = ts.jd_to_et(e["tdb_jd"].to_numpy())
    S = e[STATE_COLS].to_numpy()
    s0 = departure_inertial(dep, t_dep_tdb_jd)
    vdir_syn = dep[[f"unstable_dir_{c}" for c in ("vx", "vy", "vz")]].to_numpy(dtype=float) \
        if cr3bp_dv1_dir_syn is None else np.asarray(cr3bp_dv1_dir_syn, dtype=float)
    vdir = synodic_vector_to_inertial(vdir_syn, t_dep_tdb_jd)
    atol = np.empty(42)
    atol[:3], atol[3:6], atol[6:] = 1e-6, 1e-12, 1e-12
    t0 = float(ts.jd_to_et(t_dep_tdb_jd))
    return Setup(model=models.NBODY, ctx=nbody.make_context(bodies=bodies, gr=gr), t0=t0, s0=s0, v_unstable=vdir,
                 ast_t=np.ascontiguousarray(t), ast_X=np.ascontiguousarray(S[:, :3]),
                 ast_V=np.ascontiguousarray(S[:, 3:]), free_epoch=False, time_scale=1.0, t_dep_fixed=t0,
                 tof_max=tof_max_days * DAY_S, dv_unit=1e-3, dv_max_ms=dv_max_ms, rtol=1e-12, atol=atol,
                 tol=miss_tol_km, reselect_iters=int(reselect_iters))
