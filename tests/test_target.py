"""Named targets (issue 34): SBDB answers as the catalogue, the target command's overlay and messages, and one
object (2024 YR4, recorded JPL answer) through the whole chain with the test budgets."""
import json
import os
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
import yaml
from conftest import ROOT

# a named target's SBDB answer is read with astroquery's parser: the live extra
pytest.importorskip("astroquery", reason="the live extra is not installed (pip install -e '.[live]')")

from neoflyby.ingest import named, packed, sbdb
from neoflyby.ingest.raw_cache import LiveSourceError
from neoflyby import target

FIX = Path(__file__).resolve().parents[2] / "shared" / "data" / "fixtures" / "sbdb_api"
if not FIX.is_dir():
    FIX = Path(os.environ.get("NEOFLYBY_FIXTURES", "/work/shared/data/fixtures")) / "sbdb_api"
YR4 = FIX / "adam-core-0.5.5_sbdb_2024YR4_phys.json"
APOPHIS = FIX / "astroquery-0.4.11_jplsbdb_apophis.json"
needs_fixtures = pytest.mark.skipif(not YR4.is_file(), reason="recorded SBDB answers not present")


@pytest.mark.parametrize("n", [1, 433, 99942, 100345, 137108, 619999, 620000, 3140113])
def test_packed_numbers_round_trip_through_the_existing_decoder(n):
    assert packed.unpack_number(packed.pack_number(n)) == n


@pytest.mark.parametrize("d", ["2011 GA", "1997 XF11", "2024 YR4", "2004 MN4", "1999 AN10", "2019 AZ157"])
def test_packed_provisional_designations_round_trip(d):
    assert packed.unpack_provisional(packed.pack_provisional(d)) == d


def test_packed_known_forms_and_refusals():
    # the MPC's documented examples
    assert packed.pack_provisional("1995 XA") == "J95X00A" and packed.pack_provisional("2007 TA418") == "K07Tf8A"
    assert packed.pack_number(620000) == "~0000"
    with pytest.raises(packed.PackedFormatError):
        packed.pack_provisional("2040 P-L")
    with pytest.raises(packed.PackedFormatError):
        packed.pack_number(0)


@needs_fixtures
def test_a_recorded_answer_becomes_a_catalogue_row_in_the_mpc_columns(tmp_path):
    """2024 YR4, JPL solution 78: the elements at the solution epoch as SBDB gives them, H from phys_par, the
    fit's arc and count; the row has exactly the MPC catalogue artifact's columns."""
    from neoflyby.artifacts import get

    df, prov = named.named_catalog(["2024 YR4"], [str(YR4)], tmp_path)
    r = df.iloc[0]
    assert r["designation"] == "2024 YR4" and r["packed"] == "K24Y04R" and pd.isna(r["number"])
    assert r["epoch_tdb_jd"] == 2461000.5 and r["reference"] == "JPL 78"
    assert r["a_au"] == pytest.approx(2.515838745473331, abs=1e-12) and r["e"] == pytest.approx(0.6614725333952861)
    assert r["M_deg"] == pytest.approx(89.8074265351656) and r["H"] == 23.92
    assert r["n_obs"] == 477 and r["arc_days"] == 137 and r["last_obs"] == "20250511"
    # Kepler's third law for the mean motion, against SBDB's own n (0.2469902854392924 deg/day)
    assert r["n_deg_day"] == pytest.approx(0.2469902854392924, rel=1e-6)
    assert set(get("catalog").columns_required()) <= set(df.columns)
    assert prov["objects"][0]["sha256"] == sbdb.read_answer_file(YR4)[1]["sha256"]


@needs_fixtures
def test_numbered_designations_take_the_mpc_readable_form():
    d, _ = sbdb.read_answer_file(APOPHIS)
    parts = named.designation_parts(d["object"])
    assert parts == {"designation": "(99942) Apophis", "number": 99942, "name": "Apophis",
                     "provisional": "2004 MN4", "packed": "99942"}
    assert sbdb.answer_names(d, "Apophis") and sbdb.answer_names(d, "(99942) Apophis")
    assert sbdb.answer_names(d, "2004 MN4") and not sbdb.answer_names(d, "2024 YR4")


