"""Strict parser of the MPC fixed-column orbit format (MPCORB / NEA.txt).

Column layout: ``../shared/data/README.md`` (the MPC's MPCORB documentation).
Every record becomes one row with all fields; packed numbers, provisional
designations and epochs are unpacked. Epochs are TT calendar dates (0h TT);
the artifact stores both TT and TDB Julian dates. Elements: heliocentric,
ecliptic and equinox J2000, degrees and au.

A record is accepted only when every check below holds; otherwise it becomes a
:class:`BadRecord` (file, 1-based line number, reason code, reason) - never
dropped silently. The caller logs the reasons by count and stores the count
in the artifact metadata.

* ``length``: exactly 202 characters (a line cut anywhere, even after the
  designation, loses fields).
* ``non-ascii``: printable ASCII only (bytes 0x20-0x7E).
* ``columns``: the blank separator columns of the format are blank (a
  shifted field is caught here rather than read as another number).
* ``number``: the fixed-column number grammar - a real field is spaces, a
  sign only where the format has one (H, G), at least one digit, the
  decimal point in the format's own column (MPCORB never moves it), at least
  one digit, then spaces; an integer field is spaces then digits. ``nan``,
  ``inf``, exponents, underscores and embedded blanks are not numbers.
* ``range``: -2 <= H <= 35, -1 <= G <= 1.5, 0 <= M, omega, Omega < 360,
  0 <= i <= 180 deg, 0 <= e < 1 (elliptic orbits only: the pipeline
  propagates elements as ellipses), 0 < a < 10,000 au, n > 0 deg/day,
  rms > 0 arcsec, n_obs >= 1, n_opp >= 1, arc >= 0 days, first year <=
  last year (1801...epoch year), a last-observation date not after the epoch
  year's end and in the arc's last year, single-opposition arcs only with
  n_opp = 1, at most one opposition more than the arc's years.
* ``kepler``: the mean motion and the semi-major axis agree,
  |k a^-1.5 / n - 1| <= ``KEPLER_RTOL`` (1e-4; k = 0.01720209895 rad/day,
  Gauss; the July 2019 file agrees to 2.4e-5 at worst, 7e-8 for 99 %).
* ``designation``: the packed columns 1-7 and the readable designation
  (columns 167-194) name the same object: ``(N)`` for a packed number N,
  the unpacked provisional designation itself for an unnumbered object.
* ``packed``: a packed number, provisional designation or epoch that does
  not decode (see :mod:`.packed`).
* ``duplicate``: a designation on more than one line - every copy is
  rejected (which one is right cannot be told) and named with the others'
  lines; duplicates count in the bad fraction.

An optional MPCORB header (lines up to a line of dashes within the first 60
lines) is skipped only when no line before the dashes is a valid record, so
a stray dashes line cannot swallow records; the header's line count is
returned in :func:`parse_catalog`'s ``info``.

Observation arc: single-opposition orbits give the arc in days directly;
multi-opposition orbits give first and last year only. There ``arc_days``
is computed from 1 July of the first year to the date of the last
observation in the solution (columns 195-202) - the first year's mid-point
is the unbiased guess when only the year is known. ``arc_days_exact``
says which case applies.
"""

from __future__ import annotations

import datetime as _dt
import math
import re
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from ..config import ConfigError
from .packed import PackedFormatError, unpack_designation, unpack_epoch

RECORD_LENGTH = 202
KEPLER_RTOL = 1e-4
GAUSS_K_DEG_DAY = math.degrees(0.01720209895)
HEADER_SCAN_LINES = 60


@dataclass(frozen=True)
class BadRecord:
    path: str
    line_no: int
    reason: str
    code: str = "format"

    def __str__(self) -> str:
        return f"{self.path}:{self.line_no}: [{self.code}] {self.reason}"


class RecordError(ValueError):
    """One record that fails a check; ``code`` names the check (see the module docstring)."""

    def __init__(self, code: str, message: str):
        super().__init__(message)
        self.code = code


class CatalogError(ValueError):
    """Raised when too many records are malformed (see ``max_bad_fraction``) or none is valid."""


