"""What each tours rule computes (study 03 sections 3-4): the tour population, the MOID census of the initial
orbits, one slot of the sequence search and the approach tables of the reference tour. Plain tables in and
out (orbital elements au and deg, epochs TDB Julian dates, states heliocentric ECLIPJ2000 km and km/s); the
rule scripts read, call one of these and write the artifacts (:func:`neoflyby.io.write_artifact`).
"""

from __future__ import annotations

import logging
import time

import numpy as np
import pandas as pd

from .. import timescales as ts
from ..dynamics import nbody, thrust
from ..ingest import mpc
from ..ingest.rules import covariance_batch
from ..ingest.rulectx import Services, catalog_file
from ..ingest.stage import diameter_m
from ..runlog import Progress
from . import approach as ap
from . import initial_orbits as iog
from . import search
from . import sequences_stage as ss

log = logging.getLogger("neoflyby")

POPULATION_COLS = ["designation", "H", "albedo", "diameter_m", "epoch_tdb_jd", "a_au", "e", "i_deg", "node_deg",
                   "peri_deg", "M_deg", "n_obs", "n_opp", "arc_days", "rms_arcsec", "last_obs"]
SEQUENCE_COLS = ["start_tdb_jd", "start_utc", "initial_orbit_id", "rp_au", "ra_au", "argp_deg", "m0_deg",
                 "n_asteroids", "n_large", "dv_total_kms", "vflyby_max_kms", "members", "diameters_m", "flyby_tdb_jd",
                 "node", "dv_legs_kms", "vflyby_kms", "revs", "v_arr_kms", "io_departure_tdb_jd",
                 "lambert_err_km_max"]


def population(srv: Services, catalog_path: str, max_bad_fraction: float, stride: int, diameter_max_m: float,
               albedo_default: float) -> tuple[pd.DataFrame, dict, dict]:
    """(population, catalogue identity, counts) of the tour search (03 section 3.1): the whole MPC catalogue
    (``catalog.select`` is not applied: tours are a catalogue-wide census), every ``stride``-th record,
    diameters from H at ``albedo_default``, kept when D < ``diameter_max_m`` (m); rows without H are counted and
    left out."""
    path, ident = catalog_file(srv.source, catalog_path, srv.cache_dir, srv.timeout_s, srv.retries)
    df, bad, info = mpc.parse_catalog_logged(path, max_bad_fraction, log)
    n_parsed = len(df)
    df = df.iloc[::stride].copy()
    n_stride = len(df)
    no_h = df["H"].isna().to_numpy()
    df = df[~no_h].copy()
    df["albedo"] = albedo_default
    df["diameter_m"] = diameter_m(df["H"].to_numpy(), albedo_default)
    big = df["diameter_m"].to_numpy() >= diameter_max_m
    df = df[~big].reset_index(drop=True)
    counts = {"records": n_parsed, "malformed": len(bad), "malformed_by_reason": info["reasons"],
              "after_stride": n_stride, "no_H": int(no_h.sum()),
              "diameter_at_or_above_max": int(big.sum()), "kept": len(df)}
    log.info("tour population: %s", counts)
    return df[POPULATION_COLS], ident, counts


def moid_census(cat: pd.DataFrame, g: dict) -> tuple[pd.DataFrame, pd.DataFrame, dict]:
    """(initial orbits, pairs below the MOID threshold, counts) of the census of the IO grid ``g``
    (``tours.initial_orbits``) against the population ``cat`` (03 section 3.1)."""
    io_grid = iog.grid(g["r_min_au"], g["r_max_au"], g["r_step_au"], g["argp_step_deg"])
    rp, ra, w, a, e = io_grid
    log.info("%d initial orbits x %d asteroids", len(rp), len(cat))
    el = cat[["a_au", "e", "i_deg", "node_deg", "peri_deg"]].to_numpy()
    t0 = time.perf_counter()
    prog = Progress(log, len(el), "MOID census (asteroids)")
    D, n_computed = iog.census(io_grid, el, g["moid_max_au"], g["moid_grid"], progress=prog.update)
    dt = time.perf_counter() - t0
    below = np.nan_to_num(D, nan=np.inf) < g["moid_max_au"]
    log.info("MOID census: %d of %d pairs computed (the rest bounded above %.3f au) in %.1f s",
             n_computed, D.size, g["moid_max_au"], dt)
    rank, union = iog.top_pairs(rp, ra, below, g["n_top_pairs"])
    io = pd.DataFrame({"initial_orbit_id": np.arange(len(rp)), "rp_au": rp, "ra_au": ra, "argp_deg": w,
                       "a_au": a, "e": e, "n_moid_lt_001": below.sum(axis=1),
                       "n_pairs_computed": np.isfinite(D).sum(axis=1), "pair_rank": rank,
                       "pair_union_lt_001": union, "top_pair": rank <= g["n_top_pairs"]})
    i_idx, j_idx = np.nonzero(below)
    pairs = pd.DataFrame({"initial_orbit_id": i_idx, "designation": cat["designation"].to_numpy()[j_idx],
                          "moid_au": D[i_idx, j_idx]})
    top = io[io.top_pair].groupby(["rp_au", "ra_au"])["pair_union_lt_001"].first().sort_values(ascending=False)
    for (r1, r2), n in top.items():
        log.info("top pair rp %.2f ra %.2f au: %d asteroids with MOID < %.3f au from at least one IO", r1, r2, n,
                 g["moid_max_au"])
    counts = {"orbits": len(rp), "asteroids": len(cat), "pairs": int(D.size), "pairs_computed": n_computed,
              "asteroids_below_any": int(below.any(axis=0).sum()), "census_seconds": round(dt, 2)}
    return io, pairs, counts