@needs_fixtures
def test_answer_files_for_another_object_are_refused_with_both_names(tmp_path):
    with pytest.raises(LiveSourceError, match="is for .99942. Apophis, which is not among"):
        named.named_catalog(["2024 YR4"], [str(YR4), str(APOPHIS)], tmp_path)
    with pytest.raises(target.TargetError, match=r"is the answer for \(99942\) Apophis, not for 2024 YR4"):
        target.resolve_answers(["2024 YR4"], [str(APOPHIS)], tmp_path, 1.0, 0)
    with pytest.raises(target.TargetError, match="not found"):
        target.resolve_answers(["2024 YR4"], [str(tmp_path / "missing.json")], tmp_path, 1.0, 0)
    twin = tmp_path / "yr4_copy.json"
    twin.write_text(YR4.read_text())
    with pytest.raises(target.TargetError, match="are both answers for 2024 YR4; give one per object"):
        target.resolve_answers(["2024 YR4"], [str(YR4), str(twin)], tmp_path, 1.0, 0)
    with pytest.raises(LiveSourceError, match="are both for .2024 YR4.; give one per object"):
        named.named_catalog(["2024 YR4"], [str(YR4), str(twin)], tmp_path)


@needs_fixtures
def test_unbound_or_h_less_answers_are_refused(tmp_path):
    d = json.loads(YR4.read_text())
    for e in d["orbit"]["elements"]:
        if e["name"] == "e":
            e["value"] = "1.2"
    f = tmp_path / "hyper.json"
    f.write_text(json.dumps(d))
    with pytest.raises(LiveSourceError, match="unbound orbit"):
        named.named_catalog(["2024 YR4"], [str(f)], tmp_path)
    d = json.loads(YR4.read_text())
    d["phys_par"] = []
    f.write_text(json.dumps(d))
    with pytest.raises(LiveSourceError, match="no absolute magnitude"):
        named.named_catalog(["2024 YR4"], [str(f)], tmp_path)


@needs_fixtures
def test_an_answer_without_covariance_falls_back_to_the_modelled_one(tmp_path):
    """covariances.fallback_modelled: the service's covariance where the answer has one, the modelled one
    (from the answer's count, arc and RMS) where it has none, and an error without the fallback."""
    from neoflyby.ingest import live, stage
    from neoflyby.ingest.rulectx import Services, model_context

    d = json.loads(YR4.read_text())
    d["orbit"].pop("covariance")
    f = tmp_path / "nocov.json"
    f.write_text(json.dumps(d))
    cat, _ = named.named_catalog(["2024 YR4"], [str(f)], tmp_path)
    tg = pd.DataFrame({"designation": ["2024 YR4"], "ca_tdb_jd": [2462123.0]})
    ctx = model_context({"bodies": ["earth", "moon", "jupiter"], "gr": False})
    with pytest.raises(sbdb.NoCovarianceError):
        live.service_covariances("sbdb", tg, ctx, Services("live", tmp_path, 60.0, 2, (str(f),)))
    cov, ident = live.service_covariances(
        "sbdb", tg, ctx, Services("live", tmp_path, 60.0, 2, (str(f),)),
        fallback=lambda rows: stage.covariances(rows, cat, ctx, 30, 60.0, 0.5, 0.1, 1.0))
    assert ident["fallback_modelled"] == ["2024 YR4"] and cov["source"].iloc[0].startswith("modelled")
    assert cov["sigma3_pos_km"].iloc[0] > 0
    with_cov, _ = live.service_covariances("sbdb", tg, ctx, Services("live", tmp_path, 60.0, 2, (str(YR4),)))
    assert with_cov["source"].iloc[0] == "sbdb" and with_cov["solution_id"].iloc[0] == "JPL 78"


def test_windows_outside_de421_or_reversed_are_refused():
    with pytest.raises(target.TargetError, match="outside the DE421 ephemeris"):
        target.check_window("2040-01-01", "2070-01-01")
    with pytest.raises(target.TargetError, match="end must be after"):
        target.check_window("2030-01-01", "2029-01-01")
    import datetime as dt

    assert target.default_window(dt.date(2028, 2, 29)) == ("2028-02-29", "2038-02-28")


