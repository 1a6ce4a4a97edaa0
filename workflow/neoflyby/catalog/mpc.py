"""Parser of the MPC fixed-column orbit format (MPCORB / NEA.txt).

Column layout: ``../shared/data/README.md`` (the MPC's MPCORB documentation).
Every record becomes one row with all fields; packed numbers, provisional
designations and epochs are unpacked. Epochs are TT calendar dates (0h TT);
the artifact stores both TT and TDB Julian dates. Elements: heliocentric,
ecliptic and equinox J2000, degrees and au.

Malformed records (truncated line, non-numeric text in a numeric field,
unknown packed epoch or designation, e >= 1) are never dropped silently:
each becomes a :class:`BadRecord` (file, 1-based line number, reason), the
parser returns them alongside the table and the caller counts and logs
them and stores the count in the artifact metadata. Blank lines and the
optional MPCORB header (everything up to a line of dashes) are not records.

Observation arc: single-opposition orbits give the arc in days directly;
multi-opposition orbits give first and last year only. There ``arc_days``
is computed from 1 July of the first year to the date of the last
observation in the solution (columns 195-202) - the first year's mid-point
is the unbiased guess when only the year is known. ``arc_days_exact``
says which case applies.
"""

from __future__ import annotations

import datetime as _dt
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from .packed import PackedFormatError, unpack_designation, unpack_epoch

MIN_RECORD_LENGTH = 194  # through the readable designation


@dataclass(frozen=True)
class BadRecord:
    path: str
    line_no: int
    reason: str

    def __str__(self) -> str:
        return f"{self.path}:{self.line_no}: {self.reason}"


class CatalogError(ValueError):
    """Raised when too many records are malformed (see ``max_bad_fraction``)."""


# (name, first col, last col) 1-based inclusive, numeric fields
_FLOAT_FIELDS = [
    ("M_deg", 27, 35), ("peri_deg", 38, 46), ("node_deg", 49, 57), ("i_deg", 60, 68),
    ("e", 71, 79), ("n_deg_day", 81, 91), ("a_au", 93, 103),
]
_OPT_FLOAT_FIELDS = [("H", 9, 13), ("G", 15, 19), ("rms_arcsec", 138, 141)]
_OPT_INT_FIELDS = [("n_obs", 118, 122), ("n_opp", 124, 126)]


def _col(line: str, a: int, b: int) -> str:
    return line[a - 1 : b]


def _float(line: str, name: str, a: int, b: int, optional: bool) -> float:
    txt = _col(line, a, b).strip()
    if not txt:
        if optional:
            return np.nan
        raise ValueError(f"field {name} (columns {a}-{b}) is blank")
    try:
        return float(txt)
    except ValueError:
        raise ValueError(f"field {name} (columns {a}-{b}) is not a number: {txt!r}") from None


def _int(line: str, name: str, a: int, b: int) -> int | None:
    txt = _col(line, a, b).strip()
    if not txt:
        return None
    if not txt.isdigit():
        raise ValueError(f"field {name} (columns {a}-{b}) is not an integer: {txt!r}")
    return int(txt)


def _to_jd(y: int, m: int, d: int) -> float:
    """Gregorian calendar date at 0h -> Julian date (same time scale)."""
    return _dt.date(y, m, d).toordinal() + 1721424.5


