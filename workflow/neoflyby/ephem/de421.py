"""DE421 planetary ephemeris: exact Chebyshev evaluation inside compiled code.

The SPK file comes from the ``skyfield-data`` package (never downloaded).
Its segments are SPK type 2 (Chebyshev position, velocity by derivative).
:func:`load_tables` reads every segment's coefficient records through
spiceypy's DAF API into flat numpy arrays, so that numba code can evaluate
DE421 *exactly* (not an interpolation of it) at any epoch without calling
SPICE per step.  Results agree with ``spiceypy.spkgps`` to round-off; the
test suite checks that.

Frames and units
----------------
* Raw DE421 states are in the ICRF/J2000 equatorial frame, km and km/s,
  relative to the segment's centre.
* :func:`helio_ecl_state` returns heliocentric ECLIPJ2000 states (km, km/s):
  the equatorial vectors rotated with the fixed J2000 obliquity matrix.

Time: seconds past J2000 TDB (SPICE "ET").
"""

from __future__ import annotations

import hashlib
import os
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np
from numba import njit

from ..frames import ECL_FROM_EQ

# Segment meta columns
M_TARGET, M_CENTER, M_INIT, M_INTLEN, M_RSIZE, M_NREC, M_OFFSET = range(7)


def kernel_path() -> Path:
    """Path of ``de421.bsp`` inside the installed ``skyfield-data`` package.

    The environment variable ``NEOFLYBY_DE421`` overrides it (a user's own copy).
    """
    env = os.environ.get("NEOFLYBY_DE421")
    if env:
        p = Path(env)
    else:
        import skyfield_data

        p = Path(skyfield_data.__file__).parent / "data" / "de421.bsp"
    if not p.is_file():
        raise FileNotFoundError(
            f"DE421 kernel not found at {p}; install the 'skyfield-data' package "
            "or set NEOFLYBY_DE421 to a de421.bsp file"
        )
    return p


