"""Time scales. Inside the package every epoch is TDB.

Two internal representations: TDB Julian date (``*_tdb_jd``) and seconds past
J2000 TDB (``*_et_s``, SPICE's ephemeris time). UTC appears only at the edges
(config dates, report calendar dates) and is converted with astropy, which
applies leap seconds and the TT-TDB periodic terms.

UTC epochs after the end of astropy's leap-second table (future dates) are
converted assuming no further leap seconds; ERFA's "dubious year" warning
for them is silenced here, and replaced by one log line per process
(:func:`note_leap_second_expiry`) naming the bundled table's expiry. The
conversions never download: astropy's IERS and leap-second auto-download is
off (``NEOFLYBY_IERS_DOWNLOAD=1`` turns it back on), so an offline run stays
offline and uses the tables of the installed ``astropy-iers-data``.
"""

from __future__ import annotations

import functools
import logging
import os
import warnings

import numpy as np
from astropy.time import Time
from astropy.utils import iers
from erfa import ErfaWarning

warnings.filterwarnings("ignore", category=ErfaWarning, message=".*dubious year.*")

iers.conf.auto_download = os.environ.get("NEOFLYBY_IERS_DOWNLOAD") == "1"   # offline runs stay offline
log = logging.getLogger(__name__)
_EXPIRY_NOTED = []


@functools.lru_cache(maxsize=1)
def leap_second_expiry() -> tuple[float, str]:
    """(TDB Julian date, UTC calendar date) at which the installed leap-second table (astropy-iers-data)
    expires."""
    t = iers.LeapSeconds.auto_open().expires
    return float(t.tdb.jd1 + t.tdb.jd2), str(t.iso)[:10]      # the date as the table states it


def note_leap_second_expiry(tdb_jd) -> None:
    """Log once per process when an epoch lies past the leap-second table's expiry: UTC there assumes no new
    leap second (an error of whole seconds at most in UTC labels; TDB, the pipeline's scale, is unaffected)."""
    if _EXPIRY_NOTED:
        return
    jd = np.asarray(tdb_jd, dtype=float)
    if not jd.size or not np.isfinite(jd).any():
        return
    exp, day = leap_second_expiry()
    if np.nanmax(jd) > exp:
        _EXPIRY_NOTED.append(True)
        log.warning("UTC dates after %s (the installed leap-second table's expiry, astropy-iers-data) are "
                    "converted assuming no further leap second", day)

from .constants import DAY_S, J2000_JD


def jd_to_et(tdb_jd):
    """TDB Julian date -> seconds past J2000 TDB."""
    return (np.asarray(tdb_jd, dtype=float) - J2000_JD) * DAY_S


def et_to_jd(et_s):
    """Seconds past J2000 TDB -> TDB Julian date."""
    return J2000_JD + np.asarray(et_s, dtype=float) / DAY_S


def utc_to_tdb_jd(utc) -> np.ndarray | float:
    """UTC calendar string(s) (ISO, e.g. '2019-01-01' or '2029-04-13T21:46') -> TDB JD."""
    t = Time(utc, scale="utc")
    out = t.tdb.jd1 + t.tdb.jd2
    note_leap_second_expiry(out)
    return out


def iso_to_tdb_jd(text: str, scale: str = "utc") -> float:
    """ISO calendar date ('2029-04-13', '2029-04-13T21:46', '2029-04-13T21:46:30.5') in ``scale`` ('utc' or
    'tdb') -> TDB Julian date. ValueError for a date astropy cannot read."""
    if scale not in ("utc", "tdb"):
        raise ValueError(f"time scale {scale!r}: 'utc' or 'tdb' expected")
    t = Time(text.replace(" ", "T"), format="isot", scale=scale)
    return float(t.tdb.jd1 + t.tdb.jd2)


def utc_jd_to_tdb_jd(utc_jd: float) -> float:
    """UTC Julian date (astropy's convention: the day of a leap second stretched) -> TDB Julian date."""
    t = Time(float(utc_jd), format="jd", scale="utc")
    return float(t.tdb.jd1 + t.tdb.jd2)


def tdb_jd_to_utc_iso(tdb_jd, precision: int = 0):
    """TDB JD(s) -> ISO UTC string(s) 'YYYY-MM-DDTHH:MM:SS'."""
    t = Time(np.asarray(tdb_jd, dtype=float), format="jd", scale="tdb")
    t.precision = precision
    note_leap_second_expiry(tdb_jd)
    return t.utc.isot


def tdb_jd_to_tt_jd(tdb_jd) -> float:
    """TDB Julian date -> TT Julian date (SBDB's epochs are TDB; the catalogue keeps both)."""
    t = Time(float(tdb_jd), format="jd", scale="tdb")
    return float(t.tt.jd1 + t.tt.jd2)


def tt_jd_to_tdb_jd(tt_jd):
    """TT Julian date(s) -> TDB Julian date(s) (the MPC's epochs are TT)."""
    t = Time(np.asarray(tt_jd, dtype=float), format="jd", scale="tt")
    return t.tdb.jd1 + t.tdb.jd2