def parse_record(line: str) -> dict:
    """Parse one MPC orbit record. Raises ValueError / PackedFormatError with a reason."""
    line = line.rstrip("\n").rstrip("\r")
    if len(line) < MIN_RECORD_LENGTH:
        raise ValueError(f"truncated record: {len(line)} characters, at least {MIN_RECORD_LENGTH} expected")
    rec: dict = {}
    packed = _col(line, 1, 7).strip()
    number, provisional = unpack_designation(packed)
    rec["packed"] = packed
    rec["number"] = number
    for name, a, b in _FLOAT_FIELDS:
        rec[name] = _float(line, name, a, b, optional=False)
    for name, a, b in _OPT_FLOAT_FIELDS:
        rec[name] = _float(line, name, a, b, optional=True)
    if np.isnan(rec["G"]):
        rec["G"] = 0.15
    for name, a, b in _OPT_INT_FIELDS:
        rec[name] = _int(line, name, a, b)
    if not (0.0 <= rec["e"] < 1.0):
        raise ValueError(f"field e (columns 71-79) = {rec['e']} is not an elliptic eccentricity")
    if rec["a_au"] <= 0.0:
        raise ValueError(f"field a_au (columns 93-103) = {rec['a_au']} is not positive")
    y, m, d = unpack_epoch(_col(line, 21, 25))
    try:
        rec["epoch_tt_jd"] = _to_jd(y, m, d)
    except ValueError:
        raise PackedFormatError(f"packed epoch {_col(line, 21, 25)!r} is not a calendar date") from None
    u = _col(line, 106, 106).strip()
    rec["U"] = u or None
    rec["reference"] = _col(line, 108, 116).strip()
    arc_txt = _col(line, 128, 136)
    last_txt = _col(line, 195, 202).strip()
    last_jd = np.nan
    if last_txt:
        if not (last_txt.isdigit() and len(last_txt) == 8):
            raise ValueError(f"field last_obs (columns 195-202) is not YYYYMMDD: {last_txt!r}")
        try:
            last_jd = _to_jd(int(last_txt[:4]), int(last_txt[4:6]), int(last_txt[6:8]))
        except ValueError:
            raise ValueError(f"field last_obs (columns 195-202) is not a date: {last_txt!r}") from None
    rec["last_obs"] = last_txt or None
    if "days" in arc_txt:
        n = arc_txt.replace("days", "").strip()
        if not n.isdigit():
            raise ValueError(f"field arc (columns 128-136) is not 'N days': {arc_txt!r}")
        rec["arc_days"] = float(n)
        rec["arc_days_exact"] = True
        rec["first_year"] = None
        rec["last_year"] = None
    else:
        parts = arc_txt.strip().split("-")
        if len(parts) != 2 or not all(p.isdigit() and len(p) == 4 for p in parts):
            raise ValueError(f"field arc (columns 128-136) is neither 'YYYY-YYYY' nor 'N days': {arc_txt!r}")
        fy, ly = int(parts[0]), int(parts[1])
        rec["first_year"], rec["last_year"] = fy, ly
        end = last_jd if np.isfinite(last_jd) else _to_jd(ly, 7, 1)
        rec["arc_days"] = max(end - _to_jd(fy, 7, 1), 1.0)
        rec["arc_days_exact"] = False
    rec["perturbers_coarse"] = _col(line, 143, 145).strip()
    rec["perturbers_precise"] = _col(line, 147, 149).strip()
    rec["computer"] = _col(line, 151, 160).strip()
    flags_txt = _col(line, 162, 165).strip()
    try:
        flags = int(flags_txt, 16) if flags_txt else 0
    except ValueError:
        raise ValueError(f"field flags (columns 162-165) is not hexadecimal: {flags_txt!r}") from None
    rec["flags"] = flags
    rec["orbit_type"] = flags & 0x3F
    readable = _col(line, 167, 194).strip()
    if not readable:
        raise ValueError("field designation (columns 167-194) is blank")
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


COLUMNS = [
    "designation", "packed", "number", "name", "provisional", "H", "G", "epoch_tt_jd", "epoch_tdb_jd",
    "a_au", "e", "i_deg", "node_deg", "peri_deg", "M_deg", "n_deg_day", "U", "reference", "n_obs",
    "n_opp", "arc_days", "arc_days_exact", "first_year", "last_year", "rms_arcsec", "perturbers_coarse",
    "perturbers_precise", "computer", "flags", "orbit_type", "last_obs", "line_no",
]


def parse_catalog(path: str | Path, max_bad_fraction: float = 0.01) -> tuple[pd.DataFrame, list[BadRecord]]:
    """Parse a whole MPC orbit file.

    Returns (table, bad_records). Raises CatalogError when the share of bad
    records exceeds ``max_bad_fraction`` (a wrong file rather than a few bad
    lines), FileNotFoundError when the path does not exist.
    """
    from ..timescales import tt_jd_to_tdb_jd

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"catalogue file not found: {path} (config key catalog.path)")
    rows, bad = [], []
    in_header = False
    with open(path, encoding="ascii", errors="replace") as f:
        lines = f.readlines()
    # MPCORB.DAT carries a header that ends with a line of dashes
    if any(ln.startswith("-----") for ln in lines[:60]):
        in_header = True
    for no, line in enumerate(lines, start=1):
        if in_header:
            if line.startswith("-----"):
                in_header = False
            continue
        if not line.strip():
            continue
        try:
            rec = parse_record(line)
        except (ValueError, PackedFormatError) as exc:
            bad.append(BadRecord(str(path), no, str(exc)))
            continue
        rec["line_no"] = no
        rows.append(rec)
    n_total = len(rows) + len(bad)
    if n_total == 0:
        raise CatalogError(f"{path}: no orbit records found")
    if len(bad) > max_bad_fraction * n_total:
        shown = "\n".join(str(b) for b in bad[:10])
        raise CatalogError(
            f"{path}: {len(bad)} of {n_total} records are malformed (more than "
            f"catalog.max_bad_fraction = {max_bad_fraction}); first ones:\n{shown}"
        )
    df = pd.DataFrame(rows)
    df["epoch_tdb_jd"] = tt_jd_to_tdb_jd(df["epoch_tt_jd"].to_numpy())
    for c in ("number", "n_obs", "n_opp", "first_year", "last_year"):
        df[c] = pd.array(df[c], dtype="Int64")
    for c in ("designation", "packed", "name", "provisional", "U", "reference", "perturbers_coarse",
              "perturbers_precise", "computer", "last_obs"):
        df[c] = df[c].astype("string")
    dup = df["designation"].duplicated()
    if dup.any():
        for _, r in df[dup].iterrows():
            bad.append(BadRecord(str(path), int(r["line_no"]), f"duplicate designation {r['designation']!r}"))
        df = df[~dup]
    return df[COLUMNS].reset_index(drop=True), bad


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