def _target_cmd(wd, *extra):
    return [sys.executable, "-m", "neoflyby.cli", "target", "2024 YR4", "--sbdb-file", str(YR4), "--window",
            "2028-06-01", "2029-06-01", "--lpoints", "L1", "--results", str(wd), "--overlay",
            str(ROOT / "tests" / "config" / "config.yaml"), *extra]


HAND_WRITTEN = """# the same objects by hand: an overlay of the main configuration and the test overlay
catalog: {{sbdb_objects: ["2024 YR4"], sbdb_answer_files: ["{yr4}"], select: [], stride: 1}}
window: {{start_utc: "2028-06-01", end_utc: "2029-06-01"}}
halo: {{lpoints: [L1]}}
covariances: {{source: sbdb, fallback_modelled: true}}
scope: {{tours: false, mass: false}}
ingest: {{n_batches: 1}}
impulsive: {{n_batches: 2, reach: {{enabled: false}}}}
low_thrust: {{n_batches: 2}}
navigation: {{n_batches: 2}}
"""


def _hand_written_config(tmp_path):
    """The hand-written overlay as a file (its catalogue path absolute, as a run in another directory needs),
    and the configuration files Snakemake merges in order: the main one, the test overlay, this one."""
    from neoflyby.config import load_config

    cp = Path(load_config()["data"]["catalog_path"])
    p = tmp_path / "hand_written.yaml"
    p.write_text(HAND_WRITTEN.format(yr4=YR4.resolve()) + f"data: {{catalog_path: '{(ROOT / cp).resolve()}'}}\n")
    return [str(ROOT / "config" / "config.yaml"), str(ROOT / "tests" / "config" / "config.yaml"), str(p)]


@pytest.fixture(scope="module")
def target_run(tmp_path_factory):
    if not YR4.is_file():
        pytest.skip("recorded SBDB answers not present")
    wd = tmp_path_factory.mktemp("target")
    r = subprocess.run(_target_cmd(wd), capture_output=True, text=True, timeout=1500, cwd=ROOT)
    assert r.returncode == 0, (r.stdout[-3000:], r.stderr[-3000:])
    return wd, r.stdout


@pytest.mark.long
def test_one_object_through_the_whole_chain_with_its_options_table(target_run):
    wd, out = target_run
    assert "2024 YR4: JPL SBDB solution 78" in out and "geometric albedo 0.154 (assumed" in out
    assert "a priori covariance the service's own solution" in out
    assert "report page: " in out and (wd / "results/report/asteroids/2024-yr4.html").is_file()
    tg = pd.read_parquet(wd / "results/ingest/targets.parquet")
    assert list(tg["designation"].unique()) == ["2024 YR4"] and (tg["H"] > 22.5).all()     # no survey size cut
    cov = pd.read_parquet(wd / "results/ingest/covariances.parquet")
    assert (cov["source"] == "sbdb").all() and (cov["solution_id"] == "JPL 78").all()
    ov = yaml.safe_load((wd / "config/target_overlay.yaml").read_text())
    assert ov["catalog"]["sbdb_objects"] == ["2024 YR4"] and ov["scope"] == {"tours": False, "mass": False}
    for name in ("results/impulsive/ephemeris.parquet", "results/refine/low_thrust_ephemeris.parquet",
                 "results/navigation/montecarlo.parquet", "results/report/index.html"):
        assert (wd / name).exists(), name
    assert not (wd / "results/tours").exists() and not (wd / "results/mass").exists()