@lru_cache(maxsize=1)
def kernel_sha256() -> str:
    h = hashlib.sha256()
    with open(kernel_path(), "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


@dataclass(frozen=True)
class De421Tables:
    """Flat Chebyshev tables of every DE421 segment.

    meta: float64 [nseg, 7] with columns target, center, init_et_s, intlen_s,
          rsize, nrec, offset (see the ``M_*`` indices);
    coef: float64 flat array of all records (MID, RADIUS, X..., Y..., Z...).
    seg_of: float64 [1000] mapping NAIF target code -> segment index (-1 none).
    """

    meta: np.ndarray
    coef: np.ndarray
    seg_of: np.ndarray
    et_min_s: float
    et_max_s: float


@lru_cache(maxsize=1)
def load_tables() -> De421Tables:
    """Read all DE421 type-2 segments from the SPK (one call per segment)."""
    import spiceypy as sp

    path = str(kernel_path())
    handle = sp.dafopr(path)
    metas, chunks = [], []
    offset = 0
    et_min, et_max = -np.inf, np.inf
    try:
        sp.dafbfs(handle)
        found = sp.daffna()
        while found:
            summary = sp.dafgs(n=125)
            dc, ic = sp.dafus(summary, 2, 6)
            target, center, _frame, spk_type, begin, end = (int(v) for v in ic)
            if spk_type != 2:
                raise ValueError(f"{path}: segment {target}/{center} has SPK type {spk_type}, expected 2")
            data = np.asarray(sp.dafgda(handle, begin, end), dtype=np.float64)
            init, intlen, rsize, nrec = data[-4:]
            rsize, nrec = int(rsize), int(nrec)
            recs = data[: rsize * nrec]
            metas.append([target, center, init, intlen, rsize, nrec, offset])
            chunks.append(recs)
            offset += recs.size
            et_min = max(et_min, dc[0])
            et_max = min(et_max, dc[1])
            found = sp.daffna()
    finally:
        sp.dafcls(handle)
    meta = np.array(metas, dtype=np.float64)
    seg_of = -np.ones(1000, dtype=np.float64)
    for i, m in enumerate(meta):
        seg_of[int(m[M_TARGET])] = i
    return De421Tables(meta, np.concatenate(chunks), seg_of, float(et_min), float(et_max))


@njit(cache=True)
def record(meta, coef, iseg, et):
    """(offset of the Chebyshev record covering et, normalised time tau, radius, coefficients per axis)."""
    rsize = int(meta[iseg, 4])
    nrec = int(meta[iseg, 5])
    idx = int((et - meta[iseg, 2]) // meta[iseg, 3])
    if idx < 0:
        idx = 0
    elif idx >= nrec:
        idx = nrec - 1
    rec = int(meta[iseg, 6]) + idx * rsize
    rad = coef[rec + 1]
    return rec, (et - coef[rec]) / rad, rad, (rsize - 2) // 3


@njit(cache=True, fastmath=False)
def _seg_state(meta, coef, iseg, et, out, k0):
    """State of segment ``iseg`` (target w.r.t. its centre) at ``et``.

    Writes position (km) to out[k0:k0+3] and velocity (km/s) to out[k0+3:k0+6],
    J2000 equatorial.
    """
    rec, tau, rad, ncf = record(meta, coef, iseg, et)
    for c in range(3):
        base = rec + 2 + c * ncf
        # Chebyshev T_k(tau) and derivative via recurrences
        t0 = 1.0
        t1 = tau
        d0 = 0.0
        d1 = 1.0
        p = coef[base] * t0
        v = 0.0
        if ncf > 1:
            p += coef[base + 1] * t1
            v += coef[base + 1] * d1
        for k in range(2, ncf):
            t2 = 2.0 * tau * t1 - t0
            d2 = 2.0 * t1 + 2.0 * tau * d1 - d0
            p += coef[base + k] * t2
            v += coef[base + k] * d2
            t0, t1 = t1, t2
            d0, d1 = d1, d2
        out[k0 + c] = p
        out[k0 + 3 + c] = v / rad


@njit(cache=True)
def ssb_state_eq(meta, coef, seg_of, code, et, out):
    """Solar-system-barycentric J2000-equatorial state of NAIF body ``code``.

    Supports the barycentres 1-10 and the centres 199, 299, 301, 399, 499.
    """
    tmp = np.empty(6)
    for k in range(6):
        out[k] = 0.0
    c = code
    while c != 0:
        iseg = int(seg_of[c])
        _seg_state(meta, coef, iseg, et, tmp, 0)
        for k in range(6):
            out[k] += tmp[k]
        c = int(meta[iseg, 1])


@njit(cache=True)
def helio_ecl_states(meta, coef, seg_of, codes, et, rot, out):
    """Heliocentric ECLIPJ2000 states of ``codes`` at ``et`` into out[n, 6].

    ``rot`` is the 3x3 ECLIPJ2000-from-J2000 rotation.
    """
    sun = np.empty(6)
    b = np.empty(6)
    ssb_state_eq(meta, coef, seg_of, 10, et, sun)
    for i in range(codes.size):
        ssb_state_eq(meta, coef, seg_of, codes[i], et, b)
        for k in range(6):
            b[k] -= sun[k]
        for r in range(3):
            out[i, r] = rot[r, 0] * b[0] + rot[r, 1] * b[1] + rot[r, 2] * b[2]
            out[i, 3 + r] = rot[r, 0] * b[3] + rot[r, 1] * b[4] + rot[r, 2] * b[5]


def helio_ecl_state(code: int, et_s) -> np.ndarray:
    """Heliocentric ECLIPJ2000 state(s) [km, km/s] of NAIF body ``code``.

    et_s: scalar or array of seconds past J2000 TDB. Returns (6,) or (n, 6).
    """
    tab = load_tables()
    ets = np.atleast_1d(np.asarray(et_s, dtype=np.float64))
    if ets.min() < tab.et_min_s or ets.max() > tab.et_max_s:
        raise ValueError(
            f"epoch outside DE421 coverage [{tab.et_min_s:.0f}, {tab.et_max_s:.0f}] s past J2000 TDB"
        )
    res = np.empty((ets.size, 6))
    codes = np.array([code], dtype=np.int64)
    buf = np.empty((1, 6))
    for j, et in enumerate(ets):
        helio_ecl_states(tab.meta, tab.coef, tab.seg_of, codes, et, ECL_FROM_EQ, buf)
        res[j] = buf[0]
    return res[0] if np.ndim(et_s) == 0 else res


def coverage_tdb_jd() -> tuple[float, float]:
    """DE421 coverage as TDB Julian dates."""
    tab = load_tables()
    return 2451545.0 + tab.et_min_s / 86400.0, 2451545.0 + tab.et_max_s / 86400.0
