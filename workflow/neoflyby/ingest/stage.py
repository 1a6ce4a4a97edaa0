"""Ingest-stage computations on tables (no Snakemake, no file paths here).

Each function takes plain tables and parameters and returns tables plus
counts for the log and the provenance; the rule scripts do the I/O.
Time columns are TDB Julian dates (``*_tdb_jd``) plus ISO UTC strings
(``*_utc``); states heliocentric ECLIPJ2000 km and km/s.
"""

from __future__ import annotations

import logging

import numpy as np
import pandas as pd

from .. import elements
from .. import timescales as ts
from ..constants import AU_KM, GM_SUN, STATE_COLS
from ..runlog import Progress
from . import covariance as cov
from .encounters import find_encounters
from ..dynamics.nbody import sample_orbit
from .ephemerides import encounter_grid
from ..ephem.de421 import load_tables

log = logging.getLogger("neoflyby")

COV_COLS = [f"cov_{i}{j}" for i in range(6) for j in range(6)]


def epoch_states(catalog: pd.DataFrame) -> tuple[np.ndarray, np.ndarray]:
    """(et0_s, states_km) of catalogue rows from their osculating elements (mu = GM_Sun)."""
    S = elements.kepler_to_cartesian(catalog["a_au"].to_numpy() * AU_KM, catalog["e"].to_numpy(),
                                     catalog["i_deg"].to_numpy(), catalog["node_deg"].to_numpy(),
                                     catalog["peri_deg"].to_numpy(), catalog["M_deg"].to_numpy(), GM_SUN)
    return ts.jd_to_et(catalog["epoch_tdb_jd"].to_numpy()), S


def diameter_m(H, albedo):
    """D = 1329 km / sqrt(p_v) * 10^(-H/5), in metres."""
    return 1329e3 / np.sqrt(albedo) * 10.0 ** (-np.asarray(H, dtype=float) / 5.0)


def close_approaches(catalog: pd.DataFrame, ctx, start_tdb_jd: float, end_tdb_jd: float, dist_max_au: float,
                     rtol: float, chunk: int = 200, albedo_default: float = 0.154):
    """Every Earth-distance minimum below ``dist_max_au`` in the window, for every row.

    Returns (table, n_failed) - orbits whose propagation failed are counted
    and logged with their designation, not dropped silently.
    """
    et0, S = epoch_states(catalog)
    a, b = ts.jd_to_et(start_tdb_jd), ts.jd_to_et(end_tdb_jd)
    parts, failed = [], []
    prog = Progress(log, len(catalog), "orbits propagated")
    for lo in range(0, len(catalog), chunk):
        hi = min(lo + chunk, len(catalog))
        r = find_encounters(ctx, et0[lo:hi], S[lo:hi], a, b, dist_max_au * AU_KM, rtol=rtol)
        for k in np.nonzero(r["status"] != 0)[0]:
            failed.append(catalog["designation"].iloc[lo + k])
            log.warning("propagation of %s failed (status %d): encounters incomplete",
                        catalog["designation"].iloc[lo + k], r["status"][k])
        if r["index"].size:
            rows = catalog.iloc[lo + r["index"]]
            df = pd.DataFrame({
                "designation": rows["designation"].to_numpy(),
                "packed": rows["packed"].to_numpy(),
                "H": rows["H"].to_numpy(),
                "ca_tdb_jd": ts.et_to_jd(r["et_s"]),
                "ca_dist_km": r["dist_km"],
                "ca_dist_au": r["dist_km"] / AU_KM,
                "v_rel_kms": r["v_rel_kms"],
            })
            for c, col in enumerate(STATE_COLS):
                df[col] = r["state"][:, c]
            parts.append(df)
        prog.update(hi - lo)
    cols = ["designation", "packed", "H", "ca_tdb_jd", "ca_dist_km", "ca_dist_au", "v_rel_kms"] + STATE_COLS
    out = pd.concat(parts, ignore_index=True) if parts else pd.DataFrame(columns=cols)
    out["ca_utc"] = ts.tdb_jd_to_utc_iso(out["ca_tdb_jd"].to_numpy()) if len(out) else pd.Series(dtype=str)
    out["diameter_m"] = diameter_m(out["H"].to_numpy(), albedo_default)
    out = out.sort_values(["ca_tdb_jd", "designation"]).reset_index(drop=True)
    order = ["designation", "packed", "ca_tdb_jd", "ca_utc", "ca_dist_au", "ca_dist_km", "v_rel_kms", "H",
             "diameter_m"] + STATE_COLS
    return out[order], failed


