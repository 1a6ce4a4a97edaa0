"""Ground-based astrometric campaign before departure (02 section 3.4, Table 3).

The asteroid's nominal orbit (its ingest ephemeris state at the encounter,
propagated with STM in the navigation model) is sampled daily from the
latest of (departure - ``search_days``), the catalogue's last observation
(``last_obs``: earlier astrometry is already in the orbit solution) and the
catalogue's date (its epoch: no observation can be made in the past) up to
departure. The study sets no search window ("the last ground-based
observation window prior to L1/L2 departure"); a window of 400 days missed
every asteroid whose last bright apparition came earlier (2018 CC14, 2008
DG5, 2007 ML24, ... on the 2019 catalogue: ``python -m
neoflyby.diagnostics.ground_visibility``), so the main configuration
searches back to the catalogue. A day is observable when the asteroid's
H-G magnitude from the geocentre is <= ``v_max`` (22) and its solar
elongation >= ``min_elongation_deg`` (50). The last observable window
before departure is used: one observation per day from its first day, up
to ``n_obs`` (10) while the window lasts, each geocentric RA/Dec with
``sigma_3sigma_arcsec`` (0.388") on both on-sky coordinates. The
observations are processed by least squares with the a priori covariance at
the encounter (the ingest covariance, mapped by the STM: Eq. 5), giving
the post-campaign covariance at the encounter: P+ = (P^-1 + sum A^T A)^-1,
computed as P - P A^T (I + A P A^T)^-1 A P (no inverse of P).

Arcs: before = the catalogue's observed arc; after = from the first
catalogued observation to the last campaign night (before when not
observable). 3-sigma: the largest semi-axis of the position block.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import timescales as ts
from ..astrometry import ARCSEC, angle_partials, sigma3_position_km
from ..dynamics.nbody import sample_orbit
from ..constants import AU_KM
from ..ephem.de421 import helio_ecl_state
from . import photometry as ph


@dataclass(frozen=True)
class Known:
    """What the catalogue knows of an asteroid for its campaign: absolute magnitude ``H`` and slope ``G``, the
    observed arc (days) and the last observation (TDB JD; None: unknown)."""

    H: float
    G: float
    arc_days: float
    last_obs_tdb_jd: float | None = None


def campaign(ctx, state_enc, t_enc_s: float, t_dep_s: float, P_enc: np.ndarray, known: Known, p: dict,
             not_before_tdb_jd: float | None = None) -> dict:
    """Campaign of one case (times: seconds past J2000 TDB; P_enc km, km/s; ``not_before_tdb_jd``: the
    catalogue's date - no new observation can be made before it). Returns the module docstring's columns."""
    H, G, arc_days, last_obs_tdb_jd = known.H, known.G, known.arc_days, known.last_obs_tdb_jd
    t_lo = t_dep_s - p["search_days"] * 86400.0
    for jd in (last_obs_tdb_jd, not_before_tdb_jd):
        if jd is not None and np.isfinite(jd):
            t_lo = max(t_lo, float(ts.jd_to_et(jd)) + 86400.0)
    days = np.arange(t_lo, t_dep_s, 86400.0)
    before = sigma3_position_km(P_enc)
    out = {"observable": False, "arc_before_days": float(arc_days), "sigma3_before_km": before,
           "window_start_tdb_jd": np.nan, "n_campaign_obs": 0, "v_min_before_departure": np.nan}
    unobserved = {"arc_after_days": float(arc_days), "sigma3_after_km": before, "P_after": P_enc}
    if days.size == 0:   # departure before the first night after the catalogue's date / last observation
        return out | unobserved
    Y = sample_orbit(ctx, t_enc_s, state_enc, days, stm=True)
    E = helio_ecl_state(399, days)
    rho = Y[:, :3] - E[:, :3]
    r_au = np.linalg.norm(Y[:, :3], axis=1) / AU_KM
    d_au = np.linalg.norm(rho, axis=1) / AU_KM
    V = ph.hg_magnitude(H, G, r_au, d_au, ph.phase_angle(Y[:, :3], E[:, :3]))
    elong = np.degrees(ph.elongation(Y[:, :3], E[:, :3]))
    ok = (V <= p["v_max"]) & (elong >= p["min_elongation_deg"])
    out.update({"observable": bool(ok.any()), "v_min_before_departure": float(np.min(V))})
    if not ok.any():
        return out | unobserved
    last = int(np.nonzero(ok)[0][-1])
    first = last
    while first > 0 and ok[first - 1]:
        first -= 1
    pick = np.arange(first, min(first + p["n_obs"], last + 1))
    sig = p["sigma_3sigma_arcsec"] / 3.0 * ARCSEC
    D = angle_partials(rho[pick])                                # (k, 2, 3)
    Phi = Y[pick, 6:].reshape(-1, 6, 6)                           # Phi(t_k, t_enc)
    A = np.einsum("kij,kjl->kil", D, Phi[:, :3, :]).reshape(-1, 6) / sig
    S = np.eye(A.shape[0]) + A @ P_enc @ A.T
    P_after = P_enc - P_enc @ A.T @ np.linalg.solve(S, A @ P_enc)
    P_after = 0.5 * (P_after + P_after.T)
    t_last_jd = float(ts.et_to_jd(days[pick[-1]]))
    first_obs = (last_obs_tdb_jd - arc_days) if last_obs_tdb_jd is not None and np.isfinite(last_obs_tdb_jd) \
        else t_last_jd - arc_days
    out.update({"arc_after_days": float(max(t_last_jd - first_obs, arc_days)),
                "sigma3_after_km": sigma3_position_km(P_after), "P_after": P_after,
                "window_start_tdb_jd": float(ts.et_to_jd(days[first])), "n_campaign_obs": int(pick.size)})
    return out