# (name, first col, last col, column of the decimal point, signed) 1-based inclusive
_REAL_FIELDS = [
    ("M_deg", 27, 35, 30, False), ("peri_deg", 38, 46, 41, False), ("node_deg", 49, 57, 52, False),
    ("i_deg", 60, 68, 63, False), ("e", 71, 79, 72, False), ("n_deg_day", 81, 91, 83, False),
    ("a_au", 93, 103, 96, False),
]
_OPT_REAL_FIELDS = [("H", 9, 13, 11, True), ("G", 15, 19, 17, True), ("rms_arcsec", 138, 141, 139, False)]
_OPT_INT_FIELDS = [("n_obs", 118, 122), ("n_opp", 124, 126)]
# columns that are blank in every record of the format
_BLANK_COLUMNS = (8, 14, 20, 26, 36, 37, 47, 48, 58, 59, 69, 70, 80, 92, 104, 105, 107, 117, 123, 127, 137, 142,
                  146, 150, 161, 166)
_RANGES = {  # name: (low, high, low inclusive, high inclusive)
    "H": (-2.0, 35.0, True, True), "G": (-1.0, 1.5, True, True),
    "M_deg": (0.0, 360.0, True, False), "peri_deg": (0.0, 360.0, True, False),
    "node_deg": (0.0, 360.0, True, False), "i_deg": (0.0, 180.0, True, True),
    "e": (0.0, 1.0, True, False), "a_au": (0.0, 1.0e4, False, False), "n_deg_day": (0.0, 360.0, False, False),
    "rms_arcsec": (0.0, 100.0, False, False),
}
_INT = re.compile(r" *\d+")
_U = set("0123456789EDF")


def _col(line: str, a: int, b: int) -> str:
    return line[a - 1 : b]


def _real(line: str, name: str, a: int, b: int, point: int, signed: bool, optional: bool) -> float:
    """A real field by the fixed-column grammar (see the module docstring)."""
    txt = _col(line, a, b)
    if not txt.strip():
        if optional:
            return np.nan
        raise RecordError("number", f"field {name} (columns {a}-{b}) is blank")
    left, right = txt[: point - a], txt[point - a + 1 :]
    sign = "[+-]?" if signed else ""
    if txt[point - a] != "." or not re.fullmatch(f" *{sign}\\d+", left) or not re.fullmatch(r"\d+ *", right):
        raise RecordError("number", f"field {name} (columns {a}-{b}) is not a number of the form "
                                    f"{'[-]' if signed else ''}d.d with the point in column {point}: {txt!r}")
    v = float(txt)
    lo, hi, lo_in, hi_in = _RANGES[name]
    if not ((v >= lo if lo_in else v > lo) and (v <= hi if hi_in else v < hi)):
        raise RecordError("range", f"field {name} (columns {a}-{b}) = {v:g} is outside "
                                   f"{'[' if lo_in else '('}{lo:g}, {hi:g}{']' if hi_in else ')'}")
    return v


def _int(line: str, name: str, a: int, b: int) -> int | None:
    txt = _col(line, a, b)
    if not txt.strip():
        return None
    if not _INT.fullmatch(txt):
        raise RecordError("number", f"field {name} (columns {a}-{b}) is not a right-aligned integer: {txt!r}")
    v = int(txt)
    if v < 1:
        raise RecordError("range", f"field {name} (columns {a}-{b}) = {v} is not at least 1")
    return v


def _to_jd(y: int, m: int, d: int) -> float:
    """Gregorian calendar date at 0h -> Julian date (same time scale)."""
    return _dt.date(y, m, d).toordinal() + 1721424.5


def _check_line(line: str) -> None:
    if len(line) != RECORD_LENGTH:
        kind = "truncated record" if len(line) < RECORD_LENGTH else "over-long record"
        raise RecordError("length", f"{kind}: {len(line)} characters, {RECORD_LENGTH} expected")
    for i, ch in enumerate(line, start=1):
        if not " " <= ch <= "~":
            raise RecordError("non-ascii", f"column {i} holds {ch!r}, not printable ASCII")
    for c in _BLANK_COLUMNS:
        if line[c - 1] != " ":
            raise RecordError("columns", f"column {c} must be blank (field separator), holds {line[c - 1]!r}")


