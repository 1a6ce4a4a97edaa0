"""OEF2.0 orbit files of ESA NEOCC (``.ke0``/``.ke1``) and NEODyS (``.eq0``/``.eq1``), and their clients.

Format (OEF2.0, as the services write it): a header of ``key = value`` lines up to ``END_OF_HEADER``
(``format = 'OEF2.0'``, ``refsys = ECLM J2000``), the object name, then records, one per line, a
three-letter code first; ``!`` starts a comment. Records read here:

* ``KEP`` a au, e, i, node, peri, M (deg) — Keplerian; ``EQU`` a au, h, k, p, q, lambda (deg) —
  equinoctial; ``CAR`` x, y, z au, vx, vy, vz au/day;
* ``MJD`` the epoch and its time scale (``TDT`` = TT, converted here to TDB);
* ``MAG`` H and G; ``LSP`` the non-gravitational model, the count of its parameters and the dimension of
  the covariance (6 without, 7 or 8 with A2 / A1,A2);
* ``COV`` and ``NOR``: the covariance and the normal matrix, upper triangle row by row, dimension from
  ``LSP`` (6 when absent);
* ``! RMS`` (a comment line the services write) the square roots of the covariance diagonal, kept to
  check the parsed matrix.

File name and URL: the designation without spaces (``2018VP1``, ``99942``), the element set (``ke``/``eq``)
and ``0`` (epoch near the middle of the arc) or ``1`` (near the present).
"""

from __future__ import annotations

import re

import numpy as np

from .. import timescales as ts
from ..element_covariance import upper_triangle_to_full
from .raw_cache import LiveSourceError, RawCache

_KIND = {"KEP": "keplerian", "EQU": "equinoctial", "CAR": "cartesian"}


def file_name(designation: str, elements: str = "ke", epoch: int = 1) -> str:
    """OEF file name of an object: ``(99942) Apophis`` / ``99942`` -> ``99942.ke1``; ``2018 VP1`` -> ``2018VP1.ke1``."""
    d = str(designation).strip()
    m = re.match(r"^\((\d+)\)", d)
    if m:
        d = m.group(1)
    return f"{d.replace(' ', '')}.{elements}{int(epoch)}"


def parse(text: str, source: str = "oef") -> dict:
    """An OEF2.0 file -> {name, kind, elements (6,), epoch_tdb_jd, epoch_scale, H, G, dim, cov (dim x dim)
    or None, nor or None, rms (dim,) or None, refsys}. Raises LiveSourceError naming ``source`` and the line
    on anything it cannot read."""
    lines = text.splitlines()
    try:
        end = next(k for k, ln in enumerate(lines) if ln.strip().startswith("END_OF_HEADER"))
    except StopIteration:
        raise LiveSourceError(f"{source}: not an OEF2.0 orbit file (no END_OF_HEADER line): "
                              f"{text[:120]!r}") from None
    header = {}
    for ln in lines[:end]:
        if "=" in ln:
            k, v = ln.split("!", 1)[0].split("=", 1)
            header[k.strip()] = v.strip().strip("'").strip()
    if header.get("format") != "OEF2.0":
        raise LiveSourceError(f"{source}: header format {header.get('format')!r}, expected 'OEF2.0'")
    out = {"name": None, "kind": None, "elements": None, "epoch_tdb_jd": None, "epoch_scale": None, "H": None,
           "G": None, "dim": 6, "cov": None, "nor": None, "rms": None, "refsys": header.get("refsys", "")}
    cov, nor = [], []
    for n, raw in enumerate(lines[end + 1:], start=end + 2):
        ln = raw.strip()
        if not ln:
            continue
        if ln.startswith("!"):
            f = ln[1:].split()
            if f and f[0] == "RMS":
                out["rms"] = np.array([float(x) for x in f[1:]])
            continue
        f = ln.split("!", 1)[0].split()
        code = f[0]
        try:
            if out["name"] is None and code not in _KIND and code not in ("MJD", "MAG", "LSP", "COV", "NOR", "COR"):
                out["name"] = ln
            elif code in _KIND:
                out["kind"] = _KIND[code]
                out["elements"] = np.array([float(x) for x in f[1:7]])
                if out["elements"].size != 6:
                    raise ValueError("6 numbers expected")
            elif code == "MJD":
                mjd, scale = float(f[1]), f[2]
                if scale not in ("TDT", "TT", "TDB"):
                    raise ValueError(f"time scale {scale!r}, expected TDT/TT/TDB")
                jd = mjd + 2400000.5
                out["epoch_tdb_jd"] = float(ts.tt_jd_to_tdb_jd(jd)) if scale in ("TDT", "TT") else jd
                out["epoch_scale"] = scale
            elif code == "MAG":
                out["H"], out["G"] = float(f[1]), float(f[2])
            elif code == "LSP":
                out["dim"] = int(f[3]) if len(f) > 3 else 6
            elif code == "COV":
                cov += [float(x) for x in f[1:]]
            elif code == "NOR":
                nor += [float(x) for x in f[1:]]
        except (ValueError, IndexError) as exc:
            raise LiveSourceError(f"{source}: line {n} {raw.strip()!r}: cannot read the {code} record ({exc})") \
                from None
    if out["kind"] is None or out["epoch_tdb_jd"] is None:
        raise LiveSourceError(f"{source}: no element record (KEP/EQU/CAR) or no MJD epoch in the file")
    try:
        if cov:
            out["cov"] = upper_triangle_to_full(cov, out["dim"])
        if nor:
            out["nor"] = upper_triangle_to_full(nor, out["dim"])
    except ValueError as exc:
        raise LiveSourceError(f"{source}: {exc} (LSP dimension {out['dim']})") from None
    return out


class _OefClient:
    SERVICE = ""

    def __init__(self, cache_dir, timeout_s=60.0, session=None, retries=2):
        self.cache = RawCache(cache_dir, self.SERVICE, timeout_s, session, retries)

    def url(self, name: str) -> tuple[str, dict | None]:
        raise NotImplementedError

    def orbit(self, designation: str, elements: str | None = None, epoch: int = 1) -> tuple[dict, dict]:
        """Parsed OEF file (see :func:`parse`) with covariance, and the response identity."""
        name = file_name(designation, elements or self.ELEMENTS, epoch)
        url, params = self.url(name)

        def validate(text):
            if not text.strip() or "END_OF_HEADER" not in text:
                raise self.cache.error(f"does not know object {designation!r} ({name}: the answer is not an "
                                       f"orbit file: {text.strip()[:120]!r})")
            sol = parse(text, self.SERVICE)
            if sol["cov"] is None:
                raise self.cache.error(f"{name} has no covariance (COV records); ask for the epoch file with one")
            return sol

        text, ident = self.cache.get(url, params, validate=validate)
        sol = parse(text, self.SERVICE)
        sol["file"] = name
        return sol, ident


class NeoccClient(_OefClient):
    """ESA NEOCC orbit files through the portal's download URL (plain HTTP; astroquery has no NEOCC orbit
    client in the pinned version)."""

    SERVICE = "neocc"
    ELEMENTS = "ke"
    URL = "https://neo.ssa.esa.int/PSDB-portlet/download"

    def url(self, name):
        return self.URL, {"file": name}


class NeodysClient(_OefClient):
    """NEODyS orbit files (plain HTTP: astroquery's NEODyS client parses the file itself and does not give
    the raw text this cache verifies)."""

    SERVICE = "neodys"
    ELEMENTS = "eq"
    URL = "https://newton.spacedys.com/~neodys2/epoch/"

    def url(self, name):
        return self.URL + name, None
