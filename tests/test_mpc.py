"""MPC parser: unpacking, whole-catalogue parse, and bad records counted with file/line/reason."""
import pytest
from conftest import catalog_path

from neoflyby.catalog.mpc import CatalogError, find_asteroid, parse_catalog, parse_record
from neoflyby.catalog.packed import PackedFormatError, unpack_epoch, unpack_number, unpack_provisional


def test_unpacking():
    assert unpack_number("00433") == 433
    assert unpack_number("A0345") == 100345
    assert unpack_number("a0000") == 360000
    assert unpack_number("~0000") == 620000
    assert unpack_provisional("K11G00A") == "2011 GA"
    assert unpack_provisional("J97X11F") == "1997 XF11"
    assert unpack_provisional("K12XB2F") == "2012 XF112"
    assert unpack_provisional("PLS2040") == "2040 P-L"
    assert unpack_epoch("K1972") == (2019, 7, 2)
    assert unpack_epoch("J9611") == (1996, 1, 1)
    assert unpack_epoch("K19CV") == (2019, 12, 31)
    with pytest.raises(PackedFormatError, match="unknown century"):
        unpack_epoch("X1972")
    with pytest.raises(PackedFormatError, match="month"):
        unpack_epoch("K19D1")


def test_whole_catalogue(catalog):
    assert len(catalog) == 20060
    apo = find_asteroid(catalog, "99942")
    assert apo["designation"] == "(99942) Apophis" and apo["name"] == "Apophis"
    xf11 = find_asteroid(catalog, "1997 XF11")
    assert xf11["number"] == 35396 and xf11["n_opp"] == 15 and xf11["first_year"] == 1990
    ga = find_asteroid(catalog, "2011 GA")
    assert ga["packed"] == "K11G00A" and ga["provisional"] == "2011 GA"
    xc = find_asteroid(catalog, "2017 XC62")
    assert xc["arc_days"] == 176 and bool(xc["arc_days_exact"])
    assert abs(apo["epoch_tt_jd"] - 2458666.5) < 1e-9
    assert abs(apo["epoch_tdb_jd"] - apo["epoch_tt_jd"]) < 2e-8  # TDB-TT < 2 ms


def _real_lines(n=6):
    with open(catalog_path()) as f:
        return [next(f) for _ in range(n)]


def test_bad_records_are_counted_with_line_and_reason(tmp_path):
    lines = _real_lines(6)
    lines[1] = lines[1][:120] + "\n"                                  # truncated
    lines[3] = lines[3][:70] + "0.2x27385" + lines[3][79:]            # letters in e
    lines[4] = lines[4][:20] + "X1972" + lines[4][25:]                # unknown packed epoch
    p = tmp_path / "bad.txt"
    p.write_text("".join(lines))
    df, bad = parse_catalog(p, max_bad_fraction=0.6)
    assert len(df) == 3 and len(bad) == 3
    by_line = {b.line_no: b for b in bad}
    assert set(by_line) == {2, 4, 5}
    assert "truncated" in by_line[2].reason
    assert "field e (columns 71-79)" in by_line[4].reason and "0.2x27385" in by_line[4].reason
    assert "unknown century letter 'X'" in by_line[5].reason
    assert str(p) in str(by_line[2])
    with pytest.raises(CatalogError, match="3 of 6 records are malformed"):
        parse_catalog(p, max_bad_fraction=0.01)


def test_missing_file_names_the_path(tmp_path):
    with pytest.raises(FileNotFoundError, match="nope.txt"):
        parse_catalog(tmp_path / "nope.txt")


def test_record_fields():
    rec = parse_record(_real_lines(1)[0])
    assert rec["designation"] == "(433) Eros" and rec["number"] == 433 and rec["U"] == "0"
    assert rec["n_obs"] == 8406 and rec["n_opp"] == 52 and rec["rms_arcsec"] == 0.69
