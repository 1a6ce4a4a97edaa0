"""Live clients replayed on recorded real responses (``../shared/data/fixtures``, astroquery's installed test
data): the real client code runs, only the transport is replaced; parsed values are checked against the
files themselves. No network."""
import json
import os
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

pytest.importorskip("astroquery", reason="the live extra is not installed (pip install -e '.[live]')")

from neoflyby.constants import AU_KM, DAY_S  # noqa: E402
from neoflyby.ingest import cad, horizons, live, oef, sbdb  # noqa: E402
from neoflyby.ingest.raw_cache import LiveSourceError, RawCache  # noqa: E402

FIX = Path(__file__).resolve().parents[2] / "shared" / "data" / "fixtures"
if not FIX.is_dir():  # a clone elsewhere: the fixtures sit beside the data the config names
    FIX = Path(os.environ.get("NEOFLYBY_FIXTURES", "/work/shared/data/fixtures"))
pytestmark = pytest.mark.skipif(not FIX.is_dir(), reason=f"recorded responses not found at {FIX}")


class Reply:
    def __init__(self, text, status=200):
        self.text, self.status_code, self.content, self.url = text, status, text.encode(), "replay"


class Replay:
    """A session whose ``get`` answers with recorded text (or raises / gives a status); counts calls."""

    def __init__(self, text="", status=200, exc=None, fail_first=0):
        self.text, self.status, self.exc, self.calls, self.fail_first = text, status, exc, 0, fail_first
        self.urls = []

    def get(self, url, params=None, timeout=None):
        self.calls += 1
        self.urls.append((url, params))
        if self.exc is not None and self.calls > 0 and (self.fail_first == 0 or self.calls <= self.fail_first):
            raise self.exc
        return Reply(self.text, self.status)


class NoNetwork:
    def get(self, *a, **k):
        raise AssertionError("the network was touched on a cache hit")


def _astroquery_transport(monkeypatch, cls, path):
    """Replace astroquery's HTTP call (``BaseQuery._request``) of ``cls`` by the recorded file."""
    from astroquery.utils.mocks import MockResponse

    seen = []

    def request(self, method, url, **kw):
        seen.append(kw.get("params"))
        return MockResponse(content=Path(path).read_bytes(), url=url)

    monkeypatch.setattr(cls, "_request", request)
    return seen


# ------------------------------------------------------------------ CNEOS cad.api
def test_cad_replay_parses_every_row_of_the_2020_answer(tmp_path):
    text = (FIX / "cad_api" / "cad_2020_dist_lt1au.json").read_text()
    raw = json.loads(text)
    c = cad.CneosClient(tmp_path, session=Replay(text))
    df, ident = c.close_approaches("2020-01-01", "2020-12-31", 1.0)
    assert len(df) == int(raw["count"]) == 4700
    first, last = raw["data"][0], raw["data"][-1]
    assert df["match_key"].iloc[0] == first[0] == "2020 AY1"
    assert df["ca_tdb_jd"].iloc[0] == float(first[2]) == 2458849.537524496
    assert df["ca_dist_km"].iloc[0] == pytest.approx(float(first[4]) * AU_KM, rel=1e-15)
    assert df["v_rel_kms"].iloc[-1] == float(last[7]) and df["H_cad"].iloc[-1] == 27.4
    assert ident["sha256"] and not ident["cached"] and ident["params"]["date-min"] == "2020-01-01"
    # the cache hit replays the same table without the network, verified against its checksum
    df2, ident2 = cad.CneosClient(tmp_path, session=NoNetwork()).close_approaches("2020-01-01", "2020-12-31", 1.0)
    assert ident2["cached"] and df2.equals(df)


