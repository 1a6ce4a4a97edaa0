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


J2000_UTC = "2000-01-01T11:58:55.816"     # J2000.0 = TDB JD 2451545.0 (TT - UTC = 64.184 s; TDB - TT < 2 ms)


def test_negative_numbers_in_scientific_notation_and_iso_utc_epochs(capsys):
    """A state with -2.6e7 parses (argparse alone reads it as an option), and an ISO UTC epoch is the same
    instant as its TDB Julian date: J2000.0's UTC calendar time against JD 2451545.0, to 2 ms (TDB - TT)."""
    st = ["-2.6e7", "1.45e8", "0", "-29.8", "-5.3", "0"]
    assert main(["propagate", "--state", *st, "--epoch-tdb-jd", "2451545.0", "--to", "2451555.0"]) == 0
    by_jd = json.loads(capsys.readouterr().out)
    assert main(["propagate", "--state", *st, "--epoch", J2000_UTC, "--to", "2451555.0", "--scale", "tdb"]) == 0
    assert "not a valid" not in capsys.readouterr().err
    assert main(["propagate", "--state", *st, "--epoch", J2000_UTC, "--to", "2451555.0"]) == 0
    by_utc = json.loads(capsys.readouterr().out)
    assert abs(by_utc["from_epoch_tdb_jd"] - 2451545.0) * 86400 < 2e-3
    assert np.allclose(by_utc["state"], by_jd["state"], rtol=0, atol=1e-3 * 30)   # km; 30 km/s x 1 ms
    assert by_jd["state"][0] < 0 and by_jd["units"]["state"].startswith("km")
    assert by_utc["from_epoch_utc"].startswith("2000-01-01T11:58:55.8")
    # a UTC Julian date differs from the TDB one by 64.184 s
    assert main(["propagate", "--state", *st, "--epoch", "2451545.0", "--to", "2451555.0", "--scale", "utc"]) == 0
    assert abs((json.loads(capsys.readouterr().out)["from_epoch_tdb_jd"] - 2451545.0) * 86400 - 64.184) < 2e-3


CONVENTION_CASES = [
    (["propagate", "--state", "1e8", "0", "0", "0", "30", "0", "--epoch", "tomorrow", "--to", "2451546"], "--epoch"),
    (["propagate", "--state", "1e8", "0", "0", "0", "30", "0", "--epoch", "2029-13-01", "--to", "2451546"],
     "not a valid calendar date"),
    (["propagate", "--state", "1e8", "0", "0", "0", "30", "0", "--epoch", "2060-01-01", "--to", "2451546"],
     "outside the DE421"),
    (["propagate", "--state", "1e8", "0", "0", "0", "30", "0", "--epoch-tdb-jd", "2451545", "--to", "2451546",
      "--scale", "utc"], "--epoch-tdb-jd"),
    (["propagate", "--state", "1e8", "0", "0", "0", "30", "0", "--epoch-tdb-jd", "2029-04-13", "--to",
      "2451546"], "is not a Julian date"),
    (["show", "  "], "empty name"),
    (["flybys", "--asteroid", ""], "empty name"),
]


def test_convention_refusals_are_one_line(capsys):
    for argv, text in CONVENTION_CASES:
        try:
            rc = main(argv)
        except SystemExit as exc:
            rc = exc.code
        cap = capsys.readouterr()
        lines = [ln for ln in cap.err.splitlines() if ln.strip()]
        assert rc == 2 and not cap.out and len(lines) == 1 and text in lines[0], (argv, cap.err)


def _walk(parser, prog="neoflyby"):
    import argparse

    yield prog, parser
    for act in parser._actions:
        if isinstance(act, argparse._SubParsersAction):
            for name, sub in act.choices.items():
                yield from _walk(sub, f"{prog} {name}")


def test_every_option_has_help_and_shows_its_default():
    """Every option of every command has help text; a non-trivial default is shown in it."""
    from neoflyby.cli import build_parser

    missing = []
    for prog, parser in _walk(build_parser()):
        for act in parser._actions:
            if act.option_strings and not (act.help or "").strip():
                missing.append(f"{prog} {'/'.join(act.option_strings)}")
        text = " ".join(parser.format_help().split())
        assert "``" not in parser.format_help().splitlines()[0], prog
        if prog == "neoflyby navigate":
            assert "(default: 1000)" in text and "(default: results)" in text
    assert not missing, missing
    assert build_parser().description == "neoflyby command line: thin wrappers over the package."


def test_version_and_diagnose_listing(capsys):
    import pkgutil

    from neoflyby import __version__, diagnostics

    try:
        main(["--version"])
    except SystemExit as exc:
        assert exc.code == 0
    assert capsys.readouterr().out.strip() == f"neoflyby {__version__}"
    assert main(["diagnose"]) == 0
    listed = [ln.split()[0] for ln in capsys.readouterr().out.splitlines() if ln.strip()]
    mods = sorted(m.name for m in pkgutil.iter_modules(diagnostics.__path__) if not m.name.startswith("_"))
    assert listed == mods and len(mods) >= 17
    assert main(["diagnose", "no_such_diagnosis"]) == 2
    assert "known: cad_crosscheck" in capsys.readouterr().err
    # a diagnosis runs with its own arguments; --help exits 0 and names the command
    assert main(["diagnose", "ranging_reach", "--help"]) == 0
    assert capsys.readouterr().out.startswith("usage: neoflyby diagnose ranging_reach")


def test_resume_refuses_a_directory_without_the_project(tmp_path, capsys):
    assert main(["resume", "--directory", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(tmp_path) in err[0] and "no Snakefile" in err[0]
    assert main(["resume", "--directory", str(tmp_path / "nope")]) == 2
    assert "no such directory" in capsys.readouterr().err


def test_live_mode_without_astroquery_names_the_extra(monkeypatch):
    """astroquery is the live extra: without it the live clients stop with one message naming the extra."""
    import pytest

    from neoflyby.ingest.raw_cache import LiveSourceError, astroquery_module

    monkeypatch.setitem(sys.modules, "astroquery.jplsbdb", None)      # an import of it raises ImportError
    with pytest.raises(LiveSourceError, match=r"install the live extra: pip install -e '\.\[live\]'"):
        astroquery_module("jplsbdb")
