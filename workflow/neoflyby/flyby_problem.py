"""One flyby problem - a departure point, an asteroid track and a dynamical model - built once per candidate.

The impulsive design (01 section 4.1), the duty-cycled refinements (4.2) and
the low-thrust designs (5) all solve the same problem: leave a halo
departure state, meet the asteroid at its encounter. :class:`FlybyProblem`
holds it in the model's own units, so the CR3BP / ephemeris-model fork is
written once, here:

* CR3BP (:meth:`FlybyProblem.cr3bp`): Sun-EMB synodic, non-dimensional
  (length ``L`` = 1 au, time ``T_s``; :func:`neoflyby.dynamics.cr3bp.units`);
  departure epoch free; the asteroid track is the ingest ephemeris in the
  DE421 pulsating synodic frame, track time TDB Julian date (days) with
  velocities per day (``time_scale`` = T in days).
* Ephemeris model (:meth:`FlybyProblem.ephemeris`): heliocentric ECLIPJ2000
  km, km/s, seconds past J2000 TDB; n-body with the configured bodies; the
  departure epoch fixed (``t_dep_tdb_jd``) and the departure state the CR3BP
  halo state mapped to inertial at that epoch (01 section 4.1); track time
  is the model time (``time_scale`` = 1).

A problem built from a stored impulsive row (:meth:`FlybyProblem.from_row`)
carries that row's solution as the reference (:meth:`reference`: impulses,
their epochs and the encounter in model units). The solvers get what they
need from it: :meth:`impulsive_setup` (the STM corrector's
:class:`~neoflyby.impulsive.search.Setup`), :meth:`low_thrust_problem` (the
low-thrust :class:`~neoflyby.refine.low_thrust.Problem`) and
:meth:`thrust_context` (the thrusting right-hand side's context).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from . import timescales as ts
from .constants import DAY_S, GM_EMB, GM_SUN, STATE_COLS
from .dynamics.cr3bp import ND, units
from .dynamics import models, nbody, thrust
from .ephem.de421 import helio_ecl_state
from .frames import inertial_to_synodic_many, synodic_basis, synodic_to_inertial
from .interpolation import hermite

CR3BP, EPHEMERIS = "cr3bp", "ephemeris"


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


def inertial_track(eph: pd.DataFrame):
    """(t s past J2000 TDB, X km, V km/s) of an asteroid ephemeris block, heliocentric ECLIPJ2000."""
    e = eph.sort_values("tdb_jd")
    S = e[STATE_COLS].to_numpy()
    return (np.ascontiguousarray(ts.jd_to_et(e["tdb_jd"].to_numpy())), np.ascontiguousarray(S[:, :3]),
            np.ascontiguousarray(S[:, 3:]))


def departure_inertial(dep: pd.Series, t_dep_tdb_jd: float) -> np.ndarray:
    """Halo departure state mapped to heliocentric ECLIPJ2000 (km, km/s) at the departure epoch."""
    emb = helio_ecl_state(3, float(ts.jd_to_et(t_dep_tdb_jd)))
    return synodic_to_inertial(dep[ND].to_numpy(dtype=float), emb, GM_SUN, GM_EMB)


def synodic_vector_to_inertial(v_syn: np.ndarray, t_tdb_jd: float) -> np.ndarray:
    """Rotate a synodic-axes vector (e.g. an impulse) to ECLIPJ2000 axes at the epoch (same units)."""
    emb = helio_ecl_state(3, float(ts.jd_to_et(t_tdb_jd)))
    C, _, _, _, _ = synodic_basis(emb, GM_SUN, GM_EMB)
    return C.T @ np.asarray(v_syn, dtype=float)


def _unstable_velocity_dir(dep: pd.Series) -> np.ndarray:
    return dep[[f"unstable_dir_{c}" for c in ("vx", "vy", "vz")]].to_numpy(dtype=float)


@dataclass
class FlybyProblem:
    """Departure state, asteroid track and dynamics of one flyby candidate, in the model's units."""

    model: str                  # "cr3bp" | "ephemeris"
    dynamics: int               # ballistic right-hand side id (models.CR3BP / models.NBODY)
    ctx: tuple                  # its context
    t0: float                   # departure, model time
    s0: np.ndarray              # departure state (6,), before any impulse
    ast_t: np.ndarray           # asteroid track time: CR3BP TDB JD (days); ephemeris s past J2000 TDB
    ast_X: np.ndarray           # (m, 3) track positions, model length units
    ast_V: np.ndarray           # (m, 3) track velocities per track-time unit
    time_scale: float           # track-time units per model time unit
    L: float                    # km per model length unit
    T_s: float                  # s per model time unit
    V_kms: float                # km/s per model velocity unit
    v_unstable: np.ndarray      # start direction of dv1 (model frame)
    free_epoch: bool            # CR3BP: the departure epoch is free
    t_dep_tdb_jd: float = np.nan
    mu: float = np.nan
    bodies: tuple = ()
    gr: bool = False
    row: dict | None = None     # the stored impulsive solution this problem was built from, if any

    # --- construction -----------------------------------------------------------------------------------------
    @classmethod
    def cr3bp(cls, dep: pd.Series, eph: pd.DataFrame, mu: float, length_unit_km: float) -> "FlybyProblem":
        u = units(length_unit_km)
        t, X, V = synodic_track(eph)
        return cls(CR3BP, models.CR3BP, models.make_ctx(params=[mu]), 0.0, dep[ND].to_numpy(dtype=float), t, X, V,
                   u["T_days"], length_unit_km, u["T_s"], u["V_kms"], _unstable_velocity_dir(dep), True, mu=mu)

    @classmethod
    def ephemeris(cls, dep: pd.Series, eph: pd.DataFrame, t_dep_tdb_jd: float, bodies, gr: bool,
                  dv1_dir_syn=None, s0: np.ndarray | None = None) -> "FlybyProblem":
        """Fixed departure epoch ``t_dep_tdb_jd`` (TDB JD); ``s0`` (km, km/s) defaults to the halo state mapped
        to ECLIPJ2000 at that epoch; ``dv1_dir_syn`` (synodic axes) to the departure's unstable direction."""
        t, X, V = inertial_track(eph)
        s0 = departure_inertial(dep, t_dep_tdb_jd) if s0 is None else np.asarray(s0, dtype=float)
        vdir_syn = _unstable_velocity_dir(dep) if dv1_dir_syn is None else np.asarray(dv1_dir_syn, dtype=float)
        return cls(EPHEMERIS, models.NBODY, nbody.make_context(bodies=bodies, gr=gr), float(ts.jd_to_et(t_dep_tdb_jd)),
                   s0, t, X, V, 1.0, 1.0, 1.0, 1.0, synodic_vector_to_inertial(vdir_syn, t_dep_tdb_jd), False,
                   t_dep_tdb_jd=float(t_dep_tdb_jd), bodies=tuple(bodies), gr=bool(gr))

    @classmethod
    def from_row(cls, row, model: str, dep: pd.Series, eph: pd.DataFrame, mu: float, length_unit_km: float,
                 bodies=(), gr: bool = False) -> "FlybyProblem":
        """The problem of a stored impulsive row (its departure point; in the ephemeris model its stored
        departure epoch and inertial state ``dep_*``), with the row as the reference solution."""
        if model == CR3BP:
            pr = cls.cr3bp(dep, eph, mu, length_unit_km)
        else:
            s0 = np.array([row[f"dep_{c}"] for c in STATE_COLS])
            pr = cls.ephemeris(dep, eph, float(row["departure_tdb_jd"]), bodies, gr, s0=s0)
        pr.row = dict(row)
        return pr

    # --- units and geometry -----------------------------------------------------------------------------------
    @property
    def is_cr3bp(self) -> bool:
        return self.model == CR3BP

    @property
    def dv_unit(self) -> float:
        """Model velocity units per m/s."""
        return 1e-3 / self.V_kms

    @property
    def day(self) -> float:
        """One day in model time units."""
        return 1.0 / self.time_scale if self.is_cr3bp else DAY_S

    def days(self, d: float) -> float:
        """``d`` days in model time units."""
        return d / self.time_scale if self.is_cr3bp else d * DAY_S

    @property
    def atol(self) -> np.ndarray:
        """Absolute tolerances of the state + STM (42) integration."""
        if self.is_cr3bp:
            return np.full(42, 1e-14)
        a = np.empty(42)
        a[:3], a[3:6], a[6:] = 1e-6, 1e-12, 1e-12
        return a

    def target(self, t_track: float):
        """Asteroid position and velocity (model units, velocity per model time) at track time ``t_track``."""
        P, V = hermite(self.ast_t, self.ast_X, self.ast_V, float(t_track))
        return P, V * self.time_scale

    def reference(self) -> dict:
        """The stored impulsive solution in model units: dv1, dv2 (model velocity, propagation-frame axes),
        t2 (model time of dv2; t0 for one impulse), tf (model time of the encounter), t_enc (track time)."""
        r = self.row
        if r is None:
            raise ValueError("FlybyProblem.reference: the problem was not built from a stored solution")
        ax = "syn" if self.is_cr3bp else "in"
        dv1 = np.array([r[f"dv1_{ax}_{c}_ms"] for c in "xyz"]) * self.dv_unit
        dv2 = np.array([r[f"dv2_{ax}_{c}_ms"] for c in "xyz"]) * self.dv_unit
        two = r["n_impulses"] == 2
        if two and not 0.0 < float(r["t_dv2_days"]) < float(r["tof_days"]):
            key = {k: r[k] for k in ("designation", "lpoint", "departure_index") if k in r}
            raise ValueError(f"impulsive row {key}: t_dv2_days {r['t_dv2_days']!r} is not inside (0, tof_days "
                             f"{r['tof_days']!r}); a second impulse must be flown between departure and "
                             "encounter (rows written before the impulsive stage's as_flown fix can carry one "
                             "after the encounter: rerun the impulsive design)")
        if self.is_cr3bp:
            t2 = self.days(r["t_dv2_days"]) if two else 0.0
            tf, t_enc = self.days(r["tof_days"]), float(r["encounter_tdb_jd"])
        else:
            t2 = self.t0 + r["t_dv2_days"] * DAY_S if two else self.t0
            tf = t_enc = self.t0 + r["tof_days"] * DAY_S
        return {"dv1": dv1, "dv2": dv2, "t2": t2, "tf": tf, "t_enc": t_enc}

    # --- what each solver needs -------------------------------------------------------------------------------
    def impulsive_setup(self, dv_max_ms: float, tof_max_days: float, miss_tol_km: float = 0.1,
                        reselect_iters: int = 4):
        """The STM corrector's set-up (:class:`neoflyby.impulsive.search.Setup`)."""
        from .impulsive.search import Setup

        kw = {} if self.is_cr3bp else {"reselect_iters": int(reselect_iters), "track_day": DAY_S}
        return Setup(model=self.dynamics, ctx=self.ctx, t0=self.t0, s0=self.s0, v_unstable=self.v_unstable,
                     ast_t=self.ast_t, ast_X=self.ast_X, ast_V=self.ast_V, free_epoch=self.free_epoch,
                     time_scale=self.time_scale, t_dep_fixed=0.0 if self.is_cr3bp else self.t0,
                     tof_max=self.days(tof_max_days), dv_unit=self.dv_unit, dv_max_ms=dv_max_ms, rtol=1e-12,
                     atol=self.atol, tol=miss_tol_km / self.L, **kw)

    def thrust_context(self, isp_s: float) -> tuple:
        """Context of the thrusting right-hand side (:mod:`neoflyby.dynamics.thrust`) at Isp ``isp_s`` (s)."""
        if self.is_cr3bp:
            return thrust.cr3bp_ctx(self.mu, self.L, self.T_s, isp_s)
        return thrust.nbody_ctx(list(self.bodies), self.gr, isp_s)

    def low_thrust_problem(self, isp_s: float, m0_kg: float, m_dry_kg: float, thrust_n: float, tof_max_days: float,
                           miss_tol_km: float, sweep_piece_days: float, stall_iters: int = 0):
        """The low-thrust problem (:class:`neoflyby.refine.low_thrust.Problem`) around the reference encounter;
        masses kg, thrust N, TOF limit days, miss tolerance km; ``stall_iters`` the corrector's stall limit
        (iterations, 0: none)."""
        from .refine.low_thrust import Problem

        return Problem(self.is_cr3bp, self.thrust_context(isp_s), self.t0, self.s0, m0_kg, m_dry_kg, thrust_n,
                       self.days(tof_max_days), self.ast_t, self.ast_X, self.ast_V, self.reference()["t_enc"],
                       self.time_scale, self.day, miss_tol_km / self.L, sweep_piece_days=sweep_piece_days,
                       stall_iters=stall_iters)
