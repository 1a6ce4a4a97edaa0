"""A priori orbit covariance modelled from the observational record (offline).

Method ``modelled:astrometric-information-v1`` (02 section 3.4 spirit, for
when no NEODyS/SBDB covariance can be fetched):

1. The observed arc is [t_last - arc_days, t_last], t_last the date of the
   last observation in the MPC solution (the catalogue epoch if absent);
   clipped to DE421's coverage.
2. Candidate epochs uniformly over the arc; those where the asteroid's
   solar elongation seen from the geocentre is >= ``min_elongation_deg``
   (observable at night) are kept; ``n_sim`` of them evenly chosen
   (all candidates when fewer than 3 are observable).
3. Each simulated observation is geocentric right ascension and
   declination (J2000 equatorial, no light-time, geometry from the
   propagated orbit and DE421 Earth) with independent noise sigma = the
   catalogue r.m.s. residual (``default_rms_arcsec`` when blank) on each
   on-sky coordinate (cos(dec) dRA and dDec). The catalogue's n_obs
   observations are represented by weighting each simulated one by
   n_obs / n_sim.
4. Information J = sum w H^T H / sigma^2 with H = d(angles)/d(state at the
   catalogue epoch) = d(angles)/d(r) * Phi_r(t_i, t_0) from the n-body STM;
   a weak prior (``prior_sigma_pos_km``, ``prior_sigma_vel_kms``, default
   0.1 au and 1 km/s, far looser than any fitted orbit) keeps very short
   arcs invertible. P0 = J^-1 in scaled units (au, au/day) for conditioning.
5. P(t_ca) = Phi(t_ca, t_0) P0 Phi^T (linear mapping, 02 Eq. 5).

Outputs: 6x6 heliocentric ECLIPJ2000 Cartesian covariance, km^2, km^2/s,
km^2/s^2, at the close-approach epoch (TDB). Choices 2-3 treat observations
as uncorrelated and perfectly debiased; real astrometry has night-to-night
correlations, so this is optimistic by a factor of about sqrt(obs per night)
in sigma for well-observed objects: recorded, not hidden.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..constants import AU_KM, DAY_S
from ..ephem.de421 import helio_ecl_state
from ..astrometry import ARCSEC, angle_partials, sigma3_position_km  # noqa: F401
from ..dynamics.nbody import propagate_state, sample_orbit

METHOD = "modelled:astrometric-information-v1"


@dataclass(frozen=True)
class Record:
    """An orbit's observation record as the catalogue gives it: arc length (days), number of observations and
    RMS residual (arcsec; None: unknown), epoch of the last observation (s past J2000 TDB; None: the orbit's
    epoch)."""

    arc_days: float
    n_obs: int | None = None
    rms_arcsec: float | None = None
    last_obs_et_s: float | None = None


@dataclass(frozen=True)
class Simulation:
    """How the record is simulated: ``n_sim`` observations at solar elongation >= ``min_elongation_deg`` (deg),
    ``default_rms_arcsec`` where the record has none, the prior's sigmas (km, km/s) and the earliest epoch the
    ephemeris covers (s past J2000 TDB)."""

    n_sim: int = 120
    min_elongation_deg: float = 60.0
    default_rms_arcsec: float = 0.5
    prior_sigma_pos_km: float = 0.1 * AU_KM
    prior_sigma_vel_kms: float = 1.0
    et_min_s: float = -3.1e9


def modelled_covariance(ctx, et0_s: float, state0, et_ca_s: float, record: Record, sim: Simulation = Simulation()):
    """Covariance (6, 6) at et_ca and a diagnostics dict. See the module docstring. ``ctx``: the n-body context;
    ``et0_s``, ``state0``: the orbit's epoch (s past J2000 TDB) and state (heliocentric ECLIPJ2000 km, km/s)."""
    arc_days, n_obs, rms_arcsec, last_obs_et_s = record.arc_days, record.n_obs, record.rms_arcsec, record.last_obs_et_s
    n_sim, min_elongation_deg, default_rms_arcsec = sim.n_sim, sim.min_elongation_deg, sim.default_rms_arcsec
    prior_sigma_pos_km, prior_sigma_vel_kms, et_min_s = sim.prior_sigma_pos_km, sim.prior_sigma_vel_kms, sim.et_min_s
    t_end = float(last_obs_et_s) if last_obs_et_s is not None and np.isfinite(last_obs_et_s) else float(et0_s)
    t_start = max(t_end - max(float(arc_days), 1.0) * DAY_S, et_min_s)
    n_cand = 4 * n_sim
    cand = np.linspace(t_start, t_end, n_cand)
    Y = sample_orbit(ctx, et0_s, state0, cand, stm=True)
    earth = helio_ecl_state(399, cand)
    rho = Y[:, :3] - earth[:, :3]
    to_sun = -earth[:, :3]
    cos_el = np.einsum("ij,ij->i", rho, to_sun) / (np.linalg.norm(rho, axis=1) * np.linalg.norm(to_sun, axis=1))
    elong = np.degrees(np.arccos(np.clip(cos_el, -1, 1)))
    ok = np.nonzero(elong >= min_elongation_deg)[0]
    if ok.size < 3:
        ok = np.arange(n_cand)
    pick = ok[np.unique(np.linspace(0, ok.size - 1, min(n_sim, ok.size)).round().astype(int))]
    nobs = int(n_obs) if n_obs is not None and n_obs > 0 else pick.size
    rms = float(rms_arcsec) if rms_arcsec is not None and np.isfinite(rms_arcsec) and rms_arcsec > 0 else default_rms_arcsec
    sigma = rms * ARCSEC
    w = nobs / pick.size
    D = angle_partials(rho[pick])  # (k, 2, 3)
    Phi = Y[pick, 6:].reshape(-1, 6, 6)
    H = np.einsum("kij,kjl->kil", D, Phi[:, :3, :])  # (k, 2, 6)
    J = w * np.einsum("kil,kim->lm", H, H) / sigma**2
    S = np.diag([AU_KM] * 3 + [AU_KM / DAY_S] * 3)  # scaled state = S^-1 x
    Js = S @ J @ S
    prior = np.diag([(AU_KM / prior_sigma_pos_km) ** 2] * 3 + [((AU_KM / DAY_S) / prior_sigma_vel_kms) ** 2] * 3)
    Ps = np.linalg.inv(Js + prior)
    Ps = 0.5 * (Ps + Ps.T)
    P0 = S @ Ps @ S
    _, Phi_ca = propagate_state(ctx, et0_s, state0, et_ca_s, stm=True)
    P = Phi_ca @ P0 @ Phi_ca.T
    P = 0.5 * (P + P.T)
    diag = {"n_sim_obs": int(pick.size), "arc_start_et_s": t_start, "arc_end_et_s": t_end,
            "rms_used_arcsec": rms, "weight": w}
    return P, diag
