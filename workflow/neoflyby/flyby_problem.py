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
need from it, each built in the solver's own module so that this one
imports no stage: ``impulsive.search.Setup.from_problem`` (the STM
corrector's set-up), ``refine.low_thrust.Problem.from_problem`` (the
low-thrust problem) and :meth:`thrust_context` (the thrusting right-hand
side's context).

Flying a design is written here once (issue 35): :meth:`FlybyProblem.fly`
samples the trajectory of a stored row (or of any :class:`ImpulsiveDesign`)
and :meth:`FlybyProblem.final_state` flies it leg by leg to the encounter,
both with the as-flown rule of the second impulse
(:meth:`ImpulsiveDesign.second_flown`, the rule of
:func:`second_impulse_flown` on an encounter epoch). The
report's figures, the browse pages, the navigation reference and the
impulsive stage's re-propagated miss all call them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from . import timescales as ts
from .constants import DAY_S, GM_EMB, GM_SUN, STATE_COLS
from .dynamics.cr3bp import ND, units
from .dynamics import cr3bp, models, nbody, thrust
from .ephem.de421 import helio_ecl_state
from .frames import inertial_to_synodic_many, synodic_basis, synodic_to_inertial
from .interpolation import hermite

CR3BP, EPHEMERIS = "cr3bp", "ephemeris"


def _no_track():
    return np.empty(0), np.empty((0, 3)), np.empty((0, 3))


def synodic_track(eph: pd.DataFrame | None):
    """(t_jd, X nd, V nd/day) of an asteroid ephemeris block in the DE421 pulsating synodic frame (empty arrays
    for ``eph`` None: a problem that flies a design but has no target)."""
    if eph is None:
        return _no_track()
    e = eph.sort_values("tdb_jd")
    t = e["tdb_jd"].to_numpy()
    S = e[STATE_COLS].to_numpy()
    emb = helio_ecl_state(3, ts.jd_to_et(t))
    syn = inertial_to_synodic_many(S, emb, GM_SUN, GM_EMB)
    r = np.linalg.norm(emb[:, :3], axis=1)
    omega = np.linalg.norm(np.cross(emb[:, :3], emb[:, 3:]), axis=1) / r**2
    return t, np.ascontiguousarray(syn[:, :3]), np.ascontiguousarray(syn[:, 3:] * (omega * DAY_S)[:, None])


def inertial_track(eph: pd.DataFrame | None):
    """(t s past J2000 TDB, X km, V km/s) of an asteroid ephemeris block, heliocentric ECLIPJ2000 (empty arrays
    for ``eph`` None)."""
    if eph is None:
        return _no_track()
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
        to ECLIPJ2000 at that epoch; ``dv1_dir_syn`` (synodic axes) to the departure's unstable direction. With
        ``s0`` given, ``dep`` may be None: the problem then flies stored designs but has no start direction
        for a search (``v_unstable`` NaN)."""
        t, X, V = inertial_track(eph)
        if dep is None and s0 is None:
            raise ValueError("FlybyProblem.ephemeris: neither a departure point nor a departure state")
        s0 = departure_inertial(dep, t_dep_tdb_jd) if s0 is None else np.asarray(s0, dtype=float)
        if dv1_dir_syn is None and dep is None:
            v_unstable = np.full(3, np.nan)
        else:
            vdir_syn = _unstable_velocity_dir(dep) if dv1_dir_syn is None else np.asarray(dv1_dir_syn, dtype=float)
            v_unstable = synodic_vector_to_inertial(vdir_syn, t_dep_tdb_jd)
        return cls(EPHEMERIS, models.NBODY, nbody.make_context(bodies=bodies, gr=gr), float(ts.jd_to_et(t_dep_tdb_jd)),
                   s0, t, X, V, 1.0, 1.0, 1.0, 1.0, v_unstable, False,
                   t_dep_tdb_jd=float(t_dep_tdb_jd), bodies=tuple(bodies), gr=bool(gr))

    @classmethod
    def from_row(cls, row, model: str, dep: pd.Series, eph: pd.DataFrame, mu: float, length_unit_km: float,
                 bodies=(), gr: bool = False) -> "FlybyProblem":
        """The problem of a stored impulsive row (its departure point; in the ephemeris model its stored
        departure epoch and inertial state ``dep_*``, ``dep`` then optional), with the row as the reference
        solution. ``mu`` and ``length_unit_km`` serve the CR3BP only."""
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
        if not self.ast_t.size:
            raise ValueError("FlybyProblem.target: the problem was built without an asteroid ephemeris block")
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

    # --- flying a design: the one place a stored row becomes a trajectory ------------------------------------
    def impulses(self, dv1=None) -> "ImpulsiveDesign":
        """The stored row's impulses as flown (model units; :meth:`reference`'s bound check on t_dv2), with
        ``dv1`` (model velocity, propagation-frame axes) in place of the row's first impulse if given (e.g.
        re-targeted)."""
        ref = self.reference()
        two = bool(self.row["n_impulses"] == 2 and np.linalg.norm(ref["dv2"]) > 0)
        return ImpulsiveDesign(ref["dv1"] if dv1 is None else np.asarray(dv1, dtype=float), ref["t2"] if two else None,
                        ref["dv2"] if two else np.zeros(3), ref["tf"])

    def fly(self, times, imp: "ImpulsiveDesign | None" = None, stm: bool = False):
        """States at the sorted model ``times`` (all >= t0) of the design ``imp`` (default: the stored row's,
        :meth:`impulses`) flown from the departure state: dv1 at t0, dv2 at ``imp.t2`` for the samples from
        ``t2`` on when the as-flown rule executes it (:meth:`ImpulsiveDesign.second_flown`). Returns (n, 6), or ((n, 6), (n, 6, 6) Phi(t, t0)) with ``stm``. Model units: CR3BP
        non-dimensional synodic; ephemeris model km, km/s, s past J2000 TDB. The propagation: the CR3BP
        wrappers (:func:`neoflyby.dynamics.cr3bp.sample`) or the n-body sampler
        (:func:`neoflyby.dynamics.nbody.sample_orbit`) on the problem's own context."""
        imp = self.impulses() if imp is None else imp
        times = np.asarray(times, dtype=float)
        s = np.array(self.s0, dtype=float)
        s[3:] += imp.dv1
        t2 = imp.t2
        if not imp.second_flown(self.t0) or not t2 < times[-1]:    # no dv2, or none before the last sample
            return _split(self._sample(self.t0, s, times, stm), stm)
        before = times < t2
        ya = self._sample(self.t0, s, np.array([t2]), stm)[0]
        sb = ya[:6].copy()
        sb[3:] += imp.dv2
        out_s = np.empty((times.size, 6))
        out_p = np.empty((times.size, 6, 6)) if stm else None
        if before.any():
            ya_ = self._sample(self.t0, s, times[before], stm)
            out_s[before] = ya_[:, :6]
            if stm:
                out_p[before] = ya_[:, 6:].reshape(-1, 6, 6)
        if (~before).any():
            yb = self._sample(t2, sb, times[~before], stm)
            out_s[~before] = yb[:, :6]
            if stm:
                out_p[~before] = yb[:, 6:].reshape(-1, 6, 6) @ ya[6:].reshape(6, 6)
        return (out_s, out_p) if stm else out_s

    def path(self, n: int = 200) -> np.ndarray:
        """(n+1 or n+2, 6) states of the stored design from departure to the encounter, evenly spaced in time with
        the epoch of the second impulse added (for figures)."""
        imp = self.impulses()
        times = np.linspace(self.t0, imp.tf, n + 1)
        if imp.t2 is not None:
            times = np.unique(np.append(times, imp.t2))
        return self.fly(times, imp)

    def final_state(self, imp: "ImpulsiveDesign | None" = None) -> np.ndarray:
        """The spacecraft state at the encounter ``imp.tf`` (model units) of the design ``imp`` (default: the
        stored row's), flown leg by leg with the propagation wrappers (:func:`neoflyby.dynamics.cr3bp.propagate`,
        :func:`neoflyby.dynamics.nbody.propagate_state`), not the corrector's own flight: the impulsive
        stage's re-propagated miss (01 section 4.1) is measured on it."""
        return _fly_legs(self._leg, self.t0, self.s0, self.impulses() if imp is None else imp)

    def _sample(self, t_start: float, s, times, stm: bool) -> np.ndarray:
        if self.is_cr3bp:
            return cr3bp.sample(s, np.asarray(times) - t_start, self.mu, stm=stm)
        return nbody.sample_orbit(self.ctx, t_start, s, times, stm=stm)

    def _leg(self, t_start: float, s, t_end: float) -> np.ndarray:
        if self.is_cr3bp:
            return cr3bp.propagate(s, t_end - t_start, self.mu)
        return nbody.propagate_state(self.ctx, t_start, s, t_end)

    # --- what each solver needs (the solvers' own set-ups are built in their modules: impulsive.search.Setup
    # .from_problem, refine.low_thrust.Problem.from_problem, so that this module imports no stage) -------------
    def thrust_context(self, isp_s: float) -> tuple:
        """Context of the thrusting right-hand side (:mod:`neoflyby.dynamics.thrust`) at Isp ``isp_s`` (s)."""
        if self.is_cr3bp:
            return thrust.cr3bp_ctx(self.mu, self.L, self.T_s, isp_s)
        return thrust.nbody_ctx(list(self.bodies), self.gr, isp_s)