def _check_designation(packed: str, number: int | None, provisional: str | None, readable: str) -> None:
    if number is not None:
        if not readable.startswith(f"({number})"):
            raise RecordError("designation", f"packed number {packed!r} = {number} but the readable designation "
                                             f"is {readable!r}")
    elif readable != provisional:
        raise RecordError("designation", f"packed provisional designation {packed!r} = {provisional!r} but the "
                                         f"readable designation is {readable!r}")


def parse_record(line: str) -> dict:
    """Parse one MPC orbit record. Raises :class:`RecordError` (or PackedFormatError) with a reason."""
    line = line.rstrip("\n").rstrip("\r")
    _check_line(line)
    rec: dict = {}
    packed = _col(line, 1, 7).strip()
    if _col(line, 1, 7) != packed.ljust(7):
        raise RecordError("columns", f"designation field {_col(line, 1, 7)!r} is not left-aligned")
    number, provisional = unpack_designation(packed)
    rec["packed"] = packed
    rec["number"] = number
    for name, a, b, pt, sg in _REAL_FIELDS:
        rec[name] = _real(line, name, a, b, pt, sg, optional=False)
    for name, a, b, pt, sg in _OPT_REAL_FIELDS:
        rec[name] = _real(line, name, a, b, pt, sg, optional=True)
    if np.isnan(rec["G"]):
        rec["G"] = 0.15
    for name, a, b in _OPT_INT_FIELDS:
        rec[name] = _int(line, name, a, b)
    n_kepler = GAUSS_K_DEG_DAY * rec["a_au"] ** -1.5
    if abs(n_kepler / rec["n_deg_day"] - 1.0) > KEPLER_RTOL:
        raise RecordError("kepler", f"mean motion n = {rec['n_deg_day']:.8f} deg/day (columns 81-91) and a = "
                                    f"{rec['a_au']:.7f} au (columns 93-103) disagree: Kepler's third law gives "
                                    f"n = {n_kepler:.8f} (tolerance {KEPLER_RTOL:g} relative)")
    y, m, d = unpack_epoch(_col(line, 21, 25))
    try:
        rec["epoch_tt_jd"] = _to_jd(y, m, d)
    except ValueError:
        raise PackedFormatError(f"packed epoch {_col(line, 21, 25)!r} is not a calendar date") from None
    u = _col(line, 106, 106).strip()
    if u and u not in _U:
        raise RecordError("range", f"field U (column 106) = {u!r} is not 0-9, E, D or F")
    rec["U"] = u or None
    rec["reference"] = _col(line, 108, 116).strip()
    arc_txt = _col(line, 128, 136)
    last_txt = _col(line, 195, 202).strip()
    last_jd = np.nan
    if last_txt:
        if not (last_txt.isdigit() and len(last_txt) == 8):
            raise RecordError("number", f"field last_obs (columns 195-202) is not YYYYMMDD: {last_txt!r}")
        try:
            last_jd = _to_jd(int(last_txt[:4]), int(last_txt[4:6]), int(last_txt[6:8]))
        except ValueError:
            raise RecordError("range", f"field last_obs (columns 195-202) is not a date: {last_txt!r}") from None
        if int(last_txt[:4]) > y or int(last_txt[:4]) < 1801:
            raise RecordError("range", f"field last_obs (columns 195-202) = {last_txt} is not within 1801 and "
                                       f"the epoch year {y}")
    rec["last_obs"] = last_txt or None
    if arc_txt.endswith(" days"):
        n = arc_txt[:-5]
        if not _INT.fullmatch(n):
            raise RecordError("number", f"field arc (columns 128-136) is not 'N days': {arc_txt!r}")
        if rec["n_opp"] is not None and rec["n_opp"] != 1:
            raise RecordError("range", f"a single-opposition arc {arc_txt.strip()!r} (columns 128-136) with "
                                       f"n_opp = {rec['n_opp']} (columns 124-126)")
        rec["arc_days"] = float(n)
        rec["arc_days_exact"] = True
        rec["first_year"] = None
        rec["last_year"] = None
    else:
        parts = arc_txt.split("-")
        if len(parts) != 2 or not all(p.isdigit() and len(p) == 4 for p in parts):
            raise RecordError("number", f"field arc (columns 128-136) is neither 'YYYY-YYYY' nor 'N days': "
                                        f"{arc_txt!r}")
        fy, ly = int(parts[0]), int(parts[1])
        if not 1801 <= fy <= ly <= y:
            raise RecordError("range", f"field arc (columns 128-136) {arc_txt!r}: years must satisfy 1801 <= "
                                       f"first <= last <= the epoch year {y}")
        if last_txt and int(last_txt[:4]) != ly:
            raise RecordError("range", f"field arc (columns 128-136) ends in {ly} but the last observation "
                                       f"(columns 195-202) is {last_txt}")
        if rec["n_opp"] is not None and rec["n_opp"] > ly - fy + 2:
            raise RecordError("range", f"n_opp = {rec['n_opp']} (columns 124-126) oppositions in the years "
                                       f"{fy}-{ly} (columns 128-136): at most {ly - fy + 2} are possible")
        rec["first_year"], rec["last_year"] = fy, ly
        end = last_jd if np.isfinite(last_jd) else _to_jd(ly, 7, 1)
        rec["arc_days"] = max(end - _to_jd(fy, 7, 1), 1.0)
        rec["arc_days_exact"] = False
    rec["perturbers_coarse"] = _col(line, 143, 145).strip()
    rec["perturbers_precise"] = _col(line, 147, 149).strip()
    rec["computer"] = _col(line, 151, 160).strip()
    flags_txt = _col(line, 162, 165)
    if not re.fullmatch(r"[0-9A-Fa-f]{4}", flags_txt):
        raise RecordError("number", f"field flags (columns 162-165) is not 4 hexadecimal digits: {flags_txt!r}")
    flags = int(flags_txt, 16)
    rec["flags"] = flags
    rec["orbit_type"] = flags & 0x3F
    readable = _col(line, 167, 194).strip()
    if not readable:
        raise RecordError("designation", "field designation (columns 167-194) is blank")
    _check_designation(packed, number, provisional, readable)
    rec["designation"] = readable
    name = None
    if readable.startswith("("):
        close = readable.find(")")
        rest = readable[close + 1 :].strip() if close > 0 else ""
        if rest and rest[:4].isdigit() and len(rest) > 5 and rest[4] == " ":
            provisional = provisional or rest
        elif rest:
            name = rest
    else:
        provisional = provisional or readable
    rec["provisional"] = provisional
    rec["name"] = name
    return rec