def test_cad_cross_check_pairs_own_approaches_with_the_answer():
    text = (FIX / "cad_api" / "cad_2020_dist_lt1au.json").read_text()
    ref = cad.parse(text)
    pick = ref.iloc[[0, 10, 20]]
    own = pd.DataFrame({"designation": list(pick["match_key"]) + ["1999 ZZ9"],
                        "ca_tdb_jd": list(pick["ca_tdb_jd"] + 1.0 / 1440) + [2459000.5],
                        "ca_dist_km": list(pick["ca_dist_km"] + 5.0) + [1e6]})
    t, n = cad.cross_check(own, ref.iloc[[0, 10, 20, 30]])
    assert n == {"cad_rows": 4, "found": 3, "missed": 1, "own_without_cad": 1, "median_abs_ddist_km": pytest.approx(5.0),
                 "max_abs_ddist_km": pytest.approx(5.0), "max_abs_dt_min": pytest.approx(1.0, rel=1e-6)}
    assert list(t["found"]) == [True, True, True, False]


# ------------------------------------------------------------------ SBDB through astroquery
def test_sbdb_replay_through_astroquery_reads_the_covariance(tmp_path, monkeypatch):
    from astroquery.jplsbdb import SBDBClass

    f = FIX / "sbdb_api" / "astroquery-0.4.11_jplsbdb_apophis.json"
    seen = _astroquery_transport(monkeypatch, SBDBClass, f)
    sol, ident = sbdb.SbdbClient(tmp_path).orbit("(99942) Apophis")
    raw = json.loads(f.read_text())["orbit"]
    assert seen and seen[0]["sstr"] == "99942" and seen[0]["cov"] == "mat" and seen[0]["full-prec"] == "true"
    assert sol["solution_id"] == raw["orbit_id"] == "199" and sol["epoch_tdb_jd"] == float(raw["covariance"]["epoch"])
    C = np.array(raw["covariance"]["data"], dtype=float)
    assert np.array_equal(np.diag(sol["cov"]), np.diag(C)) and sol["labels"][6:] == ["A2"]
    # the covariance epoch is the orbit's: its diagonal is the square of the published sigmas
    sig = {e["name"]: float(e["sigma"]) for e in raw["elements"]}
    for k, name in enumerate(["e", "q", "tp", "om", "w", "i"]):
        assert np.sqrt(C[k, k]) == pytest.approx(sig[name], rel=2e-4), name
    assert sol["P"].shape == (6, 6) and np.linalg.eigvalsh(sol["P"]).min() > -1e-9 * np.abs(sol["P"]).max()
    # the state is the published orbit's: a from the Cartesian state equals the answer's a
    from neoflyby import elements
    from neoflyby.constants import GM_SUN
    a_pub = float(next(e["value"] for e in raw["elements"] if e["name"] == "a"))
    assert elements.cartesian_to_kepler(sol["state"], GM_SUN)["a_km"][0] / AU_KM == pytest.approx(a_pub, rel=1e-10)
    assert ident["service"] == "sbdb" and len(seen) == 1
    sbdb.SbdbClient(tmp_path).orbit("(99942) Apophis")          # cache hit: no second transport call
    assert len(seen) == 1


@pytest.mark.parametrize("name", sorted(p.name for p in (FIX / "sbdb_api").glob("*.json")) if FIX.is_dir() else [])
def test_every_recorded_sbdb_answer_gives_a_positive_cartesian_covariance(name):
    text = (FIX / "sbdb_api" / name).read_text()
    raw = json.loads(text)["orbit"]["covariance"]
    sol = sbdb.solution(sbdb.parse(text, name), name)
    assert sol["epoch_tdb_jd"] == float(raw["epoch"]) and len(sol["labels"]) == len(raw["labels"])
    ev = np.linalg.eigvalsh(sol["P"])
    assert ev.min() > -1e-9 * ev.max() and np.isfinite(sol["P"]).all()


def test_sbdb_unknown_object_and_wrong_shape():
    with pytest.raises(LiveSourceError, match="does not know object '2099 XX'"):
        sbdb.parse(json.dumps({"message": "specified object was not found", "code": "200"}), "2099 XX")
    with pytest.raises(LiveSourceError, match="not usable"):
        sbdb.parse("<html>maintenance</html>", "433")


