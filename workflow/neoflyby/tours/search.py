"""Tree search over flyby sequences with impulsive Lambert legs (study 03 §3.1–3.2).

For one initial orbit (IO), one start date ``t0`` and one initial mean
anomaly ``M0``, the phased events (:mod:`.phasing`) are the candidate
flybys. A sequence visits distinct asteroids at increasing node-passage
times; each leg is a Lambert arc (lamberthub's Izzo 2015 solver, all
revolution counts up to ``max_revs`` that the time of flight allows, both
branches of each multi-revolution case; the cheapest is kept):

* first leg: the spacecraft coasts on the IO and leaves it
  ``first_leg_days`` before the first flyby (at ``t0`` if that is later);
  the impulse is the Lambert departure velocity minus the IO velocity;
* later legs: an impulse right after each flyby, the next Lambert departure
  velocity minus the previous Lambert arrival velocity (the study's
  "impulse after each flyby");
* the flyby speed is the Lambert arrival velocity relative to the asteroid.

A sequence is kept while its total impulse is below ``dv_max_kms`` and every
flyby speed is below ``vflyby_max_kms``. The tree is searched breadth-first
with a beam: at each depth the ``beam_width`` partial sequences of lowest
total impulse are extended (every partial sequence is itself a tour of that
many asteroids and is recorded). The study's binary tree is described only
by reference; a beam is the standard bounded form of that search, and
``beam_width`` says how much of the tree was seen. Lambert legs between two
events do not depend on the IO phase, so they are cached per IO.

Frame heliocentric ecliptic J2000; km, km/s; TDB Julian days.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from lamberthub import izzo2015

from ..constants import DAY_S, GM_SUN
from .phasing import Events


@dataclass
class Settings:
    dv_max_kms: float = 2.0
    vflyby_max_kms: float = 10.0
    leg_min_days: float = 5.0
    leg_max_days: float = 400.0
    first_leg_days: float = 180.0
    max_revs: int = 1
    beam_width: int = 100
    tour_max_days: float = 1095.0

    @classmethod
    def of(cls, q: dict) -> "Settings":
        """From the ``tours.sequences`` settings (dV km/s, flyby speed km/s, leg and tour days)."""
        return cls(dv_max_kms=q["dv_max_kms"], vflyby_max_kms=q["vflyby_max_kms"], leg_min_days=q["leg_min_days"],
                   leg_max_days=q["leg_max_days"], first_leg_days=q["first_leg_days"], max_revs=q["max_revs"],
                   beam_width=q["beam_width"], tour_max_days=q["tour_max_days"])


@dataclass
class Leg:
    v1: np.ndarray
    v2: np.ndarray
    revs: int


def lambert_options(r1, r2, tof_s: float, max_revs: int):
    """All Lambert solutions (v1, v2, revs) from r1 to r2 in tof_s (prograde), km, km/s."""
    out = []
    try:
        v1, v2 = izzo2015(GM_SUN, r1, r2, tof_s, M=0, prograde=True)[:2]
        out.append((np.asarray(v1), np.asarray(v2), 0))
    except Exception:  # noqa: BLE001 - the solver signals "no solution" by raising
        pass
    for M in range(1, max_revs + 1):
        for low in (True, False):
            try:
                v1, v2 = izzo2015(GM_SUN, r1, r2, tof_s, M=M, prograde=True, low_path=low)[:2]
            except Exception:  # noqa: BLE001 - no M-revolution solution for this time of flight
                continue
            if np.all(np.isfinite(v1)):
                out.append((np.asarray(v1), np.asarray(v2), M))
    return out


def cheapest(options, v_before) -> tuple[Leg | None, float]:
    """The option (v1, v2, revs) needing the smallest impulse from ``v_before``, and that impulse (km/s)."""
    best, best_dv = None, np.inf
    for v1, v2, M in options:
        dv = float(np.linalg.norm(v1 - v_before))
        if dv < best_dv:
            best, best_dv = Leg(v1, v2, M), dv
    return best, best_dv


@dataclass
class Partial:
    events: list = field(default_factory=list)     # event indices
    legs: list = field(default_factory=list)
    dv: list = field(default_factory=list)         # impulse per leg, km/s
    vrel: list = field(default_factory=list)       # flyby speed per flyby, km/s
    t_dep_jd: float = 0.0                          # departure from the IO

    @property
    def dv_total(self) -> float:
        return float(sum(self.dv))


class EdgeCache:
    """Lambert legs between events, per IO (independent of the phase)."""

    def __init__(self, ev: Events, st: Settings):
        self.ev, self.st = ev, st
        self.cache: dict = {}
        self.n_solves = 0

    def options(self, i: int, j: int):
        key = (i, j)
        if key not in self.cache:
            tof = (self.ev.t_jd[j] - self.ev.t_jd[i]) * DAY_S
            self.cache[key] = lambert_options(self.ev.r_km[i], self.ev.r_km[j], tof, self.st.max_revs)
            self.n_solves += 1
        return self.cache[key]


def search(ev: Events, cand: np.ndarray, io_state_fn, t0_jd: float, st: Settings, cache: EdgeCache):
    """All partial sequences found from one root. ``cand``: phased event indices (sorted by time).

    io_state_fn(t_jd) -> (6,) IO state (km, km/s) at t_jd.
    Returns a list of :class:`Partial`.
    """
    found: list[Partial] = []
    cand = np.asarray(cand)
    cand = cand[(ev.t_jd[cand] > t0_jd) & (ev.t_jd[cand] <= t0_jd + st.tour_max_days)]
    layer = []
    for j in cand:
        t_dep = max(t0_jd, ev.t_jd[j] - st.first_leg_days)
        if ev.t_jd[j] - t_dep < st.leg_min_days:
            continue
        s = io_state_fn(t_dep)
        leg, dv = cheapest(lambert_options(s[:3], ev.r_km[j], (ev.t_jd[j] - t_dep) * DAY_S, st.max_revs), s[3:])
        if leg is None:
            continue
        vr = float(np.linalg.norm(leg.v2 - ev.v_kms[j]))
        if dv < st.dv_max_kms and vr < st.vflyby_max_kms:
            layer.append(Partial([int(j)], [leg], [dv], [vr], t_dep))
    while layer:
        layer.sort(key=lambda p: p.dv_total)
        layer = layer[: st.beam_width]
        found.extend(layer)
        nxt = []
        for p in layer:
            i = p.events[-1]
            seen = {int(ev.ast[k]) for k in p.events}
            v_arr = p.legs[-1].v2
            base = p.dv_total
            for j in cand:
                dt = ev.t_jd[j] - ev.t_jd[i]
                if dt < st.leg_min_days:
                    continue
                if dt > st.leg_max_days:
                    break
                if int(ev.ast[j]) in seen:
                    continue
                best, best_dv = cheapest(cache.options(i, int(j)), v_arr)
                if best is None or base + best_dv >= st.dv_max_kms:
                    continue
                vr = float(np.linalg.norm(best.v2 - ev.v_kms[j]))
                if vr >= st.vflyby_max_kms:
                    continue
                nxt.append(Partial(p.events + [int(j)], p.legs + [best], p.dv + [best_dv], p.vrel + [vr], p.t_dep_jd))
        layer = nxt
    return found
