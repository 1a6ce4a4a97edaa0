"""Live mode (config ``ingest.source: live``): which service answers what, and the a priori covariance
from a service mapped to the encounter.

Services (each its own module, every raw answer in the verified per-service cache of :mod:`.raw_cache`):

* catalogue — the current MPC ``NEA.txt`` (plain HTTP, :class:`MpcClient`), read by the same parser as the
  snapshot file;
* target list — CNEOS ``cad.api`` (:mod:`.cad`, plain HTTP), also the cross-check of the pipeline's own
  close approaches (:func:`.cad.cross_check`);
* encounter ephemerides — JPL Horizons vectors through ``astroquery.jplhorizons`` (:mod:`.horizons`);
* a priori covariance, per run (``covariances.source``): ``modelled`` (the project's model,
  :mod:`.covariance`), ``sbdb`` (``astroquery.jplsbdb``, :mod:`.sbdb`), ``neocc`` (ESA NEOCC ``.ke1``) or
  ``neodys`` (NEODyS ``.eq1``), the last two plain HTTP (:mod:`.oef`).

A service covariance P0 is converted from the service's elements at its solution epoch to heliocentric
ECLIPJ2000 Cartesian (:mod:`neoflyby.element_covariance`, analytic Jacobian) and mapped to the encounter
with the n-body STM of the ingest model from the service's own state: P = Phi P0 Phi^T (02 Eq. 5). The row
names the service, the solution and its epoch (``source``, ``solution_id``, ``solution_epoch_tdb_jd``).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from .. import timescales as ts
from ..runlog import Progress
from .cad import CneosClient, match_key
from .covariance import sigma3_position_km
from .horizons import HorizonsClient
from .oef import NeoccClient, NeodysClient
from .raw_cache import SNAPSHOT_HINT, LiveSourceError, RawCache
from .sbdb import NoCovarianceError, SbdbClient
from ..constants import GM_SUN, STATE_COLS
from ..dynamics.nbody import propagate_state
from ..element_covariance import covariance_to_cartesian
from .stage import COV_COLS, diameter_m

if TYPE_CHECKING:                      # the annotation only: rulectx imports this module
    from .rulectx import Services

__all__ = ["CneosClient", "HorizonsClient", "LiveSourceError", "MpcClient", "NeoccClient", "NeodysClient",
           "RawCache", "SNAPSHOT_HINT", "SbdbClient", "attach_catalog_columns", "service_covariances"]

COVARIANCE_SOURCES = ("modelled", "sbdb", "neocc", "neodys")


class MpcClient:
    """The current MPC NEA catalogue (``NEA.txt``, MPCORB columns) through plain HTTP."""

    URL = "https://minorplanetcenter.net/iau/MPCORB/NEA.txt"
    SERVICE = "mpc"

    def __init__(self, cache_dir, timeout_s=60.0, session=None, retries=2):
        self.cache = RawCache(cache_dir, self.SERVICE, timeout_s, session, retries)

    def nea_txt(self) -> tuple[Path, dict]:
        def validate(text):
            if len(text.splitlines()) < 100:
                raise self.cache.error(f"NEA.txt has {len(text.splitlines())} lines; expected the catalogue "
                                       f"(tens of thousands): {text[:120]!r}")

        _, ident = self.cache.get(self.URL, validate=validate)
        return self.cache.path(self.URL, None), ident


def attach_catalog_columns(ca: pd.DataFrame, catalog: pd.DataFrame, albedo_default: float) -> pd.DataFrame:
    """Join CAD rows to catalogue rows (designation, packed, H) in the close-approach artifact's column order;
    CAD gives no state vectors (NaN)."""
    cat = catalog.assign(match_key=catalog["designation"].map(match_key))
    m = ca.merge(cat[["match_key", "designation", "packed", "H"]], on="match_key", how="inner")
    m["ca_utc"] = ts.tdb_jd_to_utc_iso(m["ca_tdb_jd"].to_numpy()) if len(m) else pd.Series(dtype=str)
    m["diameter_m"] = diameter_m(m["H"].to_numpy(), albedo_default)
    for c in STATE_COLS:
        m[c] = np.nan
    cols = ["designation", "packed", "ca_tdb_jd", "ca_utc", "ca_dist_au", "ca_dist_km", "v_rel_kms", "H",
            "diameter_m"] + STATE_COLS
    return m[cols]


def covariance_client(source: str, cache_dir, timeout_s: float = 60.0, session=None, retries: int = 2):
    if source == "sbdb":
        return SbdbClient(cache_dir, timeout_s, session, retries)
    if source == "neocc":
        return NeoccClient(cache_dir, timeout_s, session, retries)
    if source == "neodys":
        return NeodysClient(cache_dir, timeout_s, session, retries)
    raise ValueError(f"covariances.source {source!r}: a service is one of {COVARIANCE_SOURCES[1:]}")


def service_solution(client, designation: str) -> tuple[dict, dict]:
    """{state (6,) km km/s, P (6, 6), epoch_tdb_jd, solution_id, source} of one object from a client."""
    sol, ident = client.orbit(designation)
    if client.SERVICE == "sbdb":
        return {"state": sol["state"], "P": sol["P"], "epoch_tdb_jd": sol["epoch_tdb_jd"],
                "solution_id": f"JPL {sol['solution_id']}", "source": "sbdb"}, ident
    try:
        x, P = covariance_to_cartesian(sol["kind"], sol["elements"], sol["cov"], sol["epoch_tdb_jd"], GM_SUN)
    except ValueError as exc:
        raise LiveSourceError(f"{client.SERVICE}: covariance of {designation!r} ({sol['file']}) not usable: {exc}") \
            from None
    return {"state": x, "P": P, "epoch_tdb_jd": sol["epoch_tdb_jd"], "solution_id": f"{sol['file']} {ident['sha256'][:12]}",
            "source": client.SERVICE}, ident


def map_to_encounter(ctx, sol: dict, ca_tdb_jd: float) -> np.ndarray:
    """P at the encounter: Phi P0 Phi^T with the n-body STM from the solution's epoch and state."""
    _, Phi = propagate_state(ctx, float(ts.jd_to_et(sol["epoch_tdb_jd"])), np.asarray(sol["state"], float),
                             float(ts.jd_to_et(ca_tdb_jd)), stm=True)
    P = Phi @ sol["P"] @ Phi.T
    return 0.5 * (P + P.T)


