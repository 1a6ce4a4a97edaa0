"""Nodal encounters between asteroids and a spacecraft on a coplanar initial orbit (study 03 §3.1).

The spacecraft stays in the ecliptic, so it can only meet an inclined
asteroid where the asteroid crosses the ecliptic: at its ascending or
descending node. An *event* is one node passage of one asteroid in a time
window; a spacecraft on an initial orbit (IO) with mean anomaly ``M0`` at
date ``t0`` is *phased* with the event when, at the node-passage time, it
is within ``phasing_max_au`` of the node point (the study's 0.01 au).

Model: two-body Keplerian motion about the Sun (GM_SUN of DE421) from the
catalogue's osculating elements, for the asteroids and the spacecraft, as in
the study's screening; the arcs that survive are re-checked by numerical
propagation in :mod:`.search`. Frame heliocentric ecliptic J2000, km, km/s,
times in TDB Julian days.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import elements
from ..constants import AU_KM, DAY_S, GM_SUN


@dataclass
class Events:
    """Node passages, sorted by time. ``ast`` indexes the asteroid table the events came from."""

    ast: np.ndarray        # (n,) int asteroid row
    node: np.ndarray       # (n,) int 0 ascending, 1 descending
    t_jd: np.ndarray       # (n,) TDB JD of the node passage
    r_km: np.ndarray       # (n, 3) node point
    v_kms: np.ndarray      # (n, 3) asteroid velocity at the node


def node_passages(el: np.ndarray, epoch_jd: np.ndarray, t_lo_jd: float, t_hi_jd: float,
                  r_lo_au: float = 0.0, r_hi_au: float = np.inf) -> Events:
    """All node passages in [t_lo, t_hi] of asteroids with elements ``el``.

    el: (n, 6) a_au, e, i_deg, node_deg, peri_deg, M_deg at ``epoch_jd`` (TDB JD).
    Nodes whose heliocentric distance is outside [r_lo_au, r_hi_au] are left
    out (no IO of the grid can be phased with them).
    """
    a, e, inc, Om, w, M = (el[:, k] for k in range(6))
    n_rad_day = np.sqrt(GM_SUN / (a * AU_KM) ** 3) * DAY_S
    rows = []
    for node in (0, 1):
        f = np.mod(-np.deg2rad(w) + node * np.pi, 2 * np.pi)
        E = 2.0 * np.arctan(np.sqrt((1 - e) / (1 + e)) * np.tan(0.5 * f))
        Mf = E - e * np.sin(E)
        r = a * (1 - e * e) / (1 + e * np.cos(f))
        ok = (r >= r_lo_au) & (r <= r_hi_au)
        dM = np.mod(Mf - np.deg2rad(M), 2 * np.pi)
        t_first = epoch_jd + dM / n_rad_day
        period = 2 * np.pi / n_rad_day
        k_lo = np.ceil((t_lo_jd - t_first) / period)
        k_hi = np.floor((t_hi_jd - t_first) / period)
        for j in np.flatnonzero(ok):
            for k in np.arange(k_lo[j], k_hi[j] + 1):
                rows.append((j, node, t_first[j] + k * period[j], np.rad2deg(Mf[j])))
    if not rows:
        z = np.zeros((0, 3))
        return Events(np.zeros(0, int), np.zeros(0, int), np.zeros(0), z, z)
    R = np.array(rows)
    R = R[np.lexsort((R[:, 1], R[:, 0], R[:, 2]))]
    j = R[:, 0].astype(int)
    S = elements.kepler_to_cartesian(a[j] * AU_KM, e[j], inc[j], Om[j], w[j], R[:, 3], GM_SUN)
    # exact node point: z = 0 up to the Kepler solve's round-off
    S[:, 2] = 0.0
    return Events(j, R[:, 1].astype(int), R[:, 2], S[:, :3], S[:, 3:])


def io_states(a_au: float, e: float, argp_deg: float, M0_deg: np.ndarray, t0_jd: float, t_jd) -> np.ndarray:
    """States (len(M0), len(t), 6) on the IO (i = 0, node 0) with mean anomaly M0 at t0."""
    t = np.atleast_1d(np.asarray(t_jd, dtype=float))
    n_deg_day = np.rad2deg(np.sqrt(GM_SUN / (a_au * AU_KM) ** 3) * DAY_S)
    M = np.asarray(M0_deg, dtype=float)[:, None] + n_deg_day * (t[None, :] - t0_jd)
    S = elements.kepler_to_cartesian(a_au * AU_KM, e, 0.0, 0.0, argp_deg, M.ravel(), GM_SUN)
    return S.reshape(M.shape + (6,))


def phased(ev: Events, a_au: float, e: float, argp_deg: float, M0_deg: np.ndarray, t0_jd: float,
           max_au: float) -> np.ndarray:
    """(len(M0), n_events) bool: spacecraft within ``max_au`` of the node point at the passage time."""
    if ev.t_jd.size == 0:
        return np.zeros((len(M0_deg), 0), dtype=bool)
    S = io_states(a_au, e, argp_deg, M0_deg, t0_jd, ev.t_jd)
    d = np.linalg.norm(S[:, :, :3] - ev.r_km[None, :, :], axis=2)
    return d < max_au * AU_KM
