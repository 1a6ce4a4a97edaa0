"""MPC parser: unpacking, whole-catalogue parse, and bad records counted with file/line/reason."""
import numpy as np
import pytest
from conftest import catalog_path

from neoflyby.ingest.mpc import CatalogError, find_asteroid, parse_catalog, parse_record, take_every
from neoflyby.ingest.packed import PackedFormatError, unpack_epoch, unpack_number, unpack_provisional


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


def _sample_lines(n, seed):
    with open(catalog_path()) as f:
        lines = [ln.rstrip("\n") for ln in f]
    idx = np.random.default_rng(seed).choice(len(lines), n, replace=False)
    return [lines[i] for i in idx]


def test_fuzz_every_visible_mutation_is_rejected_with_a_reason():
    """12,000 seeded mutations (10 operators: hostile characters and tokens in numeric fields, non-ASCII bytes,
    deleted / inserted characters, truncation, out-of-range values, a broken Kepler relation, a designation
    that disagrees with its packed form, a filled separator) of 1,200 real records: each one is rejected with a
    reason code, or - when the mutation rebuilt the original text - parses to the original's values.
    The in-grammar digit changes no check can see are measured by tests/benchmarks/fuzz_mpc.py."""
    from mpc_mutations import same_values, visible

    from neoflyby.ingest.mpc import RecordError

    rng = np.random.default_rng(20190702)
    wrong, rejected, same = [], 0, 0
    for line in _sample_lines(1200, 7):
        ref = parse_record(line)
        for _ in range(10):
            op, mut = visible(line, rng)
            try:
                rec = parse_record(mut)
            except RecordError as exc:
                assert exc.code and str(exc)
                rejected += 1
                continue
            except PackedFormatError:
                rejected += 1
                continue
            if same_values(rec, ref):
                same += 1
            else:
                wrong.append((op, line, mut))
    assert rejected + same + len(wrong) == 12000
    assert not wrong, f"{len(wrong)} accepted with wrong values, e.g. {wrong[:3]}"
    assert rejected > 11000


def test_strict_grammar_ranges_kepler_and_designation(tmp_path):
    """Hand-made records, each naming its check: the values Python's float() would accept are rejected."""
    from neoflyby.ingest.mpc import RecordError

    eros = _real_lines(1)[0].rstrip("\n")

    def put(line, a, b, txt):
        return line[: a - 1] + txt.rjust(b - a + 1) + line[b:]

    cases = {
        "number": [put(eros, 9, 13, "nan"), put(eros, 9, 13, "inf"), put(eros, 71, 79, "2.2e-01"),
                   put(eros, 93, 103, "1_4.581823"), put(eros, 27, 35, "84.1 7190")],
        "range": [put(eros, 9, 13, "24.76").replace("24.76", "94.76"), put(eros, 38, 46, "721.00000"),
                  put(eros, 118, 122, "0"), put(eros, 71, 79, "1.0000000")],
        "kepler": [put(eros, 93, 103, "1.4681823")],
        "designation": [put(eros, 1, 7, "00434  ")],
        "length": [eros[:194], eros + " "],
        "non-ascii": [eros[:180] + "\xe9" + eros[181:]],
        "columns": [eros[:35] + "1" + eros[36:]],
    }
    for code, lines in cases.items():
        for ln in lines:
            with pytest.raises(RecordError) as e:
                parse_record(ln)
            assert e.value.code == code, (code, ln, e.value.code, str(e.value))


def test_header_cannot_swallow_records_and_duplicates_are_counted_first(tmp_path):
    lines = [ln.rstrip("\n") for ln in _real_lines(40)]
    p = tmp_path / "dashes.txt"
    p.write_text("\n".join(lines[:20] + ["-" * 60] + lines[20:]) + "\n")
    info = {}
    df, bad = parse_catalog(p, max_bad_fraction=0.05, info=info)
    assert len(df) == 40 and info["header_lines"] == 0 and [b.line_no for b in bad] == [21]
    # a real MPCORB header (text, then dashes) is skipped and counted
    p.write_text("\n".join(["MINOR PLANET CENTER ORBIT DATABASE", "Des'n     H     G   Epoch ...", "-" * 160]
                           + lines) + "\n")
    df, bad = parse_catalog(p, max_bad_fraction=0.0, info=info)
    assert len(df) == 40 and not bad and info["header_lines"] == 3
    # 10 % corrupted duplicates: every copy rejected and named, before the bad-fraction test
    dup = lines + [ln[:27] + "1" + ln[28:] for ln in lines[:4]]
    p.write_text("\n".join(dup) + "\n")
    with pytest.raises(CatalogError, match="8 of 44"):
        parse_catalog(p, max_bad_fraction=0.01)
    df, bad = parse_catalog(p, max_bad_fraction=0.5)
    assert len(df) == 36 and {b.code for b in bad} == {"duplicate"}
    assert "also on line(s) 41" in [str(b) for b in bad if b.line_no == 1][0]


def test_bad_fraction_must_be_a_number_in_0_1_and_binary_files_fail_cleanly(tmp_path):
    p = tmp_path / "one.txt"
    p.write_text(_real_lines(1)[0])
    for v in (float("nan"), float("inf"), -0.1, 1.5, "0.1"):
        with pytest.raises(ValueError, match="catalog.max_bad_fraction"):
            parse_catalog(p, max_bad_fraction=v)
    b = tmp_path / "binary.bin"
    b.write_bytes(bytes(range(256)) * 40)
    with pytest.raises(CatalogError, match="malformed"):
        parse_catalog(b, max_bad_fraction=1.0)
    with pytest.raises(FileNotFoundError, match="data.catalog_path"):
        parse_catalog(tmp_path / "nope.txt")


def test_catalog_stride_keeps_every_kth_record_in_file_order(catalog):
    """catalog.stride: rows 0, k, 2k, ... of the parsed file (the count is ceil(n / k)); 1 keeps all; a
    stride below 1 or not an integer is refused by name."""
    n = len(catalog)
    for k in (1, 2, 4, 7):
        t = take_every(catalog, k)
        assert len(t) == -(-n // k)
        assert list(t["designation"]) == list(catalog["designation"].iloc[::k])
    assert take_every(catalog, 4)["designation"].iloc[1] == catalog["designation"].iloc[4]
    for bad in (0, -2, 2.5):
        with pytest.raises(ValueError, match="catalog.stride"):
            take_every(catalog, bad)
