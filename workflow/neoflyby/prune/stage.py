"""Pruning of targets against the approximated unstable manifolds, and Earth MOIDs.

For each target encounter the asteroid's heliocentric states (the ingest
ephemerides, DE421-consistent) are expressed at every epoch in the
Sun-EMB pulsating synodic frame built from the DE421 Sun and EMB states at
that epoch (:func:`neoflyby.frames.inertial_to_synodic_many`). In the
time-independent CR3BP the manifold shape is fixed in that frame and the
departure epoch is free, so the distance between asteroid and manifold is
the minimum over asteroid epoch t and manifold time tau of
|A(t) - M(tau)|: the geometric distance between the two curves. The
departure epoch implied by a closest pair is t - tau.

Algorithm: a k-d tree of every manifold sample per (L-point, departure
point, dv) finds the nearest sample to every asteroid sample; around the
best pair both curves are re-sampled densely (asteroid by the ephemeris
Hermite interpolant, manifold by cubic Hermite in tau using its synodic
velocities) and the minimum of the dense local distance matrix is taken
(:func:`.closest.closest_pair`, compiled, the same arithmetic as numpy's).
Distances convert from non-dimensional units with the instantaneous
Sun-EMB distance at the asteroid epoch (pulsating frame).

Candidates are kept when the distance is <= ``threshold_au`` and the
implied departure epoch lies in the departure window.
"""

from __future__ import annotations

import logging

import numpy as np
import pandas as pd
from scipy.spatial import cKDTree

from .. import timescales as ts
from ..interpolation import hermite_many, HermiteEphemeris
from ..constants import AU_KM, GM_EMB, GM_KM3_S2, GM_SUN, STATE_COLS
from ..ephem.de421 import helio_ecl_state
from ..frames import inertial_to_synodic_many
from ..runlog import Progress
from .closest import closest_pair
from ..elements import cartesian_to_kepler
from ..moid import moid_many

log = logging.getLogger("neoflyby")


def to_synodic(t_tdb_jd: np.ndarray, states_km: np.ndarray):
    """Synodic non-dimensional states and Sun-EMB distance (km) at the given epochs."""
    ets = ts.jd_to_et(t_tdb_jd)
    emb = helio_ecl_state(3, ets)
    syn = inertial_to_synodic_many(states_km, emb, GM_SUN, GM_EMB)
    return syn, np.linalg.norm(emb[:, :3], axis=1)


class ManifoldSet:
    """All manifold curves, indexed by (lpoint, departure_index, dv_ms)."""

    def __init__(self, manifolds: pd.DataFrame, time_unit_days: float):
        self.curves = {}
        for key, g in manifolds.groupby(["lpoint", "departure_index", "dv_ms"], sort=True):
            g = g.sort_values("t_days")
            X = g[["x", "y", "z"]].to_numpy()
            V = g[["vx", "vy", "vz"]].to_numpy() / time_unit_days  # per day
            t = g["t_days"].to_numpy()
            self.curves[key] = (t, X, V, cKDTree(X))

    def nearest(self, key, A_pos, A_t_jd, eph: HermiteEphemeris):
        """Closest approach of the asteroid track to one manifold curve."""
        t, X, V, tree = self.curves[key]
        dist, j = tree.query(A_pos, k=1)
        i = int(np.argmin(dist))
        # dense local re-sampling around the best pair
        ia, ib = max(i - 1, 0), min(i + 1, A_t_jd.size - 1)
        ja, jb = max(j[i] - 1, 0), min(j[i] + 1, t.size - 1)
        tq = np.linspace(A_t_jd[ia], A_t_jd[ib], 241)
        sq = eph(ts.jd_to_et(tq))
        syn, dkm = to_synodic(tq, sq)
        tau = np.linspace(t[ja], t[jb], 241)
        M = hermite_many(t, X, V, tau, derivative=False)
        a, b, d = closest_pair(syn, M)                    # reads the position columns of syn only
        return {"min_dist_au": float(d * dkm[a] / AU_KM), "closest_tdb_jd": float(tq[a]),
                "tau_days": float(tau[b]), "ast_syn": syn[a, :3], "man_syn": M[b]}


PAIR_COLS = ["designation", "ca_tdb_jd", "lpoint", "departure_index", "dv_ms", "min_dist_au", "closest_tdb_jd",
             "tau_days", "departure_tdb_jd", "ast_x", "ast_y", "ast_z", "man_x", "man_y", "man_z", "H", "diameter_m"]