# ------------------------------------------------------------------ Horizons through astroquery
def test_horizons_replay_through_astroquery_gives_km_states(tmp_path, monkeypatch):
    import astroquery
    from astroquery.jplhorizons import HorizonsClass

    f = Path(astroquery.__file__).parent / "jplhorizons" / "tests" / "data" / "ceres_vectors_range.txt"
    seen = _astroquery_transport(monkeypatch, HorizonsClass, f)
    df, ident = horizons.HorizonsClient(tmp_path).vectors("Ceres", 2459740.5, 2459770.5, 14400)
    lines = f.read_text().split("$$SOE")[1].split("$$EOE")[0].strip().splitlines()
    row0 = [x.strip() for x in lines[0].split(",")]
    assert len(df) == len(lines)
    assert df["tdb_jd"].iloc[0] == float(row0[0])
    assert df["x_km"].iloc[0] == pytest.approx(float(row0[2]) * AU_KM, rel=1e-14)
    assert df["vz_kms"].iloc[0] == pytest.approx(float(row0[7]) * AU_KM / DAY_S, rel=1e-14)
    p = seen[0]
    assert p["EPHEM_TYPE"] == "VECTORS" and p["REF_PLANE"] == "ECLIPTIC" and p["CENTER"] == "'500@10'"
    assert p["START_TIME"] == '"JD2459740.500000"' and p["STEP_SIZE"] == '"14400m"'


def test_horizons_answer_without_ephemeris_names_the_service():
    import astroquery

    f = Path(astroquery.__file__).parent / "jplhorizons" / "tests" / "data" / "tlist_error.txt"
    with pytest.raises(LiveSourceError, match="horizons has no ephemeris"):
        horizons.parse(f.read_text(), "Ceres")


def test_horizons_pieces_follow_the_snapshot_grid():
    pieces = horizons.vector_pieces(120, 6, 0.01 * AU_KM, 10.0)
    assert pieces[0] == (-120.0, 120.0, 360)
    lo, hi, step = pieces[1]
    tau = 0.01 * AU_KM / 10.0
    assert step == round(0.1 * tau / 60) and hi == pytest.approx(30 * tau / 86400, rel=0.01)


# ------------------------------------------------------------------ NEOCC / NEODyS OEF2.0
def test_neocc_ke1_replay_reads_elements_epoch_and_the_7x7_covariance(tmp_path):
    f = FIX / "oef" / "neocc" / "99942.ke1"
    s = Replay(f.read_text())
    sol, ident = oef.NeoccClient(tmp_path, session=s).orbit("(99942) Apophis")
    assert s.urls[0] == ("https://neo.ssa.esa.int/PSDB-portlet/download", {"file": "99942.ke1"})
    assert sol["kind"] == "keplerian" and sol["elements"][0] == 9.2238031994461067e-01
    assert sol["elements"][5] == 3.1280546650423054e02 and sol["H"] == 18.893
    assert sol["epoch_scale"] == "TDT" and sol["epoch_tdb_jd"] == pytest.approx(2461000.5, abs=1e-7)  # TT -> TDB
    assert sol["dim"] == 7 and sol["cov"].shape == (7, 7) and sol["cov"][0, 0] == 1.872450948593285e-20
    assert sol["cov"][6, 6] == 5.397303230031555e-12 and sol["cov"][0, 6] == sol["cov"][6, 0]
    assert np.allclose(np.sqrt(np.diag(sol["cov"])), sol["rms"], rtol=1e-4)      # the file's own RMS line
    conv, _ = live.service_solution(oef.NeoccClient(tmp_path, session=NoNetwork()), "(99942) Apophis")  # cached
    r = np.linalg.norm(conv["state"][:3]) / AU_KM
    a, e = sol["elements"][:2]
    assert a * (1 - e) <= r <= a * (1 + e) and conv["source"] == "neocc" and conv["solution_id"].startswith("99942.ke1")
    assert np.linalg.eigvalsh(conv["P"]).min() > -1e-9 * np.abs(conv["P"]).max()