def reason_counts(bad: list[BadRecord]) -> dict[str, int]:
    """Skipped records by reason code, most frequent first (for logs and artifact metadata)."""
    return dict(Counter(b.code for b in bad).most_common())


COLUMNS = [
    "designation", "packed", "number", "name", "provisional", "H", "G", "epoch_tt_jd", "epoch_tdb_jd",
    "a_au", "e", "i_deg", "node_deg", "peri_deg", "M_deg", "n_deg_day", "U", "reference", "n_obs",
    "n_opp", "arc_days", "arc_days_exact", "first_year", "last_year", "rms_arcsec", "perturbers_coarse",
    "perturbers_precise", "computer", "flags", "orbit_type", "last_obs", "line_no",
]


def _header_length(lines: list[str]) -> int:
    """Lines of an MPCORB header: up to a dashes line in the first lines, if no line before it is a record."""
    for i, ln in enumerate(lines[:HEADER_SCAN_LINES]):
        if ln.startswith("-----"):
            for prev in lines[:i]:
                try:
                    parse_record(prev)
                except (ValueError, PackedFormatError):
                    continue
                return 0  # a valid record above the dashes: no header, the dashes line is a bad record
            return i + 1
    return 0


def parse_catalog(path: str | Path, max_bad_fraction: float = 0.01, info: dict | None = None
                  ) -> tuple[pd.DataFrame, list[BadRecord]]:
    """Parse a whole MPC orbit file.

    Returns (table, bad_records). Raises CatalogError when the share of bad
    records (duplicates included) exceeds ``max_bad_fraction`` (a wrong file
    rather than a few bad lines) or no record is valid, ValueError when
    ``max_bad_fraction`` is not a number in [0, 1], FileNotFoundError when the
    path does not exist. ``info``, when given, receives ``header_lines``,
    ``blank_lines`` and ``reasons`` (skips by reason code).
    """
    from ..timescales import tt_jd_to_tdb_jd   # local on purpose: astropy (0.5 s) off the Snakefile's start-up

    if not isinstance(max_bad_fraction, (int, float)) or not (0.0 <= float(max_bad_fraction) <= 1.0):
        raise ValueError(f"catalog.max_bad_fraction = {max_bad_fraction!r}: expected a number in [0, 1]")
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"catalogue file not found: {path} (config key data.catalog_path)")
    with open(path, "rb") as f:
        raw = f.read()
    # latin-1 keeps one character per byte, so columns stay columns and non-ASCII bytes are reported, not replaced
    lines = raw.decode("latin-1").split("\n")
    if lines and lines[-1] == "":
        lines.pop()
    rows, bad = [], []
    n_header = _header_length(lines)
    n_blank = 0
    for no, line in enumerate(lines, start=1):
        if no <= n_header:
            continue
        if not line.strip():
            n_blank += 1
            continue
        try:
            rec = parse_record(line)
        except RecordError as exc:
            bad.append(BadRecord(str(path), no, str(exc), exc.code))
            continue
        except PackedFormatError as exc:
            bad.append(BadRecord(str(path), no, str(exc), "packed"))
            continue
        rec["line_no"] = no
        rows.append(rec)
    # duplicates: every copy is bad, named with the other copies' lines
    seen: dict[str, list[int]] = {}
    for i, r in enumerate(rows):
        seen.setdefault(r["designation"], []).append(i)
    dup_idx = set()
    for des, idx in seen.items():
        if len(idx) > 1:
            nos = [rows[i]["line_no"] for i in idx]
            for i in idx:
                others = ", ".join(str(n) for n in nos if n != rows[i]["line_no"])
                bad.append(BadRecord(str(path), rows[i]["line_no"],
                                     f"designation {des!r} also on line(s) {others}: every copy rejected",
                                     "duplicate"))
                dup_idx.add(i)
    rows = [r for i, r in enumerate(rows) if i not in dup_idx]
    bad.sort(key=lambda b: b.line_no)
    if info is not None:
        info.update(header_lines=n_header, blank_lines=n_blank, reasons=reason_counts(bad))
    n_total = len(rows) + len(bad)
    if n_total == 0:
        raise CatalogError(f"{path}: no orbit records found")
    if len(bad) > max_bad_fraction * n_total or not rows:
        shown = "\n".join(str(b) for b in bad[:10])
        raise CatalogError(
            f"{path}: {len(bad)} of {n_total} records are malformed (more than "
            f"catalog.max_bad_fraction = {max_bad_fraction}{'' if rows else ', or none valid'}); reasons "
            f"{reason_counts(bad)}; first ones:\n{shown}"
        )
    df = pd.DataFrame(rows)
    df["epoch_tdb_jd"] = tt_jd_to_tdb_jd(df["epoch_tt_jd"].to_numpy())
    for c in ("number", "n_obs", "n_opp", "first_year", "last_year"):
        df[c] = pd.array(df[c], dtype="Int64")
    for c in ("designation", "packed", "name", "provisional", "U", "reference", "perturbers_coarse",
              "perturbers_precise", "computer", "last_obs"):
        df[c] = df[c].astype("string")
    return df[COLUMNS].reset_index(drop=True), bad


