"""Helpers shared by the ingest rule scripts: the live-service settings (:class:`Services`), the propagation
context of ``propagator`` settings, the analysis window in TDB (checked against DE421's coverage), the
catalogue file a rule reads (live or the configured file) with its provenance identity, and the identity of the
DE421 kernel."""

from __future__ import annotations

from dataclasses import dataclass

from .. import timescales as ts
from ..dynamics import nbody
from ..ephem import de421
from . import live
from ..io import file_sha256


@dataclass(frozen=True)
class Services:
    """How a rule reaches the outside world: ``source`` "snapshot" (the offline files) or "live" (CNEOS, SBDB,
    Horizons, NEODyS, MPC); ``cache_dir`` the raw-answer cache; ``timeout_s`` per request (s); ``retries``
    further attempts after a failure; ``answer_files`` recorded SBDB answers read instead of the service
    (``catalog.sbdb_answer_files``). Built once from a rule's params (:meth:`of`)."""

    source: str
    cache_dir: str
    timeout_s: float
    retries: int
    answer_files: tuple = ()

    @classmethod
    def of(cls, params, answers: bool = False) -> "Services":
        """From a rule's params (attributes ``source``, ``cache_dir``, ``timeout_s``, ``retries``; with
        ``answers``, also ``sbdb_answer_files``, which the rule must then have)."""
        files = tuple(params.sbdb_answer_files or ()) if answers else ()
        return cls(params.source, params.cache_dir, params.timeout_s, params.retries, files)

    @property
    def live(self) -> bool:
        return self.source == "live"


def model_context(propagator: dict):
    return nbody.make_context(bodies=propagator["bodies"], gr=propagator["gr"])


def window_tdb_jd(start_utc: str, end_utc: str) -> tuple[float, float]:
    a, b = ts.utc_to_tdb_jd([start_utc, end_utc])
    if not b > a:
        raise ValueError(f"window.end_utc ({end_utc}) must be after window.start_utc ({start_utc})")
    lo, hi = de421.coverage_tdb_jd()
    if a < lo or b > hi:
        raise ValueError(f"window {start_utc}..{end_utc} outside DE421 coverage")
    return float(a), float(b)


def catalog_file(source: str, catalog_path, cache_dir, timeout_s, retries: int = 2) -> tuple:
    """(path, identity) of the MPC orbit file a rule reads: the live NEA.txt (cached) or the configured file."""
    if source == "live":
        return live.MpcClient(cache_dir, timeout_s, retries=retries).nea_txt()
    return catalog_path, {"file": str(catalog_path), "sha256": file_sha256(catalog_path)}


def de421_identity() -> dict:
    return {"file": str(de421.kernel_path().name), "sha256": de421.kernel_sha256(), "package": "skyfield-data"}
