"""What each ingest rule computes (01 section 2; 02 section 3.1): the snapshot or the live branch, the counts for
the log and the provenance, and the identities of the external inputs. The rule scripts read the tables, call
one of these and write the artifact (:func:`neoflyby.io.write_artifact`); nothing here reads or writes an
artifact file. Tables as in :mod:`neoflyby.ingest.stage` (TDB Julian dates, heliocentric ECLIPJ2000 km, km/s).
"""

from __future__ import annotations

import logging

import pandas as pd

from . import cad, live, mpc, named
from . import stage as ingest
from .rulectx import Services, catalog_file, de421_identity, model_context, window_tdb_jd

log = logging.getLogger("neoflyby")


def catalog(srv: Services, catalog_path: str, select: list, stride: int, max_bad_fraction: float,
            sbdb_objects: list) -> tuple[pd.DataFrame, dict, dict]:
    """(catalogue table, external inputs, provenance extras) of the ``catalog`` rule: the MPC orbit file (the
    configured one, or MPC's NEA.txt live), parsed, ``select`` and ``stride`` applied - or, for named targets
    (``sbdb_objects``), their JPL SBDB orbit solutions."""
    if sbdb_objects:
        df, ident = named.named_catalog(list(sbdb_objects), list(srv.answer_files), srv.cache_dir, srv.timeout_s,
                                        srv.retries)
        for o in ident["objects"]:
            log.info("named target %s: JPL SBDB solution %s, epoch TDB JD %.1f, from %s", o["designation"],
                     o["solution_id"], o["epoch_tdb_jd"], o.get("file") or "the service (cached)")
        counts = {"records": len(df), "skipped": 0, "kept": len(df), "skipped_by_reason": {}, "header_lines": 0}
        return df, {"sbdb": ident}, {"counts": counts}
    path, ident = catalog_file(srv.source, catalog_path, srv.cache_dir, srv.timeout_s, srv.retries)
    df, bad, info = mpc.parse_catalog_logged(path, max_bad_fraction, log)
    n_parsed = len(df)
    if select:
        df = mpc.select_asteroids(df, list(select))
        log.info("catalog.select keeps %d of %d asteroids", len(df), n_parsed)
    if stride > 1:
        n_before = len(df)
        df = mpc.take_every(df, stride)
        log.info("catalog.stride %d keeps %d of %d asteroids", stride, len(df), n_before)
    counts = {"records": n_parsed, "skipped": len(bad), "kept": len(df), "skipped_by_reason": info["reasons"],
              "header_lines": info["header_lines"]}
    return df, {"catalog": ident}, {"counts": counts, "skipped": [str(b) for b in bad[:1000]]}


def close_approach_batch(part: pd.DataFrame, srv: Services, window_utc: tuple, dist_max_au: float,
                         propagator: dict, albedo_default: float) -> tuple:
    """(approaches, external inputs, failed propagations, CNEOS cross-check table and counts or None) of one
    catalogue batch ``part``: the pipeline's own encounters below ``dist_max_au`` (au) in the window (UTC
    strings) - or, live, CNEOS's, cross-checked against the pipeline's propagation of the same orbits."""
    start, end = window_tdb_jd(*window_utc)
    ctx = model_context(propagator)
    own, failed = ingest.close_approaches(part, ctx, start, end, dist_max_au, propagator["rtol"],
                                          albedo_default=albedo_default)
    if not srv.live:
        return own, {"de421": de421_identity()}, failed, None
    ca, ident = cad.CneosClient(srv.cache_dir, srv.timeout_s, retries=srv.retries).close_approaches(
        window_utc[0], window_utc[1], dist_max_au, designations=list(part["designation"]))
    xc, xn = cad.cross_check(own, ca)
    log.info("CNEOS cross-check: %d CNEOS approaches, %d found by the pipeline (median |distance difference| "
             "%s km), %d missed; %d own approaches without a CNEOS partner", xn["cad_rows"], xn["found"],
             xn["median_abs_ddist_km"], xn["missed"], xn["own_without_cad"])
    counts = {k: xn[k] for k in ("cad_rows", "found", "missed", "own_without_cad")}
    return (live.attach_catalog_columns(ca, part, albedo_default), {"cneos_cad": ident}, failed,
            (xc, ident, counts))


def targets(ca: pd.DataFrame, srv: Services, h_max: float, named_targets: bool, albedo_default: float):
    """(targets, counts, external inputs) of the ``targets`` rule: encounters with H <= ``h_max`` (no size cut
    for targets asked for by name), with the published albedo and diameter where SBDB has them (live or
    named)."""
    t, counts = ingest.select_targets(ca, None if named_targets else h_max, albedo_default)
    if named_targets:
        log.info("kept %d encounters of %d named targets (no size cut: targets.h_max %.2f applies to a catalogue "
                 "survey, not to an object asked for by name); %d without H (left out)", len(t),
                 t["designation"].nunique(), h_max, counts["h_missing"])
    else:
        log.info("kept %d encounters of %d asteroids (H <= %.2f); %d above H max, %d without H (left out)",
                 len(t), t["designation"].nunique(), h_max, counts["h_above_max"], counts["h_missing"])
    inputs = {}
    if srv.live or named_targets:
        t, sizes = live.published_sizes(t, srv.cache_dir, srv.timeout_s, retries=srv.retries, log=log,
                                        answer_files=list(srv.answer_files))
        counts.update(sizes)
        inputs["sbdb_physical"] = {"service": "sbdb", "queries": sizes["asteroids"]}
    return t, counts, inputs


def ephemeris_batch(part: pd.DataFrame, cat: pd.DataFrame, srv: Services, half_window_days: float,
                    step_hours: float, propagator: dict) -> tuple[pd.DataFrame, dict]:
    """(states, external inputs) of one target batch: states every ``step_hours`` within +-``half_window_days``
    of each encounter, propagated in the ingest model - or, live, JPL Horizons' vectors."""
    if srv.live:
        eph, ident = live.HorizonsClient(srv.cache_dir, srv.timeout_s, retries=srv.retries).encounter_vectors(
            part, half_window_days, step_hours)
        return eph, {"horizons": ident}
    eph = ingest.ephemerides(part, cat, model_context(propagator), half_window_days, step_hours, propagator["rtol"])
    return eph, {"de421": de421_identity()}


def covariance_batch(part: pd.DataFrame, cat: pd.DataFrame, srv: Services, s: dict,
                     propagator: dict) -> tuple[pd.DataFrame, dict]:
    """(covariances, external inputs) of one target batch: the modelled a priori covariance of each target at
    each encounter (``covariances`` settings ``s``) - or a service's (SBDB, NEOCC, NEODyS), converted and mapped
    to the encounter, with the modelled one as the fallback where ``fallback_modelled``."""
    ctx = model_context(propagator)

    def modelled(rows):
        return ingest.covariances(rows, cat, ctx, s["n_sim_obs"], s["min_elongation_deg"], s["default_rms_arcsec"],
                                  s["prior_sigma_pos_au"], s["prior_sigma_vel_kms"])

    if s["source"] == "modelled":
        return modelled(part), {"de421": de421_identity()}
    cov, ident = live.service_covariances(s["source"], part, ctx, srv, log=log,
                                          fallback=modelled if s["fallback_modelled"] else None)
    return cov, {s["source"]: ident}