def parse_catalog_logged(path: str | Path, max_bad_fraction: float, log) -> tuple[pd.DataFrame, list[BadRecord], dict]:
    """:func:`parse_catalog` for a rule: every skipped record and the skips by reason go to ``log``.
    Returns (table, bad_records, info)."""
    info: dict = {}
    log.info("reading %s", path)
    df, bad = parse_catalog(path, max_bad_fraction=max_bad_fraction, info=info)
    for b in bad:
        log.warning("skipped record %s", b)
    log.info("parsed %d records, skipped %d malformed; by reason: %s; header lines %d, blank lines %d", len(df),
             len(bad), info["reasons"] or "none", info["header_lines"], info["blank_lines"])
    return df, bad, info


def select_asteroids(catalog: pd.DataFrame, queries: list[str]) -> pd.DataFrame:
    """Rows matching each query (see :func:`find_asteroid`), in catalogue order; unknown ones raise."""
    if not queries:
        return catalog
    missing = []
    keep = set()
    for q in queries:
        try:
            keep.add(find_asteroid(catalog, q)["designation"])
        except KeyError:
            missing.append(q)
    if missing:
        raise KeyError(f"catalog.select: not in the catalogue: {missing}")
    return catalog[catalog["designation"].isin(keep)].reset_index(drop=True)


