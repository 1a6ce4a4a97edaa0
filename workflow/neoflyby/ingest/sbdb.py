"""JPL Small-Body Database through ``astroquery.jplsbdb``: orbit solution, covariance, physical parameters.

Transport and parsing are astroquery's: the query is built and sent by ``SBDBClass.query_async``
(``full_precision``, ``covariance='mat'``, ``phys``) and the answer read by the class's own parser (the one
``SBDB.query`` applies), so the raw text can sit in the verified cache (:mod:`.raw_cache`) between the two.

The covariance (``orbit.covariance``) is given for the cometary set (e, q, tp, node, peri, i) and any
non-gravitational parameters (``A1``, ``A2``, ``A3``, ``RHO``, ``AMRAT``) at its own epoch, with the elements
at that epoch in ``covariance.elements`` when it differs from the orbit's epoch (else the orbit's elements
are those). It is converted to the pipeline's heliocentric ECLIPJ2000 Cartesian covariance with the
analytic Jacobian of :mod:`neoflyby.element_covariance` (non-gravitational parameters marginalised).
Epochs are TDB Julian dates (SBDB's ``epoch`` and ``tp`` are TDB).
"""

from __future__ import annotations

import numpy as np

from ..constants import GM_SUN
from ..element_covariance import covariance_to_cartesian
from .cad import match_key
from .raw_cache import LiveSourceError, RawCache, TextResponse, astroquery_module

URL = "https://ssd-api.jpl.nasa.gov/sbdb.api"
COMETARY = ["e", "q", "tp", "node", "peri", "i"]          # covariance labels
_ELEMENT_KEYS = {"e": "e", "q": "q", "tp": "tp", "node": "om", "peri": "w", "i": "i"}
_UNITS = {"e": None, "q": "AU", "tp": "d", "node": "deg", "peri": "deg", "i": "deg"}


class NoCovarianceError(LiveSourceError):
    """The answer names one object and its orbit but carries no covariance (a short-arc or a two-body
    solution): the caller may fall back to the modelled covariance (``covariances.fallback_modelled``)."""


def _value(x, unit: str | None):
    if hasattr(x, "to_value"):
        return float(x.to_value(unit)) if unit else float(x.value)
    return float(x)


def parse(text: str, designation: str = "") -> dict:
    """An SBDB API answer (JSON text) -> astroquery's parsed dictionary; LiveSourceError on a wrong-shaped
    answer or an object the service does not know."""
    SBDBClass = astroquery_module("jplsbdb").SBDBClass

    q = SBDBClass()
    q._return_raw, q._uri = False, None
    try:
        d = q._parse_result(TextResponse(text, URL))
    except ValueError as exc:                 # astroquery: unreadable answer or an error code of the API
        raise LiveSourceError(f"sbdb: answer for {designation!r} not usable ({exc})") from None
    if "orbit" not in d:
        msg = d.get("message") or (f"{len(d['list'])} objects match" if "list" in d else "no orbit in the answer")
        raise LiveSourceError(f"sbdb does not know object {designation!r} as one body ({msg})")
    return d


def solution(d: dict, designation: str = "") -> dict:
    """Orbit solution with covariance from a parsed answer: {designation, solution_id, producer,
    epoch_tdb_jd, labels, elements (6,) cometary, cov (n x n, service units), state (6,) km km/s,
    P (6, 6) Cartesian, H, diameter_m, albedo}."""
    orb = d["orbit"]
    cov = orb.get("covariance")
    if not cov or "data" not in cov:
        raise NoCovarianceError(f"sbdb: no covariance for {designation!r} (asked with cov=mat); its orbit "
                                f"{orb.get('orbit_id')} has none")
    labels = [str(x) for x in cov["labels"]]
    if labels[:6] != COMETARY:
        raise LiveSourceError(f"sbdb: covariance labels {labels} for {designation!r}; expected {COMETARY} first")
    C = np.asarray(cov["data"], dtype=float)
    if C.shape != (len(labels), len(labels)):
        raise LiveSourceError(f"sbdb: covariance of shape {C.shape} for {len(labels)} labels ({designation!r})")
    epoch = _value(cov["epoch"], "d")
    src = cov.get("elements") or orb["elements"]
    if "elements" not in cov and abs(_value(orb["epoch"], "d") - epoch) > 1e-6:
        raise LiveSourceError(f"sbdb: covariance epoch {epoch} differs from the orbit epoch and the answer "
                              f"gives no elements at it ({designation!r})")
    try:
        el = np.array([_value(src[_ELEMENT_KEYS[k]], _UNITS[k]) for k in COMETARY])
        x, P = covariance_to_cartesian("cometary", el, C, epoch, GM_SUN)
    except (KeyError, ValueError) as exc:
        raise LiveSourceError(f"sbdb: covariance of {designation!r} not usable ({exc})") from None
    ph = physical(d)
    return {"designation": designation, "solution_id": str(orb.get("orbit_id")), "producer": orb.get("producer"),
            "epoch_tdb_jd": epoch, "labels": labels, "kind": "cometary", "elements": el, "cov": C, "state": x,
            "P": P, **ph}


