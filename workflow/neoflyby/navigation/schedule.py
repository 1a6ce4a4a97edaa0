"""Observation schedule and measurement models of the on-board navigation (02 sections 3.3, 3.5, 4.1, Table 3).

Everything is decided on the *nominal* trajectories (as the study does), on
the 30-minute grid of the :class:`~.reference.Reference`:

* detection: the first grid epoch from which the asteroid's H-G magnitude
  seen from the spacecraft stays <= V_lim until the flyby;
* phase 1 (deep-space navigation): every 6 h from departure + 24 h to
  detection - 24 h; at each pair of consecutive epochs the pair of visible
  planets (V <= V_lim, more than 40 deg from the Sun) with the largest
  selection factor sin(theta_s) / r_s (Eq. 10, r_s in au) is observed, one
  per epoch; one visible planet: that planet; none: the Sun (sun sensor);
* phase 2 (relative navigation): the asteroid every 30 min from detection
  + 30 min;
* TCM candidates: TCM1 every 5 days before detection (the last one at the
  end of phase 1), TCM2 every 12 h after detection up to
  ``tcm2_last_before_flyby_h`` before the flyby; an asteroid visible for less
  than 12 h (but long enough for observations) gets one TCM2 candidate at
  that latest epoch (choice: the study's 12-h grid would leave none);
* optional two-way range / range-rate from the geocentre every
  ``doppler_days`` (semi-autonomous scenario), 1 m and 0.1 mm/s (1 sigma).

Measurements are azimuth/elevation of the line of sight in ECLIPJ2000
(the study's inertial x-y plane; the trajectories stay near the ecliptic,
where its Eq. 4 is well conditioned), noise covariance Eq. 4 with the
cumulative angular error sigma_gamma^2 = (s1/sqrt2)^2 + (s2/sqrt2)^2 of the
two error sources (1-sigma values). Rows are *whitened*: W = R^{-1/2} H on
the 12-state [spacecraft r, v, asteroid r, v] (km, km/s).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..constants import AU_KM
from ..ephem.de421 import helio_ecl_state
from . import photometry as ph
from .reference import Reference

DEG = np.pi / 180.0


def sigma_gamma(s1_3sigma_deg: float, s2_3sigma_deg: float) -> float:
    """Cumulative 1-sigma angular error (rad) of two 3-sigma error sources (02 section 3.2)."""
    a, b = s1_3sigma_deg / 3.0 * DEG, s2_3sigma_deg / 3.0 * DEG
    return float(np.sqrt((a / np.sqrt(2)) ** 2 + (b / np.sqrt(2)) ** 2))


def angle_partials(rho):
    """(azimuth, elevation) and their (2, 3) partials w.r.t. the line-of-sight vector rho (ECLIPJ2000)."""
    x, y, z = rho
    rxy2 = x * x + y * y
    rxy = np.sqrt(rxy2)
    r2 = rxy2 + z * z
    el = np.arcsin(z / np.sqrt(r2))
    D = np.array([[-y / rxy2, x / rxy2, 0.0], [-x * z / (r2 * rxy), -y * z / (r2 * rxy), rxy / r2]])
    return np.arctan2(y, x), el, D


@dataclass
class Schedule:
    obs_idx: np.ndarray       # (m,) grid indices of the observations
    W: np.ndarray             # (m, k, 12) whitened measurement rows (k = 2; range/range-rate rows padded)
    kind: np.ndarray          # (m,) 'sun', planet name, 'asteroid', 'doppler'
    det_idx: int              # grid index of detection (len(grid) if never)
    visible_h: float          # hours between detection and flyby
    tcm1_idx: np.ndarray      # TCM1 candidate grid indices (ascending)
    tcm2_idx: np.ndarray      # TCM2 candidate grid indices (ascending)
    end1_idx: int             # end of phase 1 (detection - 24 h)
    planet_share: float       # share of phase-1 epochs with at least one planet observed


def detection_index(ref: Reference, H: float, G: float, vlim: float):
    """First grid index from which V <= vlim up to the flyby, and V along the grid."""
    rel = ref.ast[:, :3] - ref.sc[:, :3]
    r_au = np.linalg.norm(ref.ast[:, :3], axis=1) / AU_KM
    d_au = np.linalg.norm(rel, axis=1) / AU_KM
    alpha = ph.phase_angle(ref.ast[:, :3], ref.sc[:, :3])
    V = ph.hg_magnitude(H, G, r_au, np.maximum(d_au, 1e-12), alpha)
    V[-1] = -np.inf  # at the flyby itself
    bad = np.nonzero(V > vlim)[0]
    det = int(bad[-1] + 1) if bad.size else 0
    return det, V


def build(ref: Reference, H: float, G: float, p: dict, vlim: float, doppler_days: float | None = None) -> Schedule:
    """Schedule for one reference trajectory. ``p``: the navigation settings (see config ``navigation``)."""
    t = ref.times_s
    n = t.size
    step = t[1] - t[0]
    det, _ = detection_index(ref, H, G, vlim)
    visible_h = (ref.tf - t[min(det, n - 1)]) / 3600.0
    sg_cam = sigma_gamma(p["pointing_knowledge_deg"], p["centroiding_deg"])
    sg_sun = sigma_gamma(p["pointing_knowledge_deg"], p["sun_sensor_deg"])
    k1_start = int(np.ceil(p["phase1_start_h"] * 3600.0 / step))
    end1 = det - int(round(p["phase1_end_before_detection_h"] * 3600.0 / step))
    k1 = np.arange(k1_start, max(end1, k1_start), int(round(p["phase1_every_h"] * 3600.0 / step)))
    codes = np.array(sorted(ph.PLANETS))
    rows, idx, kinds = [], [], []
    n_planet = 0
    sun_exc = p["planet_sun_exclusion_deg"] * DEG
    pair = None
    planet_states = np.stack([np.atleast_2d(helio_ecl_state(int(c), t[k1])) for c in codes], axis=1) if k1.size \
        else np.zeros((0, codes.size, 6))
    for j, k in enumerate(k1):
        sc = ref.sc[k]
        if j % 2 == 0:
            P = planet_states[j]
            vis = []
            for c, st in zip(codes, P):
                rho = st[:3] - sc[:3]
                d_au = np.linalg.norm(rho) / AU_KM
                Vp = ph.planet_magnitude(int(c), np.linalg.norm(st[:3]) / AU_KM, d_au,
                                         ph.phase_angle(st[:3], sc[:3]))
                if Vp <= vlim and ph.elongation(st[:3], sc[:3]) > sun_exc:
                    vis.append((int(c), rho))
            best, pair = -1.0, None
            for a in range(len(vis)):
                for b in range(a + 1, len(vis)):
                    ra, rb = vis[a][1], vis[b][1]
                    th = np.arccos(np.clip(ra @ rb / (np.linalg.norm(ra) * np.linalg.norm(rb)), -1, 1))
                    f = np.sin(th) / ((np.linalg.norm(ra) + np.linalg.norm(rb)) / AU_KM)
                    if f > best:
                        best, pair = f, (vis[a][0], vis[b][0])
            if pair is None and vis:
                pair = (vis[0][0], vis[0][0])
        target = None if pair is None else pair[j % 2]
        if target is None:
            rho = -sc[:3]
            sg, kind = sg_sun, "sun"
        else:
            rho = planet_states[j, int(np.nonzero(codes == target)[0][0]), :3] - sc[:3]
            sg, kind = sg_cam, ph.NAMES[target]
            n_planet += 1
        _, el, D = angle_partials(rho)
        Wk = np.zeros((2, 12))
        Wk[0, :3] = -D[0] * np.cos(el) / sg   # azimuth noise sigma_gamma / cos(el)
        Wk[1, :3] = -D[1] / sg
        rows.append(Wk)
        idx.append(k)
        kinds.append(kind)
    if doppler_days:
        kd = np.arange(int(round(doppler_days * 86400 / step)), max(end1, 0), int(round(doppler_days * 86400 / step)))
        for k in kd:
            e = helio_ecl_state(399, t[k])
            rho = ref.sc[k, :3] - e[:3]
            vrel = ref.sc[k, 3:] - e[3:]
            r = np.linalg.norm(rho)
            u = rho / r
            Wk = np.zeros((2, 12))
            Wk[0, :3] = u / p["doppler_range_sigma_km"]
            Wk[1, :3] = (vrel - u * (u @ vrel)) / r / p["doppler_rate_sigma_kms"]
            Wk[1, 3:6] = u / p["doppler_rate_sigma_kms"]
            rows.append(Wk)
            idx.append(int(k))
            kinds.append("doppler")
    if det < n - 1:
        k2 = np.arange(det + int(round(p["phase2_every_min"] * 60 / step)), n - 1,
                       int(round(p["phase2_every_min"] * 60 / step)))
        for k in k2:
            rho = ref.ast[k, :3] - ref.sc[k, :3]
            _, el, D = angle_partials(rho)
            Wk = np.zeros((2, 12))
            Wk[0, :3], Wk[0, 6:9] = -D[0] * np.cos(el) / sg_cam, D[0] * np.cos(el) / sg_cam
            Wk[1, :3], Wk[1, 6:9] = -D[1] / sg_cam, D[1] / sg_cam
            rows.append(Wk)
            idx.append(int(k))
            kinds.append("asteroid")
    order = np.argsort(np.asarray(idx), kind="stable")
    tcm1_every = int(round(p["tcm1_every_days"] * 86400 / step))
    tcm1 = np.arange(end1, k1_start, -tcm1_every)[::-1] if end1 > k1_start else np.array([], int)
    tcm2_every = int(round(p["tcm2_every_h"] * 3600 / step))
    last = n - 1 - int(round(p["tcm2_last_before_flyby_h"] * 3600 / step))
    tcm2 = np.arange(det + tcm2_every, last + 1, tcm2_every) if det < last else np.array([], int)
    first_obs = det + int(round(p["phase2_every_min"] * 60 / step)) + int(round(p["nav_cutoff_before_tcm_min"] * 60 / step))
    if tcm2.size == 0 and first_obs < last:
        tcm2 = np.array([last])  # visible less than 12 h: one TCM2 at the latest allowed epoch
    # study 02 section 4.2.1 ("every 12 hours after asteroid detection") read the other way: the moment of
    # detection itself is a candidate too, before any asteroid observation (the same candidates after it)
    if p["tcm2_first_at_detection"] and det < last:
        tcm2 = np.concatenate([[det], tcm2]).astype(int)
    return Schedule(np.asarray(idx, int)[order], np.array(rows).reshape(-1, 2, 12)[order], np.array(kinds)[order],
                    det, visible_h, tcm1.astype(int), tcm2.astype(int), max(end1, 0),
                    n_planet / max(len(k1), 1))