@dataclass(frozen=True)
class DesignModel:
    """The dynamical model a stored design is flown in, with its constants: ``name`` "cr3bp" | "ephemeris", the
    CR3BP mass parameter ``mu`` and length unit ``length_unit_km`` (km), the ephemeris model's ``bodies``
    (names, Earth and Moon separate) and its 1PN switch ``gr``. Built once per rule (:meth:`of`); the
    refinement stages take it instead of the five values."""

    name: str
    mu: float
    length_unit_km: float
    bodies: tuple = ()
    gr: bool = False

    @classmethod
    def of(cls, name: str, mu: float, length_unit_km: float, ephemeris_model: dict) -> "DesignModel":
        """From the model name, the ``cr3bp`` constants and the ``ephemeris_model`` section."""
        return cls(name, mu, length_unit_km, tuple(ephemeris_model["bodies"]), bool(ephemeris_model["gr"]))

    def problem(self, row, dep: pd.Series | None, eph: pd.DataFrame | None) -> "FlybyProblem":
        """The :class:`FlybyProblem` of the stored row ``row`` (:meth:`FlybyProblem.from_row`)."""
        return FlybyProblem.from_row(row, self.name, dep, eph, self.mu, self.length_unit_km, self.bodies, self.gr)


@dataclass(frozen=True)
class ImpulsiveDesign:
    """An impulsive design in a problem's model units: ``dv1`` at the departure, ``dv2`` at ``t2`` (model time),
    the encounter at ``tf`` (model time); one impulse: ``t2`` None (:meth:`FlybyProblem.impulses`) or ``dv2``
    zero (a search's one-impulse solution). Velocities in the propagation frame's axes (CR3BP synodic, ephemeris
    model ECLIPJ2000)."""

    dv1: np.ndarray
    t2: float | None
    dv2: np.ndarray
    tf: float

    def second_flown(self, t0: float) -> bool:
        """Whether dv2 is executed before the encounter (:func:`second_impulse_flown`; ``t0`` the departure,
        model time)."""
        return self.t2 is not None and bool(np.linalg.norm(self.dv2) > 0 and t0 < self.t2 < self.tf)


