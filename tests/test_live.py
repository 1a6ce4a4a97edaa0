"""Live clients with hand-written responses in each service's documented format; no network."""
import json

import numpy as np
import pandas as pd
import pytest

from neoflyby.ingest import live


class FakeResponse:
    def __init__(self, text, status=200):
        self.text = text
        self.status_code = status

    def raise_for_status(self):
        if self.status_code >= 400:
            raise RuntimeError(f"HTTP {self.status_code}")


class FakeSession:
    def __init__(self, text=None, exc=None):
        self.text, self.exc, self.calls = text, exc, 0

    def get(self, url, params=None, timeout=None):
        self.calls += 1
        if self.exc:
            raise self.exc
        return FakeResponse(self.text)


class NoNetwork:
    def get(self, *a, **k):
        raise AssertionError("the network was touched on a cache hit")


CAD = json.dumps({
    "signature": {"source": "NASA/JPL SBDB Close Approach Data API", "version": "1.5"},
    "count": "2",
    "fields": ["des", "orbit_id", "jd", "cd", "dist", "dist_min", "dist_max", "v_rel", "v_inf", "t_sigma_f", "h",
               "fullname"],
    "data": [
        ["99942", "220", "2462240.407091011", "2029-Apr-13 21:46", "0.000254099", "0.000254087", "0.000254110",
         "7.42249", "5.84135", "< 00:01", "19.09", "   99942 Apophis (2004 MN4)"],
        ["2011 GA", "30", "2460232.796", "2023-Oct-15 07:06", "0.0174", "0.0173", "0.0175", "16.6", "16.6",
         "00:01", "20.8", "       (2011 GA)"],
    ],
})

HORIZONS = json.dumps({
    "signature": {"source": "NASA/JPL Horizons API", "version": "1.2"},
    "result": "*******\nJDTDB, Calendar Date (TDB), X, Y, Z, VX, VY, VZ,\n$$SOE\n"
              "2462240.500000000, A.D. 2029-Apr-14 00:00:00.0000, -1.3e8, 6.9e7, 1.0e3, -1.5e1, -2.6e1, 1.1e-1,\n"
              "2462240.750000000, A.D. 2029-Apr-14 06:00:00.0000, -1.31e8, 6.8e7, 1.1e3, -1.51e1, -2.61e1, 1.2e-1,\n"
              "$$EOE\n*******\n",
})

SBDB = json.dumps({
    "object": {"fullname": "2011 GA"},
    "orbit": {
        "elements": [{"name": "e", "value": "0.5912"}, {"name": "q", "value": "0.7367"}],
        "covariance": {
            "epoch": "2458666.5",
            "labels": ["e", "q", "tp", "om", "w", "i"],
            "elements": [{"name": "e", "value": "0.5912037"}, {"name": "q", "value": "0.7364"},
                         {"name": "tp", "value": "2458582.5"}, {"name": "om", "value": "200.41710"},
                         {"name": "w", "value": "109.73582"}, {"name": "i", "value": "9.82896"}],
            "data": (np.diag([1e-14, 1e-14, 1e-8, 1e-10, 1e-10, 1e-10])).tolist(),
        },
    },
})


def test_cad_parse_and_match(tmp_path):
    c = live.CneosClient(tmp_path, session=FakeSession(CAD))
    df, ident = c.close_approaches("2019-01-01", "2030-12-31", 0.1, designations=["(99942) Apophis", "2011 GA"])
    assert list(df["match_key"]) == ["99942", "2011 GA"]
    assert abs(df["ca_dist_km"].iloc[0] - 0.000254099 * 1.495978707e8) < 1e-3
    assert ident["service"] == "cneos_cad" and ident["params"]["dist-max"] == "0.1"
    cat = pd.DataFrame({"designation": ["(99942) Apophis", "2011 GA"], "packed": ["99942", "K11G00A"], "H": [19.1, 20.8]})
    out = live.attach_catalog_columns(df, cat, 0.154)
    assert list(out["designation"]) == ["(99942) Apophis", "2011 GA"]
    assert out["ca_utc"].iloc[0].startswith("2029-04-13T21:4")


def test_cache_hit_never_touches_network(tmp_path):
    live.CneosClient(tmp_path, session=FakeSession(CAD)).close_approaches("2019-01-01", "2030-12-31", 0.1)
    df, ident = live.CneosClient(tmp_path, session=NoNetwork()).close_approaches("2019-01-01", "2030-12-31", 0.1)
    assert len(df) == 2
    files = list((tmp_path / "cneos_cad").iterdir())
    assert len(files) == 2  # raw response + identity sidecar


def test_unreachable_service_names_itself_and_the_snapshot(tmp_path):
    c = live.SbdbClient(tmp_path, session=FakeSession(exc=ConnectionError("no route to host")))
    with pytest.raises(live.LiveSourceError) as e:
        c.orbit("2011 GA")
    assert "'sbdb'" in str(e.value) and "ingest.source: snapshot" in str(e.value)


def test_horizons_vectors(tmp_path):
    df, _ = live.HorizonsClient(tmp_path, session=FakeSession(HORIZONS)).vectors("(99942) Apophis", 2462240.5, 2462240.75, "360 m")
    assert df.shape == (2, 7) and df["tdb_jd"].iloc[1] == 2462240.75 and df["vz_kms"].iloc[0] == 0.11
    bad = json.dumps({"result": "No matches found.\n"})
    with pytest.raises(live.LiveSourceError, match="no ephemeris"):
        live.parse_horizons_vectors(bad)


def test_sbdb_covariance_maps_to_cartesian():
    sol = live.parse_sbdb_covariance(SBDB)
    P = sol["cov_cart"]
    assert P.shape == (6, 6) and np.all(np.linalg.eigvalsh(P) > -1e-9 * np.abs(P).max())
    # the state reproduces the perihelion distance it was built from
    from neoflyby import elements
    from neoflyby.constants import AU_KM, GM_SUN

    el = elements.cartesian_to_kepler(sol["state"], GM_SUN)
    assert abs(el["a_km"][0] * (1 - el["e"][0]) / AU_KM - 0.7364) < 1e-9


def test_malformed_cad_response():
    with pytest.raises(live.LiveSourceError, match="lacks fields"):
        live.parse_cad(json.dumps({"fields": ["des"], "data": []}))