def test_neodys_eq0_replay_reads_equinoctial_elements(tmp_path):
    f = FIX / "oef" / "neodys" / "2018VP1.eq0"
    s = Replay(f.read_text())
    sol, _ = oef.NeodysClient(tmp_path, session=s).orbit("2018 VP1", epoch=0)
    assert s.urls[0][0] == "https://newton.spacedys.com/~neodys2/epoch/2018VP1.eq0"
    assert sol["kind"] == "equinoctial" and sol["elements"][0] == 1.5881497559207589
    assert sol["elements"][5] == 14.9386830433169 and sol["cov"].shape == (6, 6)
    assert sol["epoch_tdb_jd"] == pytest.approx(58430.299591399 + 2400000.5, abs=1e-7)
    assert np.allclose(np.sqrt(np.diag(sol["cov"])), sol["rms"], rtol=1e-4)


def test_every_recorded_oef_file_parses_with_a_covariance_matching_its_rms():
    for f in sorted((FIX / "oef").glob("*/*")):
        sol = oef.parse(f.read_text(), f.name)
        assert sol["cov"] is not None and sol["cov"].shape == (sol["dim"], sol["dim"]), f.name
        assert np.allclose(np.sqrt(np.diag(sol["cov"])), sol["rms"], rtol=1e-4), f.name


def test_oef_errors_name_the_line():
    text = (FIX / "oef" / "neocc" / "433.ke1").read_text().replace(" MJD     ", " MJD  xx ", 1)
    with pytest.raises(LiveSourceError, match=r"neocc: line \d+ .*MJD"):
        oef.parse(text, "neocc")
    with pytest.raises(LiveSourceError, match="not an OEF2.0 orbit file"):
        oef.parse("Object not found\n", "neocc")


# ------------------------------------------------------------------ failure modes of the cache and transport
def test_unreachable_http_error_retries_and_checksum(tmp_path):
    sess = Replay(exc=ConnectionError("no route to host"))
    rc = RawCache(tmp_path, "sbdb", session=sess, retries=2, backoff_s=0.0)
    with pytest.raises(LiveSourceError) as e:
        rc.get("https://x/api", {"a": 1})
    assert sess.calls == 3 and "'sbdb'" in str(e.value) and "could not be reached" in str(e.value)
    assert "ingest.source: snapshot" in str(e.value)
    with pytest.raises(LiveSourceError, match="HTTP 404"):
        RawCache(tmp_path, "neocc", session=Replay("nope", 404), backoff_s=0.0).get("https://x/404")
    s503 = Replay("busy", 503)
    with pytest.raises(LiveSourceError, match="HTTP 503 .* after 3 attempt"):
        RawCache(tmp_path, "neocc", session=s503, backoff_s=0.0).get("https://x/503")
    assert s503.calls == 3
    flaky = Replay("fine", exc=ConnectionError("reset"), fail_first=1)
    assert RawCache(tmp_path, "cneos_cad", session=flaky, backoff_s=0.0).get("https://x/ok")[0] == "fine"
    # a cached answer changed on disk is refused, naming the file
    p = RawCache(tmp_path, "cneos_cad").path("https://x/ok", None)
    p.write_text("fine but edited")
    with pytest.raises(LiveSourceError, match="does not match the sha256"):
        RawCache(tmp_path, "cneos_cad", session=NoNetwork()).get("https://x/ok")


def test_a_wrong_shaped_answer_is_never_cached(tmp_path):
    c = cad.CneosClient(tmp_path, session=Replay(json.dumps({"count": "1", "fields": ["des"], "data": [["x"]]})))
    with pytest.raises(LiveSourceError, match="lacks fields"):
        c.close_approaches("2020-01-01", "2020-12-31", 0.1)
    assert not (tmp_path / "cneos_cad").exists()
    with pytest.raises(LiveSourceError, match="count 3 but holds 0 rows"):
        cad.parse(json.dumps({"count": "3", "fields": cad.NEED, "data": []}))


