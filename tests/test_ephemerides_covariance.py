"""Ephemeris interpolation vs direct propagation; covariance model vs independent checks."""
import numpy as np
from conftest import state_of

from neoflyby import timescales as ts
from neoflyby.ingest import covariance
from neoflyby.ingest.encounters import find_encounters
from neoflyby.dynamics.nbody import sample_orbit
from neoflyby.ingest.ephemerides import encounter_grid
from neoflyby.interpolation import HermiteEphemeris
from neoflyby.astrometry import angle_partials
from neoflyby.constants import AU_KM

WINDOW = ts.jd_to_et(ts.utc_to_tdb_jd(["2019-01-01", "2030-12-31"]))


def test_interpolation_within_1_km_of_direct_propagation(ctx, catalog, rng):
    for query in ("Apophis", "2011 GA", "2017 XC62"):
        et0, s0, _ = state_of(catalog, query)
        r = find_encounters(ctx, np.array([et0]), s0[None], WINDOW[0], WINDOW[1], 0.1 * AU_KM)
        t_ca, d, v = r["et_s"][-1], r["dist_km"][-1], r["v_rel_kms"][-1]
        g = encounter_grid(t_ca, d, v, 120.0, 6.0)
        eph = HermiteEphemeris(g, sample_orbit(ctx, et0, s0, g))
        tq = np.sort(np.concatenate([rng.uniform(g[0], g[-1], 300), t_ca + rng.uniform(-2 * 86400, 2 * 86400, 100)]))
        direct = sample_orbit(ctx, et0, s0, tq)
        err = np.linalg.norm(eph(tq)[:, :3] - direct[:, :3], axis=1)
        assert err.max() < 1.0, (query, err.max())


def test_angle_partials_match_finite_differences(rng):
    rho = rng.normal(size=(5, 3)) * 1e8

    def angles(v):
        from neoflyby.frames import ECL_FROM_EQ

        e = v @ ECL_FROM_EQ
        return np.array([np.arctan2(e[1], e[0]), np.arcsin(e[2] / np.linalg.norm(e))])

    # central differences with a 1,000 km step on ~1e8 km vectors: worst relative difference 5.6e-10 here. A 1 km
    # step put the round-off (eps / (h / rho)) at 1.0e-6, the tolerance itself, so the test passed or failed on
    # the last bits of arctan2 and the BLAS product (it failed with numpy 2.4.6)
    step = 1.0e3
    D = angle_partials(rho)
    for k in range(5):
        dec = angles(rho[k])[1]
        for j in range(3):
            h = np.zeros(3)
            h[j] = step
            fd = (angles(rho[k] + h) - angles(rho[k] - h)) / (2.0 * step)
            fd[0] *= np.cos(dec)
            assert np.allclose(D[k, :, j], fd, rtol=1e-6, atol=1e-18)


def test_least_squares_covariance_matches_monte_carlo_scatter(ctx, catalog, rng):
    """Simulated noisy astrometry, 2,000 linearised least-squares fits: sample covariance vs P0.

    The observation partials come from the model's STM; the check is that the
    information-matrix covariance (prior included) equals the scatter of the
    estimates it claims to describe, within sampling error.
    """
    et0, s0, row = state_of(catalog, "2011 GA")
    t = np.linspace(et0 - 300 * 86400.0, et0, 40)
    Y = sample_orbit(ctx, et0, s0, t, stm=True)
    from neoflyby.ephem.de421 import helio_ecl_state

    rho = Y[:, :3] - helio_ecl_state(399, t)[:, :3]
    H = np.einsum("kij,kjl->kil", angle_partials(rho), Y[:, 6:].reshape(-1, 6, 6)[:, :3, :]).reshape(-1, 6)
    sigma = 0.5 * covariance.ARCSEC
    S = np.diag([AU_KM] * 3 + [AU_KM / 86400.0] * 3)
    Hs = H @ S
    J = Hs.T @ Hs / sigma**2
    P = np.linalg.inv(J)
    est = np.empty((2000, 6))
    for i in range(2000):
        z = rng.normal(scale=sigma, size=Hs.shape[0])
        est[i] = np.linalg.lstsq(Hs, z, rcond=None)[0]
    C = np.cov(est.T)
    sd_model = np.sqrt(np.diag(P))
    sd_mc = np.sqrt(np.diag(C))
    assert np.all(np.abs(sd_mc / sd_model - 1) < 0.1)


def test_covariance_shrinks_with_longer_arc(ctx, catalog):
    et0, s0, row = state_of(catalog, "2011 GA")
    r = find_encounters(ctx, np.array([et0]), s0[None], WINDOW[0], WINDOW[1], 0.1 * AU_KM)
    et_ca = r["et_s"][0]
    sig = []
    for arc in (30.0, 300.0, 1700.0):
        P, _ = covariance.modelled_covariance(ctx, et0, s0, et_ca, covariance.Record(arc, 60, 0.4, et0))
        assert np.all(np.linalg.eigvalsh(P) > 0)
        sig.append(covariance.sigma3_position_km(P))
    assert sig[0] > sig[1] > sig[2]