@pytest.mark.long
def test_a_hand_written_overlay_of_the_same_objects_finds_every_artifact_up_to_date(target_run, tmp_path):
    """No second code path: the same workflow on a hand-written overlay of the same objects has nothing to do
    in the target's run directory - every rule's parameters, inputs and code are those the target run used,
    so its artifacts are the ones that overlay gives (a from-empty comparison is the slow test below)."""
    wd, _ = target_run
    cfg = _hand_written_config(tmp_path)
    r = subprocess.run([sys.executable, "-m", "snakemake", "--snakefile", str(ROOT / "Snakefile"), "--directory",
                        str(wd), "--configfile", *cfg, "--cores", "1", "-n"], capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "Nothing to be done" in r.stdout + r.stderr, (r.stdout + r.stderr)[-3000:]


@pytest.mark.slow
def test_the_target_run_equals_a_from_empty_run_of_the_hand_written_overlay(target_run, tmp_path):
    wd, _ = target_run
    cfg = _hand_written_config(tmp_path)
    other = tmp_path / "hand"
    r = subprocess.run([sys.executable, "-m", "snakemake", "--snakefile", str(ROOT / "Snakefile"), "--directory",
                        str(other), "--configfile", *cfg, "--cores", "2"], capture_output=True, text=True,
                       timeout=1500)
    assert r.returncode == 0, r.stderr[-3000:]
    d = subprocess.run([sys.executable, "-m", "neoflyby.cli", "diff", str(wd / "results"), str(other / "results")],
                       capture_output=True, text=True, timeout=600)
    assert d.returncode == 0, d.stdout[-3000:]


def test_no_close_approach_in_the_window_is_one_message(tmp_path):
    (tmp_path / "results/ingest").mkdir(parents=True)
    cols = ["designation", "ca_tdb_jd", "ca_dist_au", "H"]
    pd.DataFrame(columns=cols).to_parquet(tmp_path / "results/ingest/close_approaches.parquet")
    pd.DataFrame(columns=cols).to_parquet(tmp_path / "results/ingest/targets.parquet")
    cfg = {"window": {"start_utc": "2030-01-01", "end_utc": "2031-01-01"}, "close_approaches": {"dist_max_au": 0.1}}
    assert target.no_approach_message(tmp_path, cfg) == (
        "no close approach below 0.1 au between 2030-01-01 and 2031-01-01 (close_approaches.dist_max_au); try "
        "another --window")


def test_no_candidate_names_the_closest_geometry(tmp_path):
    (tmp_path / "results/prune").mkdir(parents=True)
    pd.DataFrame(columns=["designation"]).to_parquet(tmp_path / "results/prune/candidates.parquet")
    pd.DataFrame({"designation": ["X"] * 2, "lpoint": ["L1", "L1"], "departure_index": [0, 3],
                  "min_dist_au": [0.05, 0.031], "closest_tdb_jd": [2462000.5, 2462001.5],
                  "dv_ms": [80.0, 80.0]}).to_parquet(tmp_path / "results/prune/all_pairs.parquet")
    msg = target.no_candidate_message(tmp_path, {"prune": {"threshold_au": 0.02}})
    assert "within 0.02 au" in msg and "closest from L1: 0.0310 au (4,637,534 km)" in msg
    assert "departure point 3" in msg and "threshold of 0.031 au" in msg


def test_without_the_reach_screen_every_candidate_is_searched_and_nothing_is_measured():
    from neoflyby.impulsive import stage

    cands = pd.DataFrame({"designation": ["A", "A", "B"], "ca_tdb_jd": [1.0, 1.0, 2.0], "lpoint": ["L1", "L2", "L1"],
                          "departure_index": [0, 0, 3]})
    r = stage.reach_table(cands, None, None, {"reach": {"enabled": False, "screen": True, "factor": 3.0}}, 0.0, 1.0)
    assert len(r) == 3 and not r["screened"].any() and r["reach_ratio"].isna().all()
    b = pd.concat([stage.cr3bp_batch(cands, r, 2, k) for k in (0, 1)])
    assert len(b) == 3 and not b["screened"].any()
    with pytest.raises(KeyError, match="no row for 1 candidates"):
        stage.cr3bp_batch(cands, r.iloc[:2], 1, 0)


@needs_fixtures
def test_the_live_path_fetches_once_into_the_run_cache_and_the_rules_read_it_offline(tmp_path, monkeypatch):
    """Without --sbdb-file the answer is asked of SBDB through astroquery (here the recorded answer replayed at
    astroquery's HTTP call) into the run's verified cache before any rule runs; the catalogue rule's reader
    then takes it from the cache without another request, and its row is the file-based one."""
    from astroquery.jplsbdb import SBDBClass
    from test_live import _astroquery_transport

    seen = _astroquery_transport(monkeypatch, SBDBClass, YR4)
    objs = target.resolve_answers(["2024 YR4"], [], tmp_path / "cache", 5.0, 0)
    assert objs == [{"requested": "2024 YR4", "designation": "2024 YR4", "file": None, "solution_id": "JPL 78"}]
    assert len(seen) == 1 and seen[0]["sstr"] == "2024 YR4" and seen[0]["cov"] == "mat"
    live_df, prov = named.named_catalog(["2024 YR4"], [], tmp_path / "cache")
    assert len(seen) == 1 and "url" in prov["objects"][0]
    file_df, _ = named.named_catalog(["2024 YR4"], [str(YR4)], tmp_path / "other")
    pd.testing.assert_frame_equal(live_df, file_df)


@needs_fixtures
def test_a_window_without_an_earth_approach_stops_after_the_ingest_with_one_message(tmp_path):
    """2024 YR4 passes Earth in December 2028 and 2032, not in the first half of 2027: the run stops after the
    ingest (exit 3) with the message, and nothing past the targets was computed."""
    r = subprocess.run([sys.executable, "-m", "neoflyby.cli", "target", "2024 YR4", "--sbdb-file", str(YR4),
                        "--window", "2027-01-01", "2027-06-30", "--results", str(tmp_path / "run"), "--overlay",
                        str(ROOT / "tests" / "config" / "config.yaml")], capture_output=True, text=True, timeout=600,
                       cwd=ROOT)
    assert r.returncode == 3, (r.stdout[-2000:], r.stderr[-2000:])
    assert ("no close approach below 0.1 au between 2027-01-01 and 2027-06-30 (close_approaches.dist_max_au); "
            "try another --window") in r.stdout
    assert not (tmp_path / "run/results/prune").exists()


def test_an_object_the_service_does_not_know_is_one_message_naming_the_way_offline(tmp_path, monkeypatch):
    """SBDB's own answer for an unknown designation (its 'specified object was not found' message), replayed
    at astroquery's HTTP call: the target command stops before any rule with the service's reason."""
    from astroquery.jplsbdb import SBDBClass
    from test_live import _astroquery_transport

    f = tmp_path / "unknown.json"
    f.write_text(json.dumps({"message": "specified object was not found", "code": "200"}))
    _astroquery_transport(monkeypatch, SBDBClass, f)
    with pytest.raises(target.TargetError) as e:
        target.resolve_answers(["2099 XX"], [], tmp_path / "cache", 5.0, 0)
    msg = str(e.value)
    assert msg.startswith("'2099 XX': sbdb does not know object '2099 XX' as one body (specified object was not "
                          "found)")
    assert msg.endswith("Offline, give a recorded SBDB answer with --sbdb-file FILE")
    assert not (tmp_path / "cache").exists() or not any((tmp_path / "cache").rglob("*.json"))   # nothing cached


@needs_fixtures
def test_objects_with_and_without_answer_files_in_one_run(tmp_path, monkeypatch):
    """Apophis from its recorded file, 2024 YR4 from the service (replayed): one catalogue of both, the
    service asked once, for 2024 YR4 only."""
    from astroquery.jplsbdb import SBDBClass
    from test_live import _astroquery_transport

    seen = _astroquery_transport(monkeypatch, SBDBClass, YR4)
    objs = target.resolve_answers(["Apophis", "2024 YR4"], [str(APOPHIS)], tmp_path, 5.0, 0)
    assert [o["designation"] for o in objs] == ["(99942) Apophis", "2024 YR4"] and objs[1]["file"] is None
    df, _ = named.named_catalog(["Apophis", "2024 YR4"], [str(APOPHIS)], tmp_path)
    assert list(df["designation"]) == ["(99942) Apophis", "2024 YR4"]
    assert len(seen) == 1 and seen[0]["sstr"] == "2024 YR4"
