"""Arithmetic of tests/benchmarks/design_quality.py on constructed reference and run tables (issue 32 point 1;
study 01 section 4.1): the budget filter of the reference's Pareto fronts, recall, lost pairs and rows, dV
gap quantiles, the within-tolerance share, findings, the ephemeris epoch matching and the verdict."""

import importlib.util
import io
import json
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from neoflyby.io import file_sha256

SCRIPT = Path(__file__).resolve().parent / "benchmarks" / "design_quality.py"


@pytest.fixture(scope="module")
def dq():
    spec = importlib.util.spec_from_file_location("design_quality", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod          # dataclasses look their module up while the script runs
    spec.loader.exec_module(mod)
    return mod


def key(des, lp="L1", dep=0, ca=2460000.5):
    return {"designation": des, "ca_tdb_jd": ca, "lpoint": lp, "departure_index": dep}


def front(des, lp, dep, points, ca=2460000.5):
    """Reference rows of one candidate: (dV m/s, TOF days) front points, or [] for found=False."""
    if not points:
        return [{**key(des, lp, dep, ca), "found": False, "dv_total_ms": np.nan, "tof_days": np.nan,
                 "departure_tdb_jd": np.nan}]
    return [{**key(des, lp, dep, ca), "found": True, "dv_total_ms": dv, "tof_days": tof,
             "departure_tdb_jd": ca - tof} for dv, tof in points]


def runrow(des, lp, dep, dv, tof, feasible=True, ca=2460000.5):
    return {**key(des, lp, dep, ca), "feasible": feasible, "dv_total_ms": dv, "tof_days": tof}


@pytest.fixture()
def ref():
    rows = []
    # A L1: two candidates; dep 0 has a short dear design and a long cheap one
    rows += front("A", "L1", 0, [(90.0, 100.0), (70.0, 140.0)])
    rows += front("A", "L1", 1, [(10.0, 120.0)])
    # B L2: one candidate at 50 m/s
    rows += front("B", "L2", 0, [(50.0, 130.0)])
    # C L1: only above an 80 m/s budget
    rows += front("C", "L1", 0, [(95.0, 110.0)])
    # D L1: nothing found; E L2: 20 m/s
    rows += front("D", "L1", 0, [])
    rows += front("E", "L2", 3, [(20.0, 90.0)])
    return pd.DataFrame(rows)


@pytest.fixture()
def run():
    return pd.DataFrame([
        runrow("A", "L1", 0, 70.3, 141.0),     # gap +0.3: within 0.5
        runrow("A", "L1", 1, 11.0, 120.0),     # gap +1.0: outside max(0.5, 0.2)
        runrow("B", "L2", 0, 0.0, 0.0, feasible=False),   # lost: pair B L2 lost
        runrow("C", "L1", 0, 79.0, 100.0),     # run-only at 80 m/s (the reference has 95 only): finding
        runrow("E", "L2", 3, 19.5, 91.0),      # cheaper than the reference by 0.5: finding
        runrow("Z", "L1", 0, 5.0, 50.0),       # not in the sample: ignored
        runrow("D", "L1", 0, 85.0, 100.0),     # feasible flag but above the 80 m/s budget: ignored
    ])


def judged(dq, ref, run, dv=80.0, tof=150.0):
    best = dq.reference_best(ref, dv, tof)
    feas = dq.run_feasible(run, ref[dq.KEY].drop_duplicates(), dv, tof)
    return best, feas, dq.judge(best, feas)


def test_budget_filter_of_the_fronts(dq, ref):
    best = dq.reference_best(ref, 80.0, 150.0).set_index("designation")
    assert sorted(best.index) == ["A", "A", "B", "E"]
    a0 = best[best["departure_index"] == 0].loc["A"]
    assert a0["dv_total_ms"] == 70.0                        # cheapest front point under the budget
    # a 120-day limit leaves only A dep 0's 90 m/s point, above 80 m/s: A dep 0 drops out
    b120 = dq.reference_best(ref, 80.0, 120.0)
    assert set(zip(b120["designation"], b120["departure_index"])) == {("A", 1), ("E", 3)}
    # a 100 m/s budget with 100 days: A dep 0 at 90 m/s, C not (110 d), E at 20
    b100 = dq.reference_best(ref, 100.0, 100.0)
    assert dict(zip(b100["designation"], b100["dv_total_ms"])) == {"A": 90.0, "E": 20.0}


def test_recall_pairs_gaps_findings(dq, ref, run):
    _, feas, j = judged(dq, ref, run)
    assert set(feas["designation"]) == {"A", "C", "E"}      # Z outside the sample, D above the budget, B infeasible
    assert j["n_ref"] == 4 and j["n_both"] == 3
    assert j["recall"] == pytest.approx(0.75)
    assert j["lost_pairs"].to_dict("records") == [{"designation": "B", "lpoint": "L2"}]
    assert list(j["lost_rows"]["designation"]) == ["B"]
    gaps = np.sort(j["both"]["gap_ms"].to_numpy())
    np.testing.assert_allclose(gaps, [-0.5, 0.3, 1.0], atol=1e-9)
    assert j["gap_median"] == pytest.approx(0.3)
    assert j["gap_p95"] == pytest.approx(0.3 + 0.9 * 0.7)   # linear quantile between 0.3 and 1.0
    assert j["gap_max"] == pytest.approx(1.0)
    assert j["within_share"] == pytest.approx(2 / 3)        # -0.5 and +0.3 within, +1.0 not (tolerance 0.5)
    assert list(j["cheaper"]["designation"]) == ["E"]
    assert list(j["run_only"]["designation"]) == ["C"]
    assert j["tof_median"] == pytest.approx(1.0) and j["tof_max_abs"] == pytest.approx(1.0)   # +1, 0, +1 d
    v, why = dq.verdict(j)
    assert v == "FAIL" and len(why) == 4                  # pair lost, recall, share, median gap 0.3 > 0.2


def test_pair_not_lost_while_one_row_survives(dq):
    ref = pd.DataFrame(front("P", "L1", 0, [(30.0, 140.0)]) + front("P", "L1", 1, [(31.0, 140.0)]))
    run = pd.DataFrame([runrow("P", "L1", 1, 31.0, 140.0)])
    _, _, j = judged(dq, ref, run)
    assert j["recall"] == pytest.approx(0.5)
    assert len(j["lost_pairs"]) == 0 and len(j["lost_rows"]) == 1
    # the same designation at the other L-point is another pair
    run2 = pd.DataFrame([runrow("P", "L2", 1, 31.0, 140.0)])
    ref2 = pd.concat([ref, pd.DataFrame(front("P", "L2", 1, [(40.0, 140.0)]))])
    _, _, j2 = judged(dq, ref2, run2.assign(dv_total_ms=40.0))
    assert j2["lost_pairs"].to_dict("records") == [{"designation": "P", "lpoint": "L1"}]


def test_relative_tolerance_and_pass(dq):
    # 100 rows at 50 m/s reference: tolerance max(0.5, 1.0) = 1.0 m/s
    ref = pd.DataFrame([r for i in range(100) for r in front(f"N{i}", "L1", 0, [(50.0, 140.0)])])
    gaps = np.r_[np.zeros(90), np.full(5, 0.9), np.full(5, 1.2)]
    run = pd.DataFrame([runrow(f"N{i}", "L1", 0, 50.0 + g, 140.0) for i, g in enumerate(gaps)])
    _, _, j = judged(dq, ref, run)
    assert j["within_share"] == pytest.approx(0.95)
    assert j["gap_median"] == pytest.approx(0.0)
    assert dq.verdict(j)[0] == "PASS"
    run.loc[89, "dv_total_ms"] = 51.2                        # one more outside: 94 %
    _, _, j = judged(dq, ref, run)
    assert dq.verdict(j)[0] == "FAIL"
    # recall 99/100 passes, 98/100 fails (each candidate its own pair, so one lost row also loses a pair)
    _, _, j = judged(dq, ref, run.assign(dv_total_ms=50.0).iloc[1:])
    assert j["recall"] == pytest.approx(0.99)
    assert dq.verdict(j)[1] == ["1 (designation, lpoint) pair(s) lost"]


def test_no_reference_rows(dq):
    ref = pd.DataFrame(front("D", "L1", 0, []))
    _, _, j = judged(dq, ref, pd.DataFrame([runrow("D", "L1", 0, 10.0, 100.0)]))
    assert j["recall"] is None and dq.verdict(j)[0] == "n/a"
    assert list(j["run_only"]["designation"]) == ["D"]


def test_ephemeris_from_the_reference_cr3bp_epoch(dq):
    ca = 2460000.5
    cr = pd.DataFrame(front("A", "L1", 0, [(90.0, 100.0), (70.0, 140.0)], ca) + front("B", "L1", 0, [(30.0, 120.0)], ca))
    eph = []
    for dep_cr, pts in ((ca - 140.0, [(72.0, 140.0)]), (ca - 100.0, [(60.0, 100.0)])):   # A: two epochs
        for r in front("A", "L1", 0, pts, ca):
            eph.append({**r, "cr3bp_departure_tdb_jd": dep_cr, "cr3bp_source": "reference"})
    eph = pd.DataFrame(eph)                                 # B has no ephemeris problem: not judged
    eph = pd.concat([eph, pd.DataFrame([{**front("B", "L1", 0, [], ca)[0], "cr3bp_departure_tdb_jd": ca - 120.0,
                                         "cr3bp_source": "reference"}])], ignore_index=True)
    best, unjudged = dq.reference_best_ephemeris(eph, cr, 80.0, 150.0)
    # 80 m/s: CR3BP best is the 140-day design, so the ephemeris row is 72 m/s (not the cheaper 60 of the other epoch)
    assert list(best["dv_total_ms"]) == [72.0] and len(unjudged) == 0
    best, _ = dq.reference_best_ephemeris(eph, cr, 100.0, 110.0)
    assert list(best["dv_total_ms"]) == [60.0]             # 110 days: the 100-day CR3BP design's epoch
    cr2 = pd.concat([cr, pd.DataFrame(front("A", "L1", 0, [(50.0, 145.0)], ca))], ignore_index=True)
    best, unjudged = dq.reference_best_ephemeris(eph, cr2, 80.0, 150.0)
    assert best.empty and list(unjudged["designation"]) == ["A"]   # no ephemeris problem at that epoch


def _write(path, df, config):
    t = pa.Table.from_pandas(df, preserve_index=False)
    t = t.replace_schema_metadata({**(t.schema.metadata or {}),
                                   b"neoflyby": json.dumps({"config": config}).encode()})
    path.parent.mkdir(parents=True, exist_ok=True)
    pq.write_table(t, path)


def _reference_and_run(tmp_path, ref, run):
    """A reference folder holding ``ref`` as its CR3BP table and a run's results/ holding ``run`` as its CR3BP
    rows, searched at 100 m/s and 150 d (their provenance); returns the reference folder."""
    refdir = tmp_path / "reference"
    refdir.mkdir()
    ref.to_parquet(refdir / "cr3bp.parquet")
    _write(tmp_path / "run" / "results" / "impulsive" / "cr3bp.parquet", run,
           {"settings": {"dv_max_ms": 100.0, "tof_max_days": 150.0}})
    return refdir


def test_main_reads_budget_from_provenance(dq, tmp_path, ref, run):
    refdir = _reference_and_run(tmp_path, ref, run)
    out = io.StringIO()
    v = dq.evaluate(tmp_path / "run" / "results", refdir, ["cr3bp"], out=out)
    text = out.getvalue()
    assert "budget 100 m/s, TOF 150 d, from provenance" in text
    assert "C L1 dep 0" in text                            # at 100 m/s C is feasible in both (79 vs 95: a finding)
    assert v == {"cr3bp": "FAIL"}
    out = io.StringIO()
    dq.evaluate(tmp_path / "run" / "results", refdir, ["cr3bp"], dv_max=80.0, tof_max=150.0, out=out)
    assert "recall 3/4 = 75.0 %" in out.getvalue()
    assert dq.main([str(tmp_path / "nowhere" / "results"), "--reference", str(refdir)]) == 2
    (tmp_path / "run" / "results" / "impulsive" / "cr3bp.parquet").write_bytes(b"not parquet")
    out = io.StringIO()
    assert dq.evaluate(tmp_path / "run" / "results", refdir, ["cr3bp"], out=out) == {"cr3bp": "unreadable"}
    assert "cr3bp.parquet: unreadable Parquet" in out.getvalue()
    assert dq.main([str(tmp_path / "run" / "results"), "--reference", str(refdir)]) == 2


def test_reference_is_checked_against_its_manifest(dq, tmp_path, ref, run):
    """A frozen reference's files are checked against MANIFEST.json before anything is judged: a changed
    byte or a missing listed file is refused with the file named (exit 2); no manifest is said to be a
    provisional freeze."""
    refdir = _reference_and_run(tmp_path, ref, run)
    out = io.StringIO()
    dq.evaluate(tmp_path / "run" / "results", refdir, ["cr3bp"], out=out)
    assert "no MANIFEST.json (a provisional freeze" in out.getvalue()
    f = refdir / "cr3bp.parquet"
    (refdir / "MANIFEST.json").write_text(json.dumps({"frozen_utc": "2026-12-25T00:00:00Z", "files": {
        "cr3bp.parquet": {"sha256": file_sha256(f), "rows": len(ref)}}}))
    out = io.StringIO()
    assert dq.evaluate(tmp_path / "run" / "results", refdir, ["cr3bp"], out=out) == {"cr3bp": "FAIL"}
    assert "frozen 2026-12-25T00:00:00Z, 1 files checked" in out.getvalue()
    ref.to_parquet(refdir / "ephemeris.parquet")          # a judged table the manifest does not list
    with pytest.raises(dq.InputError, match=r"\['ephemeris.parquet'\] lie beside .* but are not in it"):
        dq.evaluate(tmp_path / "run" / "results", refdir, ["cr3bp"], out=io.StringIO())
    (refdir / "ephemeris.parquet").unlink()
    data = bytearray(f.read_bytes())
    data[len(data) // 2] ^= 1
    f.write_bytes(bytes(data))
    with pytest.raises(dq.InputError, match="cr3bp.parquet: sha256 differs"):
        dq.evaluate(tmp_path / "run" / "results", refdir, ["cr3bp"], out=io.StringIO())
    assert dq.main([str(tmp_path / "run" / "results"), "--reference", str(refdir)]) == 2
    f.unlink()
    with pytest.raises(dq.InputError, match="listed in .*MANIFEST.json but missing"):
        dq.evaluate(tmp_path / "run" / "results", refdir, ["cr3bp"], out=io.StringIO())


def test_the_committed_reference_matches_its_manifest(dq):
    """The frozen reference in the repository (tests/benchmarks/reference) is the one its MANIFEST.json
    records: every listed file there with its sha256 and row count."""
    refdir = SCRIPT.parent / "reference"
    m = json.loads((refdir / "MANIFEST.json").read_text())
    assert {"cr3bp.parquet", "ephemeris.parquet", "low_thrust_cr3bp.parquet"} <= set(m["files"])
    assert "files checked" in dq.reference_identity(refdir)
    for name, rec in m["files"].items():
        assert pq.read_metadata(refdir / name).num_rows == rec["rows"], name


def test_budget_keys_of_both_provenance_layouts(dq):
    st = dq.STAGES[0]
    assert dq.config_value({"settings": {"dv_max_ms": 80}}, "dv_max_ms") == 80
    # a table selected from the search rows: the budget at the top, the search's settings below
    sel = {"dv_max_ms": 90, "tof_max_days": 120, "search": {"settings": {"dv_max_ms": 80, "tof_max_days": 150}}}
    assert dq.config_value(sel, "dv_max_ms") == 90 and dq.config_value(sel, "tof_max_days") == 120
    assert dq.config_value({"search": {"settings": {"dv_max_ms": 70}}}, "dv_max_ms") == 70
    assert dq.config_value({}, "dv_max_ms") is None and st.dv_key == "dv_max_ms"


@pytest.fixture(scope="module")
def dr():
    path = SCRIPT.parent / "design_reference.py"
    spec = importlib.util.spec_from_file_location("design_reference", path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod


def test_reference_front_and_reading_off_a_budget(dr):
    dv = np.array([90.0, 70.0, 70.0005, 75.0, 10.0, 12.0])
    tof = np.array([100.0, 140.0, 139.0, 145.0, 149.0, 120.0])
    # sorted by TOF: 100 (90) keep, 120 (12) keep, 139 (70.0005) dominated by 12, 140, 145 dominated, 149 (10) keep
    assert list(dr.pareto_mask(dv, tof)) == [True, False, False, False, True, True]
    f = pd.DataFrame([{**key("A"), "found": True, "dv_total_ms": d, "tof_days": t}
                      for d, t, k in zip(dv, tof, dr.pareto_mask(dv, tof)) if k])
    assert dr.best_under(f, 80.0, 150.0)["dv_total_ms"].tolist() == [10.0]
    assert dr.best_under(f, 80.0, 130.0)["dv_total_ms"].tolist() == [12.0]
    assert dr.best_under(f, 80.0, 110.0).empty                  # only the 90 m/s design is that fast


def test_sample_takes_whole_pairs_and_every_stratum(dr):
    cands = pd.DataFrame([key(d, lp, i) for d in ("F", "G", "H", "J") for lp in ("L1", "L2") for i in range(9)])
    cr = cands.assign(feasible=False, dv_total_ms=np.nan, tof_days=np.nan)
    cr.loc[(cr["designation"] == "F") & (cr["lpoint"] == "L1") & (cr["departure_index"] == 4),
           ["feasible", "dv_total_ms", "tof_days"]] = [True, 12.0, 100.0]
    reach = cands.assign(screened=cands["departure_index"] % 3 == 0, reach_ratio=1.0)
    s = dr.build_sample(cands, cr, reach, seed=1, n_infeasible=20, min_total=30)
    pair = s[s["stratum"] == "feasible pair"]
    assert len(pair) == 9 and set(pair["designation"]) == {"F"} and set(pair["lpoint"]) == {"L1"}
    rest = s[s["stratum"] != "feasible pair"]
    assert len(rest) == 21                                      # enough for 30 in all
    assert set(rest["stratum"]) == {"infeasible L1 screened", "infeasible L1 searched", "infeasible L2 screened",
                                    "infeasible L2 searched"}
    assert not s.duplicated(dr.KEY).any()
    assert s.equals(dr.build_sample(cands, cr, reach, seed=1, n_infeasible=20, min_total=30))   # seeded


def test_findings_are_run_rows_the_front_does_not_match(dr):
    """design_reference.finding_rows: a run row is a finding when no reference design of the same problem is
    at most 0.01 m/s dearer and no longer (a front extension at a shorter TOF counts; an equal or dominated
    row does not); ephemeris rows match a reference problem by departure epoch, and a cheaper row at an
    epoch the reference did not solve is counted, not adopted; rows of candidates outside the sample and
    infeasible or above-ceiling rows are ignored; ceiling_feasible (a design above the budget) is read
    where present; low-thrust rows are compared by dV alone."""
    ref = pd.DataFrame(front("A", "L1", 0, [(10.0, 140.0), (30.0, 100.0)]) + front("B", "L2", 1, []))
    run = pd.DataFrame([
        runrow("A", "L1", 0, 10.005, 140.0),     # matched within 0.01 m/s: not a finding
        runrow("A", "L1", 0, 10.0, 120.0),       # as cheap, 20 d shorter: extends the front
        runrow("A", "L1", 0, 35.0, 100.0),       # dominated by (30, 100)
        runrow("B", "L2", 1, 50.0, 130.0),       # the reference found nothing: a finding
        runrow("B", "L2", 1, 5.0, 130.0, feasible=False),
        runrow("B", "L2", 1, 120.0, 130.0),      # above the 100 m/s ceiling
        runrow("Z", "L1", 0, 1.0, 50.0),         # not a sampled candidate
    ])
    rows, other = dr.finding_rows(run, ref, "cr3bp", 0.01)
    assert sorted(zip(rows["designation"], rows["dv_total_ms"], rows["tof_days"])) == [("A", 10.0, 120.0),
                                                                                        ("B", 50.0, 130.0)]
    assert other == 0
    # the ephemeris model: one reference problem of A at departure epoch ca - 140
    eref = ref[ref["designation"] == "A"].assign(cr3bp_departure_tdb_jd=2460000.5 - 140.0, cr3bp_tof_days=140.0,
                                                 cr3bp_dv_total_ms=9.0, cr3bp_source="reference")
    erun = pd.DataFrame([
        {**runrow("A", "L1", 0, 8.0, 140.0), "departure_tdb_jd": 2460000.5 - 140.0},   # same problem, cheaper
        {**runrow("A", "L1", 0, 7.0, 139.0), "departure_tdb_jd": 2460000.5 - 139.0},   # another epoch
    ])
    rows, other = dr.finding_rows(erun, eref, "ephemeris", 0.01)
    assert rows["dv_total_ms"].tolist() == [8.0] and other == 1
    assert rows["cr3bp_tof_days"].tolist() == [140.0] and rows["cr3bp_source"].tolist() == ["reference"]
    # a stage that searches to a ceiling: a design above the budget is ceiling_feasible, not feasible, and is
    # a finding all the same (2011 LJ19 L2 dep. 4 at 98.94 m/s, issue 33)
    crun = pd.DataFrame([{**runrow("B", "L2", 1, 95.0, 130.0, feasible=False), "ceiling_feasible": True},
                         {**runrow("B", "L2", 1, 5.0, 130.0, feasible=False), "ceiling_feasible": False}])
    rows, _ = dr.finding_rows(crun, ref, "cr3bp", 0.01)
    assert rows["dv_total_ms"].tolist() == [95.0]
    # low thrust: one design per problem, its TOF the guess's: only the dV is compared (a dearer row at a
    # shorter TOF is no finding; a cheaper one at a longer TOF is)
    lref = pd.DataFrame(front("A", "L1", 0, [(10.0, 120.0)]))
    lrun = pd.DataFrame([runrow("A", "L1", 0, 10.5, 100.0), runrow("A", "L1", 0, 9.5, 140.0)])
    rows, _ = dr.finding_rows(lrun, lref, "low_thrust_cr3bp", 0.01)
    assert rows["dv_total_ms"].tolist() == [9.5]
    assert dr.finding_rows(lrun, lref, "cr3bp", 0.01)[0]["dv_total_ms"].tolist() == [10.5, 9.5]
    # the low-thrust ephemeris model: fixed-epoch problems, matched by departure epoch like the impulsive ones
    erun = pd.DataFrame([{**runrow("A", "L1", 0, 9.5, 140.0), "departure_tdb_jd": 2460000.5 - 120.0},
                         {**runrow("A", "L1", 0, 9.0, 140.0), "departure_tdb_jd": 2460000.5 - 140.0}])
    rows, other = dr.finding_rows(erun, lref, "low_thrust_ephemeris", 0.01)
    assert rows["dv_total_ms"].tolist() == [9.5] and other == 1