def second_impulse_flown(t0: float, t2: float, tof: float, mag2_ms: float) -> bool:
    """The as-flown rule of the second impulse (01 section 4.1, Eq. 3-4): an impulse of ``mag2_ms`` (any
    velocity unit) at ``t2`` is executed before the encounter at ``t0 + tof`` (``t0``, ``t2``, ``tof`` in one
    time unit: CR3BP model time, or ephemeris seconds TDB) when mag2 > 0 and t0 < t2 < t0 + tof. The corrector's
    flight, the re-propagations and :meth:`FlybyProblem.fly` apply dv2 in that interval only."""
    return bool(mag2_ms > 0 and t0 < t2 < t0 + tof)


def _fly_legs(leg, t0: float, s0, imp: ImpulsiveDesign) -> np.ndarray:
    """The state at ``imp.tf`` flown from ``s0`` at ``t0`` leg by leg (``leg(t_start, state, t_end)``), dv2
    applied by the as-flown rule."""
    s = np.array(s0, dtype=float)
    s[3:] += imp.dv1
    if imp.second_flown(t0):
        s = leg(t0, s, imp.t2)
        s[3:] += imp.dv2
        return leg(imp.t2, s, imp.tf)
    return leg(t0, s, imp.tf)


def reprop_miss_cr3bp(s0, dv1_nd, t2_nd, dv2_nd, tof_nd, mu: float, P):
    """(state at the encounter, miss) of an impulsive CR3BP solution re-propagated with the plain wrappers (not
    the corrector's flight): departure state ``s0`` at model time 0, impulses in model velocity, ``t2_nd`` and
    ``tof_nd`` model time, ``P`` the asteroid position (nd); the miss in nd length units."""
    sf = _fly_legs(lambda a, s, b: cr3bp.propagate(s, b - a, mu), 0.0, s0,
                   ImpulsiveDesign(np.asarray(dv1_nd, dtype=float), t2_nd, np.asarray(dv2_nd, dtype=float), tof_nd))
    return sf, float(np.linalg.norm(sf[:3] - P))


def reprop_miss_nbody(ctx, t0: float, s0, dv1, t2: float, dv2, tof: float, P):
    """(state at the encounter, miss km) of an ephemeris-model solution re-propagated with
    :func:`neoflyby.dynamics.nbody.propagate_state` on ``ctx``: departure ``t0`` (s past J2000 TDB), state km,
    km/s, impulses km/s (ECLIPJ2000), ``t2`` absolute and ``tof`` relative seconds, ``P`` km."""
    sf = _fly_legs(lambda a, s, b: nbody.propagate_state(ctx, a, s, b), t0, s0,
                   ImpulsiveDesign(np.asarray(dv1, dtype=float), t2, np.asarray(dv2, dtype=float), t0 + tof))
    return sf, float(np.linalg.norm(sf[:3] - P))


def _split(Y: np.ndarray, stm: bool):
    return (Y[:, :6], Y[:, 6:].reshape(-1, 6, 6)) if stm else Y
