"""Close approaches against dense brute-force distance scans, and known encounters."""
import numpy as np
import pytest
from conftest import state_of

from neoflyby import timescales as ts
from neoflyby.ingest.encounters import find_encounters
from neoflyby.dynamics.nbody import sample_orbit
from neoflyby.constants import AU_KM
from neoflyby.ephem.de421 import helio_ecl_state

WINDOW = ts.jd_to_et(ts.utc_to_tdb_jd(["2019-01-01", "2030-12-31"]))


def _encounters(ctx, catalog, query):
    et0, s0, _ = state_of(catalog, query)
    # same tolerance as the scans' sample_orbit, so the comparison isolates the root finding
    r = find_encounters(ctx, np.array([et0]), s0[None], WINDOW[0], WINDOW[1], 0.1 * AU_KM, rtol=1e-12)
    assert r["status"][0] == 0
    return et0, s0, r


def _geodist(ctx, et0, s0, times):
    Y = sample_orbit(ctx, et0, s0, times)
    E = helio_ecl_state(399, times)
    return np.linalg.norm(Y[:, :3] - E[:, :3], axis=1)


@pytest.mark.parametrize("query", ["Apophis", "1997 XF11", "2011 GA", "2017 XC62"])
def test_minima_agree_with_dense_scan(ctx, catalog, query):
    et0, s0, r = _encounters(ctx, catalog, query)
    # 1. no encounter missed: daily scan of the whole window
    days = np.arange(WINDOW[0], WINDOW[1], 86400.0)
    d = _geodist(ctx, et0, s0, days)
    local_min = np.nonzero((d[1:-1] < d[:-2]) & (d[1:-1] <= d[2:]) & (d[1:-1] < 0.1 * AU_KM))[0] + 1
    found = r["et_s"]
    for k in local_min:
        assert np.min(np.abs(found - days[k])) < 2 * 86400.0
    # 2. each minimum is the true one: 30-s scan +/- 1 day
    for t_ca, d_ca in zip(r["et_s"], r["dist_km"]):
        fine = t_ca + np.arange(-86400.0, 86400.0 + 1, 30.0)
        dd = _geodist(ctx, et0, s0, fine)
        assert d_ca <= dd.min() + 1e-3          # never above any sampled distance
        assert dd.min() - d_ca < 1.0            # and within 1 km of the scan's minimum
        assert abs(fine[np.argmin(dd)] - t_ca) <= 30.0


def test_known_encounters(ctx, catalog):
    _, _, r = _encounters(ctx, catalog, "Apophis")
    utc = ts.tdb_jd_to_utc_iso(ts.et_to_jd(r["et_s"]))
    k = [i for i, u in enumerate(utc) if u.startswith("2029-04-13")]
    assert len(k) == 1
    # JPL: 38,012 km from the geocentre; the July-2019 MPC orbit without asteroid perturbers gives ~39,100 km
    assert 36000.0 < r["dist_km"][k[0]] < 41000.0
    _, _, r = _encounters(ctx, catalog, "1997 XF11")
    utc = ts.tdb_jd_to_utc_iso(ts.et_to_jd(r["et_s"]))
    k = [i for i, u in enumerate(utc) if u.startswith("2028-10")]
    assert len(k) == 1 and r["dist_km"][k[0]] < 0.01 * AU_KM
    assert utc[k[0]][8:10] in {"25", "26", "27"}
