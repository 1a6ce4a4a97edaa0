"""CLI: propagate agrees with the library; info reports the ephemeris; bad input exits 2."""
import json
import subprocess
import sys

import numpy as np

from neoflyby.cli import main
from neoflyby.ephem import de421


def test_propagate_matches_de421_earth_roughly(capsys):
    # Earth's DE421 state as a test particle for 30 days: the Moon's pull keeps it within ~1e3 km
    s0 = de421.helio_ecl_state(399, 0.0)
    assert main(["propagate", "--epoch-tdb-jd", "2451545.0", "--state", *map(str, s0), "--to-tdb-jd", "2451575.0",
                 "--bodies", "mercury", "venus", "moon", "mars", "jupiter", "saturn", "uranus", "neptune"]) == 0
    out = json.loads(capsys.readouterr().out)
    ref = de421.helio_ecl_state(399, 30 * 86400.0)
    assert np.linalg.norm(np.array(out["state"][:3]) - ref[:3]) < 2000.0
    assert out["frame"] == "ECLIPJ2000"


def test_info_and_bad_body():
    r = subprocess.run([sys.executable, "-m", "neoflyby.cli", "info"], capture_output=True, text=True)
    info = json.loads(r.stdout)
    assert info["ephemeris"]["coverage_utc"][0].startswith("1899") and info["data_sources"]["ingest.source"]
    r = subprocess.run([sys.executable, "-m", "neoflyby.cli", "propagate", "--epoch-tdb-jd", "2451545", "--state",
                        "1e8", "0", "0", "0", "30", "0", "--to-tdb-jd", "2451546", "--bodies", "vulcan"],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "unknown perturbing body 'vulcan'" in r.stderr


BAD_INPUTS = [
    (["propagate", "--epoch-tdb-jd", "2451545", "--state", "0", "0", "0", "0", "0", "0", "--to-tdb-jd", "2451546"],
     "--state"),
    (["propagate", "--epoch-tdb-jd", "nan", "--state", "1e8", "0", "0", "0", "30", "0", "--to-tdb-jd", "2451546"],
     "--epoch-tdb-jd"),
    (["propagate", "--epoch-tdb-jd", "2451545", "--state", "1e8", "0", "0", "0", "30", "0", "--to-tdb-jd", "2500000"],
     "--to-tdb-jd"),
    (["propagate", "--epoch-tdb-jd", "2451545", "--state", "1e8", "0", "0", "0", "inf", "0", "--to-tdb-jd",
      "2451546"], "--state"),
    (["navigate", "--asteroid", "Apophis", "--lpoint", "L2", "--runs", "0"], "--runs"),
    (["navigate", "--asteroid", "Apophis", "--lpoint", "L2", "--vlim", "nan"], "--vlim"),
    (["moid", "--elements", "1.0", "nan", "0", "0", "102.9", "--elements", "0.92", "0.19", "3.3", "204", "126"],
     "--elements"),
    (["moid", "--elements", "1.0", "1.2", "0", "0", "102.9", "--elements", "0.92", "0.19", "3.3", "204", "126"],
     "--elements"),
    (["moid", "--elements", "-1.0", "0.1", "0", "0", "102.9", "--elements", "0.92", "0.19", "3.3", "204", "126"],
     "--elements"),
    (["halo", "--lpoint", "L1", "--az-km", "0"], "--az-km"),
    (["halo", "--lpoint", "L1", "--az-km", "5e7"], "--az-km"),
    (["design", "--asteroid", "Apophis", "--lpoint", "L2", "--departure", "-1"], "--departure"),
    (["design", "--asteroid", "No Such Rock", "--lpoint", "L2", "--departure", "1"], "--asteroid"),
]


def test_bad_arguments_give_one_line_naming_the_argument_and_exit_2(capsys):
    """Each case is refused before any computation: exit 2, nothing on stdout, one stderr line naming it."""
    for argv, name in BAD_INPUTS:
        try:
            rc = main(argv)
        except SystemExit as exc:   # argparse's own refusals
            rc = exc.code
        cap = capsys.readouterr()
        lines = [ln for ln in cap.err.splitlines() if ln.strip()]
        assert rc == 2 and not cap.out, (argv, rc, cap.out)
        assert len(lines) == 1 and name in lines[0] and "Traceback" not in cap.err, (argv, cap.err)


def test_json_output_is_strict_with_non_finite_values_named():
    import io

    from neoflyby.cli import dump_json

    buf = io.StringIO()
    dump_json({"moid_au": float("nan"), "x": [1.0, float("inf")], "ok": 2.0}, buf)
    d = json.loads(buf.getvalue(), parse_constant=lambda c: (_ for _ in ()).throw(ValueError(c)))
    assert d["moid_au"] is None and d["x"] == [1.0, None] and d["ok"] == 2.0
    assert d["non_finite"]["fields"] == ["moid_au", "x[1]"]


def _write_run(root, frame, artifact="scratch/table.parquet"):
    """A one-table run under a name the artifact registry does not know (its contract does not apply)."""
    from neoflyby.io import provenance, write_parquet

    write_parquet(frame, root / artifact, provenance("scratch_table", {}, {}, {}))


def test_diff_refuses_what_is_not_a_run_with_exit_2(tmp_path, capsys):
    import pandas as pd

    run = tmp_path / "run"
    _write_run(run, pd.DataFrame({"designation": ["a"], "x": [1.0], "sim_wall_s": [3.0]}))
    empty = tmp_path / "empty"
    empty.mkdir()
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    pd.DataFrame({"a": [1]}).to_parquet(foreign / "x.parquet")
    wrong = tmp_path / "wrong.json"
    wrong.write_text('{"a": 1}')
    tol = tmp_path / "tol.yaml"
    tol.write_text("default: {abs: abc}\n")
    cases = [([str(empty), str(run)], "no Parquet artifacts"), ([str(foreign), str(run)], "not a neoflyby artifact"),
             ([str(wrong), str(run)], "not a neoflyby summary"),
             ([str(run), str(run), "--tolerances", str(tol)], "'default.abs'"),
             ([str(run), "--write-summary", str(tmp_path)], "is a directory")]
    for args, text in cases:
        assert main(["diff", *args]) == 2, args
        err = capsys.readouterr().err
        assert text in err and len(err.strip().splitlines()) == 1, (args, err)
    # wall-clock columns (*_wall_s) never count, without any tolerance file
    other = tmp_path / "other"
    _write_run(other, pd.DataFrame({"designation": ["a"], "x": [1.0], "sim_wall_s": [99.0]}))
    assert main(["diff", str(run), str(other)]) == 0