def test_a_neocc_covariance_reaches_the_encounter_row_naming_its_solution(tmp_path):
    """covariances.source neocc end to end on the recorded Apophis .ke1: parsed, converted, mapped to the
    2029 encounter by the ingest n-body STM; the row names the service, the file and the solution epoch.
    The linear map is checked against two propagated neighbours of the nominal state (1-sigma offsets)."""
    from neoflyby import timescales as ts
    from neoflyby.dynamics.nbody import propagate_state
    from neoflyby.ingest.rulectx import Services, model_context

    ctx = model_context({"bodies": ["mercury", "venus", "earth", "moon", "mars", "jupiter", "saturn", "uranus",
                                    "neptune"], "gr": True})
    ca = 2462240.4071873766
    text = (FIX / "oef" / "neocc" / "99942.ke1").read_text()
    targets = pd.DataFrame({"designation": ["(99942) Apophis"], "ca_tdb_jd": [ca]})
    cov, ident = live.service_covariances("neocc", targets, ctx, Services("live", tmp_path, 60.0, 2), session=Replay(text))
    r = cov.iloc[0]
    assert r["source"] == "neocc" and r["solution_id"].startswith("99942.ke1")
    assert r["solution_epoch_tdb_jd"] == pytest.approx(2461000.5, abs=1e-6) and ident["queries"] == 1
    P = r[[f"cov_{i}{j}" for i in range(6) for j in range(6)]].to_numpy(float).reshape(6, 6)
    assert np.allclose(P, P.T) and 1.0 < r["sigma3_pos_km"] < 20.0
    # linearity: a 1-sigma offset along the epoch covariance's main axis lands where Phi maps it
    sol, _ = live.service_solution(oef.NeoccClient(tmp_path, session=NoNetwork()), "(99942) Apophis")
    w, V = np.linalg.eigh(sol["P"])
    dx = V[:, -1] * np.sqrt(w[-1])
    et0, et1 = float(ts.jd_to_et(sol["epoch_tdb_jd"])), float(ts.jd_to_et(ca))
    x0, Phi = propagate_state(ctx, et0, sol["state"], et1, stm=True)
    xp, _ = propagate_state(ctx, et0, sol["state"] + dx, et1, stm=True)
    lin = Phi @ dx
    assert np.linalg.norm((np.asarray(xp) - np.asarray(x0))[:3] - lin[:3]) < 0.01 * np.linalg.norm(lin[:3])
    assert np.allclose(Phi @ sol["P"] @ Phi.T, P, rtol=1e-9, atol=1e-12 * np.abs(P).max())


def test_published_albedo_and_diameter_replace_the_defaults_in_live_mode(tmp_path, monkeypatch):
    """Apophis's recorded SBDB answer (astroquery transport mocked) publishes albedo and diameter: the target
    takes both, naming SBDB; values equal the answer's."""
    from astroquery.jplsbdb import SBDBClass

    f = FIX / "sbdb_api" / "astroquery-0.4.11_jplsbdb_apophis.json"
    _astroquery_transport(monkeypatch, SBDBClass, f)
    raw = {e["name"]: e["value"] for e in json.loads(f.read_text())["phys_par"]}
    t = pd.DataFrame({"designation": ["(99942) Apophis"] * 2, "ca_tdb_jd": [2462240.4, 2466000.0], "H": [19.09] * 2,
                      "albedo": [0.154] * 2, "albedo_source": ["default"] * 2, "diameter_m": [400.0] * 2})
    out, n = live.published_sizes(t, tmp_path)
    assert n == {"asteroids": 1, "sbdb_albedo": 1, "sbdb_diameter": 1}
    assert (out["albedo"] == float(raw["albedo"])).all() and (out["albedo_source"] == "sbdb").all()
    assert out["diameter_m"].tolist() == pytest.approx([1000.0 * float(raw["diameter"])] * 2)
    assert (out["diameter_source"] == "sbdb").all()