def select_targets(ca: pd.DataFrame, h_max: float | None, albedo_default: float) -> tuple[pd.DataFrame, dict]:
    """Encounters of asteroids with H <= h_max; diameter from H and albedo.

    Asteroids without H cannot be size-filtered: they are counted and left out. ``h_max`` None: no size cut
    (named targets, ``neoflyby target``: the survey's cut does not apply to an object asked for by name).
    """
    no_h = ca["H"].isna()
    keep = (~no_h) & (ca["H"] <= (np.inf if h_max is None else h_max))
    t = ca[keep].copy()
    t["albedo"] = albedo_default
    t["albedo_source"] = "default"
    t["diameter_m"] = diameter_m(t["H"].to_numpy(), t["albedo"].to_numpy())
    counts = {"encounters_in": int(len(ca)), "kept": int(keep.sum()), "h_above_max": int((~no_h & ~keep).sum()),
              "h_missing": int(no_h.sum())}
    return t.reset_index(drop=True), counts


def ephemerides(targets: pd.DataFrame, catalog: pd.DataFrame, ctx, half_window_days: float, step_hours: float,
                rtol: float) -> pd.DataFrame:
    """States of every target around each of its encounters (see ephemerides.encounter_grid)."""
    sub = _catalog_rows(catalog, targets)
    et0, S = epoch_states(sub)
    parts = []
    prog = Progress(log, len(targets), "encounter ephemerides")
    for k, (_, row) in enumerate(targets.iterrows()):
        g = encounter_grid(float(ts.jd_to_et(row["ca_tdb_jd"])), row["ca_dist_km"], row["v_rel_kms"],
                           half_window_days, step_hours)
        Y = sample_orbit(ctx, float(et0[k]), S[k], g, rtol=rtol)
        df = pd.DataFrame(Y, columns=STATE_COLS)
        df.insert(0, "tdb_jd", ts.et_to_jd(g))
        df.insert(0, "ca_tdb_jd", row["ca_tdb_jd"])
        df.insert(0, "designation", row["designation"])
        parts.append(df)
        prog.update()
    cols = ["designation", "ca_tdb_jd", "tdb_jd"] + STATE_COLS
    return pd.concat(parts, ignore_index=True) if parts else pd.DataFrame(columns=cols)


def _catalog_rows(catalog: pd.DataFrame, targets: pd.DataFrame) -> pd.DataFrame:
    """Catalogue rows in the order of ``targets`` (KeyError names a missing designation)."""
    cat = catalog.set_index("designation", drop=False)
    missing = sorted(set(targets["designation"]) - set(cat.index))
    if missing:
        raise KeyError(f"targets not in the catalogue: {missing[:5]} ({len(missing)} in all)")
    return cat.loc[targets["designation"].to_numpy()].reset_index(drop=True)


def _last_obs_et(last_obs) -> float:
    if last_obs is None or pd.isna(last_obs):
        return np.nan
    s = str(last_obs)
    return float(ts.jd_to_et(ts.utc_to_tdb_jd(f"{s[:4]}-{s[4:6]}-{s[6:8]}")))


def covariances(targets: pd.DataFrame, catalog: pd.DataFrame, ctx, n_sim_obs: int, min_elongation_deg: float,
                default_rms_arcsec: float, prior_sigma_pos_au: float, prior_sigma_vel_kms: float) -> pd.DataFrame:
    """Modelled a priori covariance of every target at each close-approach epoch."""
    sub = _catalog_rows(catalog, targets)
    et0, S = epoch_states(sub)
    rows = []
    prog = Progress(log, len(targets), "covariances")
    sim = cov.Simulation(n_sim_obs, min_elongation_deg, default_rms_arcsec, prior_sigma_pos_au * AU_KM,
                         prior_sigma_vel_kms, load_tables().et_min_s + 86400.0)
    for k, (_, row) in enumerate(targets.iterrows()):
        c = sub.iloc[k]
        et_ca = float(ts.jd_to_et(row["ca_tdb_jd"]))
        record = cov.Record(float(c["arc_days"]), None if pd.isna(c["n_obs"]) else int(c["n_obs"]),
                            None if pd.isna(c["rms_arcsec"]) else float(c["rms_arcsec"]), _last_obs_et(c["last_obs"]))
        P, diag = cov.modelled_covariance(ctx, float(et0[k]), S[k], et_ca, record, sim)
        rec = {"designation": row["designation"], "ca_tdb_jd": row["ca_tdb_jd"], "epoch_tdb_jd": row["ca_tdb_jd"]}
        rec.update({k: v for k, v in zip(COV_COLS, P.ravel())})
        rec["sigma3_pos_km"] = cov.sigma3_position_km(P)
        rec["source"] = cov.METHOD
        rec["n_sim_obs"] = diag["n_sim_obs"]
        rec["arc_start_tdb_jd"] = float(ts.et_to_jd(diag["arc_start_et_s"]))
        rec["arc_end_tdb_jd"] = float(ts.et_to_jd(diag["arc_end_et_s"]))
        rec["rms_used_arcsec"] = diag["rms_used_arcsec"]
        rows.append(rec)
        prog.update()
    cols = ["designation", "ca_tdb_jd", "epoch_tdb_jd"] + COV_COLS + ["sigma3_pos_km", "source", "n_sim_obs",
                                                                      "arc_start_tdb_jd", "arc_end_tdb_jd", "rms_used_arcsec"]
    return pd.DataFrame(rows, columns=cols)