def _empty_sequences() -> pd.DataFrame:
    return pd.DataFrame({c: pd.Series(dtype=object) for c in SEQUENCE_COLS})


def sequence_slot(io: pd.DataFrame, pairs: pd.DataFrame, cat: pd.DataFrame, slot: int, q: dict,
                  n_top_pairs: int) -> tuple[pd.DataFrame, dict]:
    """(sequences, counts) of search slot ``slot``: nodal phasing and the Lambert tree search (03 sections
    3.2-3.3) from the ``slot``-th selected initial orbit (none past the selection: an empty table), every leg
    re-propagated Sun-only (DOP853) and refused beyond ``q["lambert_check_km"]``."""
    sel = ss.selected_orbits(io, n_top_pairs, q["argp_per_pair"])
    counts = {"selected_orbits": 0, "sequences": 0, "legs_checked": 0, "legs_over_check": 0}
    if slot >= len(sel):
        log.info("slot %d: no selected initial orbit (only %d selected)", slot, len(sel))
        return _empty_sequences(), counts
    row = sel.iloc[slot]
    counts["selected_orbits"] = 1
    desig = pairs.loc[pairs.initial_orbit_id == row.initial_orbit_id, "designation"].tolist()
    dates = float(ts.utc_to_tdb_jd(q["start_utc"])) + q["date_step_days"] * np.arange(q["n_dates"])
    m0 = np.arange(0.0, 360.0, q["m0_step_deg"])
    log.info("IO %d (rp %.2f, ra %.2f au, argp %.0f deg): %d asteroids with MOID < threshold; %d dates x %d M0",
             row.initial_orbit_id, row.rp_au, row.ra_au, row.argp_deg, len(desig), len(dates), len(m0))
    prog = Progress(log, len(dates), "start dates")
    df, stats, ev = ss.run(row, cat, desig, dates, m0, search.Settings.of(q), ss.Members.of(q), progress=prog.update)
    counts.update(stats)
    if df.empty:
        log.info("slot %d: %s", slot, counts)
        return _empty_sequences(), counts
    r1, v1, r2, t1, t2, n = ss.leg_geometry(df, ev, row)
    err = ss.validate_legs(r1, v1, r2, t1, t2, ss.sun_only_context())
    df["lambert_err_km_max"] = [float(x.max()) for x in np.split(err, np.cumsum(n)[:-1])]
    counts["legs_checked"] = int(err.size)
    counts["legs_over_check"] = int((err > q["lambert_check_km"]).sum())
    log.info("Lambert legs re-propagated (Sun only, DOP853): %d legs, max end-point error %.3g km", err.size,
             err.max())
    if counts["legs_over_check"]:
        raise RuntimeError(f"{counts['legs_over_check']} Lambert legs miss their end point by more than "
                           f"tours.sequences.lambert_check_km = {q['lambert_check_km']} km")
    df["initial_orbit_id"] = int(row.initial_orbit_id)
    for c in ("rp_au", "ra_au", "argp_deg"):
        df[c] = float(row[c])
    df["start_utc"] = ts.tdb_jd_to_utc_iso(df["start_tdb_jd"].to_numpy(), precision=0)
    df = df[SEQUENCE_COLS]
    counts["sequences"] = len(df)
    log.info("slot %d: %s", slot, counts)
    return df, counts