def service_covariances(source: str, targets: pd.DataFrame, ctx, srv: Services, session=None, log=None,
                        fallback=None) -> tuple[pd.DataFrame, dict]:
    """The covariance of every target at each of its encounters from ``source`` (see the module docstring),
    asked as ``srv`` says (:class:`neoflyby.ingest.rulectx.Services`: answer cache, timeout, retries;
    ``srv.answer_files``: recorded SBDB answers, for ``source`` sbdb, read instead of the service). ``fallback``: a
    function (target rows) -> covariance rows, called for the targets whose answer has no covariance
    (:class:`.sbdb.NoCovarianceError`; a short-arc or two-body solution): without it such a target is an
    error. Returns the covariance rows (the artifact's columns, the fallback's rows with their own
    ``source``) and the identity of the answers (``fallback`` lists the designations it served)."""
    cache_dir, timeout_s, retries = srv.cache_dir, srv.timeout_s, srv.retries
    client = (SbdbClient(cache_dir, timeout_s, session, retries, answer_files=list(srv.answer_files))
              if source == "sbdb" else covariance_client(source, cache_dir, timeout_s, session, retries))
    rows, idents, sols, no_cov = [], [], {}, []
    prog = Progress(log, len(targets), f"{source} covariances") if log is not None else None
    for _, row in targets.iterrows():
        des = row["designation"]
        if des in no_cov:
            continue
        if des not in sols:
            try:
                sols[des], ident = service_solution(client, des)
            except NoCovarianceError as exc:
                if fallback is None:
                    raise
                if log is not None:
                    log.info("%s; its covariance is the modelled one (covariances.fallback_modelled)", exc)
                no_cov.append(des)
                continue
            idents.append(ident)
        sol = sols[des]
        P = map_to_encounter(ctx, sol, float(row["ca_tdb_jd"]))
        rec = {"designation": des, "ca_tdb_jd": row["ca_tdb_jd"], "epoch_tdb_jd": row["ca_tdb_jd"]}
        rec.update(dict(zip(COV_COLS, P.ravel())))
        rec["sigma3_pos_km"] = sigma3_position_km(P)
        rec["source"] = source
        rec["solution_id"] = sol["solution_id"]
        rec["solution_epoch_tdb_jd"] = sol["epoch_tdb_jd"]
        rows.append(rec)
        if prog is not None:
            prog.update()
    cols = ["designation", "ca_tdb_jd", "epoch_tdb_jd"] + COV_COLS + ["sigma3_pos_km", "source", "solution_id",
                                                                      "solution_epoch_tdb_jd"]
    out = pd.DataFrame(rows, columns=cols)
    if no_cov:
        fb = fallback(targets[targets["designation"].isin(no_cov)])
        out = pd.concat([out, fb], ignore_index=True) if len(out) else fb.reset_index(drop=True)
        key = targets[["designation", "ca_tdb_jd"]].reset_index(drop=True).reset_index()
        out = out.merge(key, on=["designation", "ca_tdb_jd"], how="left").sort_values("index").drop(columns="index")
        out = out.reset_index(drop=True)
    return out, {"service": source, "queries": len(idents), "sha256": sorted(i["sha256"] for i in idents),
                 "fallback_modelled": sorted(no_cov)}


def published_sizes(targets: pd.DataFrame, cache_dir, timeout_s: float = 60.0, session=None, retries: int = 2,
                    log=None, answer_files=()) -> tuple[pd.DataFrame, dict]:
    """Live mode: the targets with JPL SBDB's published geometric albedo and diameter where it has them
    (``albedo_source`` / ``diameter_source`` ``sbdb``); elsewhere the albedo stays the configured default and
    the diameter follows from H and that albedo (``default`` / ``H``). One SBDB answer per asteroid, the same
    query (and cache entry) as the ``sbdb`` covariance source; with ``answer_files`` (recorded SBDB answers of
    named targets) those files. Returns the table and counts."""
    client = SbdbClient(cache_dir, timeout_s, session, retries, answer_files=answer_files)
    t = targets.copy()
    t["diameter_source"] = "H"
    n_alb = n_diam = 0
    for des in t["designation"].unique():
        ph, _ = client.physical(des)
        m = t["designation"] == des
        if ph["albedo"] is not None and 0.0 < ph["albedo"] <= 1.0:
            t.loc[m, "albedo"] = ph["albedo"]
            t.loc[m, "albedo_source"] = "sbdb"
            t.loc[m, "diameter_m"] = diameter_m(t.loc[m, "H"].to_numpy(), ph["albedo"])
            n_alb += 1
        if ph["diameter_m"] is not None and ph["diameter_m"] > 0:
            t.loc[m, "diameter_m"] = ph["diameter_m"]
            t.loc[m, "diameter_source"] = "sbdb"
            n_diam += 1
    counts = {"asteroids": int(t["designation"].nunique()), "sbdb_albedo": n_alb, "sbdb_diameter": n_diam}
    if log is not None:
        log.info("SBDB physical parameters: albedo for %d, diameter for %d of %d asteroids", n_alb, n_diam,
                 counts["asteroids"])
    return t, counts