def absent_queries(path, queries: list[str]) -> list[str]:
    """The ``catalog.select`` queries that cannot match any record of the MPC file ``path``: a query that
    :func:`find_asteroid` matches is a substring of some line's readable designation (columns 167-194, which
    hold the number, name and designation), so a query found in none of them is certainly unknown. Reads only
    those columns of each line (milliseconds for the whole NEA file), so that the workflow refuses a typo at
    start-up instead of in the catalogue rule; the rule's :func:`select_asteroids` stays the exact check."""
    wanted = {}
    for q in queries:
        k = str(q).strip().lower().strip("()")
        wanted[q] = str(int(k)) if k.isdigit() else k      # a number as find_asteroid reads it: 099942 = 99942
    with open(path, encoding="ascii", errors="replace") as fh:
        fields = "\n".join(_col(line, 167, 194).strip().lower() for line in fh)   # a query holds no newline
    return [q for q, k in wanted.items() if not k or k not in fields]


def check_catalog_select(config: dict) -> None:
    """Refuse, at start-up, ``catalog.select`` names that are in no record of the offline catalogue
    (``data.catalog_path``; :func:`absent_queries`). Live mode, named SBDB targets and an
    empty selection are left to the catalogue rule. ConfigError naming the key, the names and the file."""
    sel = list(config.get("catalog", {}).get("select") or [])
    if not sel or config["ingest"]["source"] != "snapshot" or config["catalog"].get("sbdb_objects"):
        return
    path = Path(config["data"]["catalog_path"])
    if not path.is_file():
        raise ConfigError(f"invalid configuration:\n  data.catalog_path: {path} is not a file")
    missing = absent_queries(path, sel)
    if missing:
        raise ConfigError(f"invalid configuration:\n  catalog.select: {missing} not in the catalogue {path} "
                          f"(give designations, names or numbers of its records, e.g. 'Apophis', '2011 GA', "
                          f"'99942')")


def take_every(catalog: pd.DataFrame, stride: int) -> pd.DataFrame:
    """Every ``stride``-th record of the parsed catalogue in file order (rows 0, stride, 2 stride, ...): a
    deterministic thinning for cost-versus-size measurements (issue 32 point 5). ``stride`` 1 keeps all."""
    if int(stride) != stride or stride < 1:
        raise ValueError(f"catalog.stride: expected an integer >= 1, got {stride!r}")
    return catalog.iloc[:: int(stride)].reset_index(drop=True)


def find_asteroid(catalog: pd.DataFrame, query: str) -> pd.Series:
    """Look up one asteroid by readable designation, number, name or provisional designation."""
    q = str(query).strip().lower().strip("()")
    cols = []
    for c in ("designation", "name", "provisional"):
        cols.append(catalog[c].str.lower().str.strip() == q)
    cols.append(catalog["designation"].str.lower() == f"({q})")
    if q.isdigit():
        cols.append(catalog["number"] == int(q))
    mask = np.logical_or.reduce([np.asarray(m.fillna(False), dtype=bool) for m in cols])
    hits = catalog[mask]
    if len(hits) == 0:
        raise KeyError(f"asteroid {query!r} not found in the catalogue")
    return hits.iloc[0]