def prune(targets: pd.DataFrame, ephemerides: pd.DataFrame, manifolds: pd.DataFrame, time_unit_days: float,
          threshold_au: float, window_tdb_jd: tuple[float, float]) -> pd.DataFrame:
    """Candidate (asteroid, L-point, departure point) rows; see the module docstring."""
    ms = ManifoldSet(manifolds, time_unit_days)
    rows = []
    eph_groups = dict(tuple(ephemerides.groupby(["designation", "ca_tdb_jd"], sort=False)))
    prog = Progress(log, len(targets), "targets pruned")
    for _, tg in targets.iterrows():
        key_t = (tg["designation"], tg["ca_tdb_jd"])
        if key_t not in eph_groups:
            raise KeyError(f"no ephemeris for target {key_t[0]} at TDB JD {key_t[1]}")
        e = eph_groups[key_t].sort_values("tdb_jd")
        tj = e["tdb_jd"].to_numpy()
        S = e[STATE_COLS].to_numpy()
        eph = HermiteEphemeris(ts.jd_to_et(tj), S)
        syn, _ = to_synodic(tj, S)
        for key in ms.curves:
            r = ms.nearest(key, syn[:, :3], tj, eph)
            dep = r["closest_tdb_jd"] - r["tau_days"]
            rows.append({
                "designation": tg["designation"], "ca_tdb_jd": tg["ca_tdb_jd"], "lpoint": key[0],
                "departure_index": int(key[1]), "dv_ms": float(key[2]), "min_dist_au": r["min_dist_au"],
                "closest_tdb_jd": r["closest_tdb_jd"], "tau_days": r["tau_days"], "departure_tdb_jd": dep,
                "ast_x": r["ast_syn"][0], "ast_y": r["ast_syn"][1], "ast_z": r["ast_syn"][2],
                "man_x": r["man_syn"][0], "man_y": r["man_syn"][1], "man_z": r["man_syn"][2],
                "H": tg["H"], "diameter_m": tg["diameter_m"],
            })
        prog.update()
    if not rows:                # no target encounter (or no manifold): empty tables with every column
        empty = pd.DataFrame(columns=PAIR_COLS)
        return empty.copy(), empty
    allpairs = pd.DataFrame(rows)
    # one row per (asteroid encounter, L-point, departure point): the closest over the dv family
    best = allpairs.sort_values("min_dist_au").drop_duplicates(["designation", "ca_tdb_jd", "lpoint", "departure_index"])
    keep = (best["min_dist_au"] <= threshold_au) & (best["departure_tdb_jd"] >= window_tdb_jd[0]) & \
           (best["departure_tdb_jd"] <= window_tdb_jd[1])
    cand = best[keep].sort_values(["lpoint", "ca_tdb_jd", "designation", "departure_index"]).reset_index(drop=True)
    return cand, allpairs


def earth_moid(catalog_rows: pd.DataFrame, n_grid: int = 96, code: int = 399) -> tuple[np.ndarray, np.ndarray]:
    """Earth MOID (au) of catalogue orbits: against the geocentre's heliocentric osculating orbit.

    The Earth's orbit is the DE421 geocentre (NAIF 399) osculating ellipse
    (mu = GM_Sun + GM_Earth) at each orbit's own epoch (TDB JD), heliocentric
    ECLIPJ2000 - the convention of JPL's SBDB ``moid``. Against the recorded
    SBDB answers under ``shared/data/fixtures/sbdb_api`` it agrees to 2e-6 au,
    where the Earth-Moon barycentre's orbit (``code=3``, mu = GM_Sun + GM_EMB)
    differs by up to 4.6e-4 au (``tests/test_moid.py``). Returns (MOID au,
    flag) as :func:`neoflyby.moid.moid_many`.
    """
    if not len(catalog_rows):               # no target (no Earth approach in the window): nothing to measure
        return np.zeros(0), np.zeros(0, dtype=np.int64)
    ets = ts.jd_to_et(catalog_rows["epoch_tdb_jd"].to_numpy())
    earth = helio_ecl_state(code, ets)
    k = cartesian_to_kepler(earth, GM_SUN + GM_KM3_S2[code])
    el_e = np.column_stack([k["a_km"] / AU_KM, k["e"], np.radians(k["i_deg"]), np.radians(k["node_deg"]),
                            np.radians(k["peri_deg"])])
    el_a = np.column_stack([catalog_rows["a_au"], catalog_rows["e"], np.radians(catalog_rows["i_deg"]),
                            np.radians(catalog_rows["node_deg"]), np.radians(catalog_rows["peri_deg"])])
    return moid_many(np.ascontiguousarray(el_a, dtype=float), np.ascontiguousarray(el_e, dtype=float), n_grid)


def with_earth_moids(tables, targets: pd.DataFrame, catalog: pd.DataFrame, n_grid: int) -> np.ndarray:
    """Add ``moid_earth_au`` and ``moid_flag`` (:func:`earth_moid` of each target's catalogue orbit) to each
    table of ``tables`` (in place, by designation); returns the flags of the targets' orbits."""
    uniq = catalog[catalog["designation"].isin(targets["designation"].unique())].reset_index(drop=True)
    moid, flag = earth_moid(uniq, n_grid)
    mo, fl = dict(zip(uniq["designation"], moid)), dict(zip(uniq["designation"], flag))
    for df in tables:
        df["moid_earth_au"] = df["designation"].map(mo)
        df["moid_flag"] = df["designation"].map(fl).astype("int64")
    return flag