def acquisition_table(geo: pd.DataFrame, cam: dict) -> pd.DataFrame:
    """Acquisition SNR and exposure of each reference-tour asteroid at the camera's days before the flyby
    (03 section 4.1; G = 0.15)."""
    acq = []
    for _, g in geo.iterrows():
        for r in ap.acquisition(g.H, 0.15, np.linalg.norm(g.r_km) / 1.495978707e8, g.vflyby_kms,
                                np.asarray(cam["days_before"], dtype=float), cam):
            acq.append({"designation": g.designation, "diameter_m": g.diameter_m, "v_rel_kms": g.vflyby_kms, **r})
    acq = pd.DataFrame(acq)
    log.info("acquisition: star background %.3g Hz/px (bands from m = %s blend), dark %.0f Hz/px",
             acq.star_background_hz_px.iat[0], acq.star_uniform_from_mag.iat[0], cam["dark_hz"])
    return acq


def reachable_table(geo: pd.DataFrame, cov: pd.DataFrame, rc: dict) -> pd.DataFrame:
    """The high- and low-thrust reachable-deviation sets at the flyby of each reference-tour asteroid against
    its 3-sigma position ellipsoid ``cov`` (03 section 4.2): axes km, coverage margins (>= 1: covered)."""
    ctx = nbody.make_context(bodies=[], gr=False)
    tctx = thrust.nbody_ctx([], False, rc["low_isp_s"])
    dirs = ap.fibonacci_sphere(rc["n_directions"])
    rows = []
    for k, g in geo.iterrows():
        C = cov.iloc[k][[f"cov_{i}{j}" for i in range(3) for j in range(3)]].to_numpy(dtype=float).reshape(3, 3)
        sig3 = 3 * np.sqrt(np.clip(np.linalg.eigvalsh(C), 0, None))
        state_f = np.concatenate([g.r_km, g.v_sc_kms])
        et_f = float(ts.jd_to_et(g.flyby_tdb_jd))
        mine = []
        for n in rc["days_before"]:
            Ah, _ = ap.reachable_high(ctx, et_f, state_f, n, rc["dv_high_ms"] * 1e-3, dirs)
            Al, _ = ap.reachable_low(tctx, ctx, et_f, state_f, n, rc["low_thrust_1au_mn"] * 1e-3, rc["mass_kg"], dirs)
            sh, sl = np.linalg.svd(Ah, compute_uv=False), np.linalg.svd(Al, compute_uv=False)
            mine.append({"designation": g.designation, "days_before": float(n), "high_axis_min_km": sh.min(),
                         "high_axis_max_km": sh.max(), "low_axis_min_km": sl.min(), "low_axis_max_km": sl.max(),
                         "sigma3_axis_min_km": sig3.min(), "sigma3_axis_max_km": sig3.max(),
                         "high_margin": ap.covered(Ah, C), "low_margin": ap.covered(Al, C)})
        first_h = next((x["days_before"] for x in mine if x["high_margin"] >= 1), None)
        first_l = next((x["days_before"] for x in mine if x["low_margin"] >= 1), None)
        log.info("%s: 3-sigma ellipsoid semi-axes %.3g-%.3g km; covered by the high-thrust set from %s days, "
                 "by the low-thrust set from %s days before the flyby", g.designation, sig3.min(), sig3.max(),
                 first_h, first_l)
        rows += mine
    reach = pd.DataFrame(rows)
    reach["high_covered"] = reach["high_margin"] >= 1
    reach["low_covered"] = reach["low_margin"] >= 1
    return reach


def approach_tables(geo: pd.DataFrame, cat: pd.DataFrame, cam: dict, rc: dict, cov_settings: dict,
                    propagator: dict, srv: Services) -> tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame]:
    """(acquisition, reachable sets, covariances) of the reference tour's asteroids (03 section 4): the 3-sigma
    ephemeris ellipsoids at the flyby epochs come from the run's covariance source (``covariances``: the
    ingest stage's model, or a service's published covariance mapped to the flyby)."""
    acq = acquisition_table(geo, cam)
    tgt = pd.DataFrame({"designation": geo.designation, "ca_tdb_jd": geo.flyby_tdb_jd})
    cov, _ = covariance_batch(tgt, cat, srv, cov_settings, propagator)
    return acq, reachable_table(geo, cov, rc), cov