class SbdbClient:
    """JPL SBDB answers of named objects: for the objects of ``answer_files`` (paths of recorded SBDB API
    answers, JSON) from those files, offline; for the others from the verified cache or the service
    (astroquery). Which object a file answers for is read from the file (:func:`keys_of`)."""

    SERVICE = "sbdb"

    def __init__(self, cache_dir, timeout_s=60.0, session=None, retries=2, answer_files=()):
        self.cache = RawCache(cache_dir, self.SERVICE, timeout_s, session, retries)
        self.timeout_s = timeout_s
        self.recorded = {}
        for f in answer_files or ():
            d, ident = read_answer_file(f)
            for k in keys_of(d):
                if k in self.recorded and self.recorded[k][1]["file"] != ident["file"]:
                    raise LiveSourceError(f"sbdb answer files {self.recorded[k][1]['file']} and {ident['file']} "
                                          f"are both for {d['object'].get('fullname') or k}; give one per object")
                self.recorded[k] = (d, ident)

    def query_payload(self, sstr: str) -> dict:
        SBDBClass = astroquery_module("jplsbdb").SBDBClass

        return dict(SBDBClass().query_async(sstr, full_precision=True, covariance="mat", phys=True,
                                            get_query_payload=True))

    def answer(self, designation: str) -> tuple[dict, dict]:
        """(astroquery's parsed answer, response identity) of one object: orbit, covariance, physical
        parameters; the answer is cached only when it names one known object."""
        SBDBClass = astroquery_module("jplsbdb").SBDBClass
        sbdb_core = astroquery_module("jplsbdb.core")

        sstr = match_key(designation)        # SBDB's search string: the number, else the designation
        hit = self.recorded.get(sstr.replace(" ", "").upper())
        if hit is not None:          # a recorded answer file; an object without one is asked of the service
            return hit
        payload = self.query_payload(sstr)

        def transport():
            sbdb_core.TIMEOUT = self.timeout_s
            return SBDBClass().query_async(sstr, full_precision=True, covariance="mat", phys=True, cache=False)

        text, ident = self.cache.get(URL, payload, transport=transport, validate=lambda t: parse(t, designation))
        return parse(text, designation), ident

    def orbit(self, designation: str) -> tuple[dict, dict]:
        """(solution dict of :func:`solution`, response identity) of one object."""
        d, ident = self.answer(designation)
        return solution(d, designation), ident

    def physical(self, designation: str) -> tuple[dict, dict]:
        """({H, diameter_m, albedo}, identity): the published values, None where SBDB has none."""
        d, ident = self.answer(designation)
        return physical(d), ident


def physical(d: dict) -> dict:
    """H (mag), diameter (m) and geometric albedo of a parsed answer's ``phys_par`` (None where absent)."""
    phys = d.get("phys_par") or {}

    def value(k, unit=None):
        try:
            return _value(phys[k], unit) if phys.get(k) is not None else None
        except (TypeError, ValueError):
            return None

    diam = value("diameter", "km")
    return {"H": value("H"), "diameter_m": None if diam is None else 1000.0 * diam, "albedo": value("albedo")}


def object_key(d: dict) -> str:
    """The object of a parsed answer as a comparable key: its number, else its designation, blanks removed,
    upper case (``99942``, ``2024YR4``)."""
    return str(d["object"]["des"]).replace(" ", "").upper()


def keys_of(d: dict) -> set[str]:
    """Every key (:func:`object_key` form) the answer's object is known by: number, principal and alternate
    designations, name."""
    o = d["object"]
    keys = {object_key(d)}
    alt = o.get("des_alt") or {}
    for v in (alt.values() if isinstance(alt, dict) else alt):
        for x in (v if isinstance(v, list) else [v]):
            keys.add(str(x).replace(" ", "").upper())
    short = str(o.get("shortname") or "")
    if short and " " in short and short.split(" ", 1)[0].isdigit():
        keys.add(short.split(" ", 1)[1].replace(" ", "").upper())          # the name of a numbered object
    return keys


def read_answer_file(path) -> tuple[dict, dict]:
    """A recorded SBDB API answer (JSON text, as ``sbdb.api`` returns it with ``full-prec``, ``cov=mat``,
    ``phys-par``) -> (astroquery's parsed answer, identity {service, file, sha256, recorded: True}). Errors
    (:class:`LiveSourceError`) name the file: missing, not an SBDB answer, no orbit."""
    import hashlib
    from pathlib import Path

    p = Path(path)
    if not p.is_file():
        raise LiveSourceError(f"sbdb answer file {p}: not found")
    text = p.read_text()
    try:
        d = parse(text, str(p))
    except LiveSourceError as exc:
        raise LiveSourceError(f"sbdb answer file {p}: {exc}") from None
    return d, {"service": "sbdb", "file": str(p), "sha256": hashlib.sha256(text.encode()).hexdigest(),
               "recorded": True, "cached": False}


def answer_names(d: dict, designation: str) -> bool:
    """True when the parsed answer ``d`` is for the object ``designation`` (number, designation or name)."""
    return match_key(designation).replace(" ", "").upper() in keys_of(d)
