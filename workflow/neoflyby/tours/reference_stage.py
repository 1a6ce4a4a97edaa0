"""Reference-tour stage (study 03 section 3.4): choose, optimise and close the low-thrust reference tour.

Tables in, tables out (``scripts/tours_reference_tour.py`` reads and writes).
Candidates are the best-ranked sequences, each with its cheapest Earth
(C3 = 0) to initial-orbit transfer durations by a Lambert proxy, ordered as
the study does - most asteroids, most large ones, then the lowest impulsive
cost including that transfer (its Fig. 9 proxy); a transfer whose proxy
exceeds ``proxy_max_share`` of the engine's T/m x duration is not tried. The
first candidate whose collocation converges and whose controls close on the
flown trajectory within ``validation_max_km`` wins
(:func:`neoflyby.tours.reference_tour.closed`); when none does, the run goes
on with an empty node table and facts that say so (:func:`unvalidated`).

Frame heliocentric ecliptic J2000 (planar), km, km/s, kg; TDB Julian days.
"""

from __future__ import annotations

import logging

import numpy as np
import pandas as pd

from .. import timescales as ts
from ..constants import AU_KM
from ..ephem.de421 import helio_ecl_state
from ..runlog import Progress
from . import members, phasing
from . import reference_tour as rt
from .search import lambert_options

log = logging.getLogger("neoflyby")


def reference_tour(seq: pd.DataFrame, cat: pd.DataFrame, orbits: pd.DataFrame, q: dict):
    """(node table, facts) of the reference tour from the sequences, the tour catalogue and the initial orbits;
    ``q``: the ``tours.reference_tour`` settings. When no candidate converges and closes: an empty node table
    and facts that say so (:func:`unvalidated`)."""
    orbits = orbits.set_index("initial_orbit_id")
    # candidates: the best-ranked sequences, each with every transfer duration, ordered as the study does -
    # most asteroids, most large ones, then the lowest impulsive cost including an Earth -> IO Lambert
    # transfer (C3 = 0 departure; the study's Fig. 9 proxy); the first that converges and validates wins
    ranked = members.ranked(seq)
    if q["members"]:
        want = list(q["members"])
        ranked = ranked[[list(m) == want for m in ranked["members"]]]
        if ranked.empty:
            raise ValueError(f"tours.reference_tour.members = {want}: no kept sequence has exactly these members")
        log.info("tours.reference_tour.members: %d kept sequences visit %s", len(ranked), ", ".join(want))
    ranked = ranked.head(q["max_candidates"])
    cands = []
    n_skipped = 0
    for k, row in ranked.iterrows():
        io = orbits.loc[int(row["initial_orbit_id"])]
        t0 = float(row["start_tdb_jd"])
        io_s = phasing.io_states(io.a_au, io.e, io.argp_deg, [row["m0_deg"]], t0, [t0])[0, 0]
        best_here = []
        for days in np.arange(q["transfer_days_min"], q["transfer_days_max"] + 1e-9, q["transfer_step_days"]):
            E = helio_ecl_state(399, float(ts.jd_to_et(t0 - days)))
            opts = lambert_options(np.append(E[:2], 0.0), np.append(io_s[:2], 0.0), days * 86400.0, 2)
            proxy = min((np.linalg.norm(v1[:2] - E[3:5]) + np.linalg.norm(v2[:2] - io_s[3:5]) for v1, v2, _ in opts),
                        default=np.inf)
            best_here.append((proxy, float(days), E))
        best_here.sort(key=lambda x: x[0])
        for proxy, days, E in best_here[: q["transfers_per_sequence"]]:
            # the engine's own limit: thrusting all the way at the 1 au level gives T/m * t; a transfer whose
            # impulsive proxy needs more than proxy_max_share of that is not attempted
            cap = q["thrust_1au_mn"] * 1e-3 / q["mass_kg"] * days * 86400.0 / 1000.0
            if proxy > q["proxy_max_share"] * cap:
                n_skipped += 1
                continue
            cands.append((-int(row["n_asteroids"]), -int(row["n_large"]), proxy + float(row["dv_total_kms"]), k, days,
                          proxy, E, io_s))
    cands.sort(key=lambda c: c[:3])
    log.info("%d candidates (sequence, transfer duration) to optimise; %d left out by the thrust-capability "
             "screen (Lambert proxy > %.2f x T/m x duration)", len(cands), n_skipped, q["proxy_max_share"])
    best = None
    tried = []
    engine = rt.Engine(q["thrust_1au_mn"] * 1e-3, q["isp_s"], q["mass_kg"])
    # the search stops at the first validated tour: the count is of candidates tried, the ETA that of trying all
    prog = Progress(log, len(cands), "reference-tour candidates tried (of at most)")
    for *_, k, days, proxy, E, io_s in prog.counted(cands):
        row = ranked.loc[k]
        geo = members.geometry(row, cat)
        t0 = float(row["start_tdb_jd"])
        earth = np.array([E[0], E[1], E[3], E[4]])
        io_planar = np.array([io_s[0], io_s[1], io_s[3], io_s[4]])
        t_ev = np.array([t0 - days, t0, *geo.flyby_tdb_jd])
        r_ev = [earth[:2], io_planar[:2], *[r[:2] for r in geo.r_km]]
        try:
            tour = rt.Tour(t_ev, r_ev, io_planar)
            res = rt.optimise(tour, earth, engine, q["interval_days"], q["ipopt_max_iter"], q["ipopt_tol"])
        except RuntimeError as exc:
            log.warning("sequence %d, transfer of %.0f days: %s", k, days, exc)
            tried.append({"rank": int(k), "transfer_days": days, "status": str(exc)})
            continue
        converged = res.status in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
        log.info("sequence %d (%s), transfer of %.0f days (Lambert proxy %.2f km/s): %s after %d iterations, "
                 "dV %.3f km/s, collocation re-flown open loop: misses per leg %s km (cumulative from the Earth "
                 "%s km)", k, ", ".join(row["members"]), days, proxy, res.status, res.iterations, res.dv_kms,
                 np.array2string(res.misses_km, precision=1), np.array2string(res.misses_cum_km, precision=1))
        entry = {"rank": int(k), "transfer_days": days, "status": res.status, "dv_kms": res.dv_kms,
                 "lambert_proxy_kms": float(proxy), "collocation_max_miss_km": float(res.misses_cum_km.max())}
        if converged:
            try:
                closed, cl = rt.closed(res, tour, engine, q["close_km"])
            except RuntimeError as exc:
                log.warning("sequence %d, transfer of %.0f days: closure failed: %s", k, days, exc)
                tried.append(entry | {"status": f"closure failed: {exc}"})
                continue
            log.info("closure on the flown trajectory: misses %s km, initial-orbit velocity miss %.2e km/s, "
                     "Newton iterations per phase %s, largest control change %.2e of T_max, dV %.3f -> %.3f km/s",
                     np.array2string(cl.misses_km, precision=4), cl.io_dv_miss_kms, cl.iterations, cl.du_max,
                     res.dv_kms, closed.dv_kms)
            entry |= {"dv_kms": closed.dv_kms, "max_miss_km": float(cl.misses_km.max())}
            tried.append(entry)
            if bool(np.all(cl.misses_km <= q["validation_max_km"])):
                best = (days, closed, row, res, cl)
                break
            continue
        tried.append(entry)
    if best is None:
        return unvalidated(ranked, cands, tried, n_skipped)
    days, res, tour, nlp, cl = best
    thr = res.throttle
    tmax = q["thrust_1au_mn"] * (AU_KM / np.hypot(res.state[:, 0], res.state[:, 1])) ** 2
    df = pd.DataFrame({"t_tdb_jd": res.t_jd, "utc": ts.tdb_jd_to_utc_iso(res.t_jd), "phase": res.phase,
                       "x_km": res.state[:, 0], "y_km": res.state[:, 1], "vx_kms": res.state[:, 2],
                       "vy_kms": res.state[:, 3], "mass_kg": res.state[:, 4], "ux": res.u[:, 0], "uy": res.u[:, 1],
                       "throttle": thr, "thrust_mn": tmax * np.hypot(res.u[:, 0], res.u[:, 1]),
                       "arc": np.where(thr > q["arc_throttle"], "thrust", "coast")})
    # thrust-arc durations (trapezoid on the node grid)
    dt = np.diff(res.t_jd)
    on = (thr[:-1] > q["arc_throttle"]) | (thr[1:] > q["arc_throttle"])
    facts = {"validated": True, "status": "validated", "members": list(tour["members"]), "start_tdb_jd": float(tour["start_tdb_jd"]),
             "initial_orbit_id": int(tour["initial_orbit_id"]), "m0_deg": float(tour["m0_deg"]), "transfer_days": days, "dv_total_kms": res.dv_kms,
             "propellant_kg": res.propellant_kg, "duration_days": float(res.t_jd[-1] - res.t_jd[0]),
             "launch_utc": str(df.utc.iat[0]), "thrust_days": float(dt[on].sum()),
             "impulsive_dv_kms": float(tour["dv_total_kms"]), "ipopt_status": res.status,
             "validation_miss_km": [float(x) for x in cl.misses_km],
             "io_velocity_miss_kms": cl.io_dv_miss_kms, "closure_iterations": cl.iterations,
             "closure_du_max": cl.du_max, "collocation_dv_kms": nlp.dv_kms,
             "collocation_miss_km": [float(x) for x in nlp.misses_km],
             "collocation_miss_cumulative_km": [float(x) for x in nlp.misses_cum_km], "tried": tried}
    log.info("reference tour: launch %s, %.0f days, dV %.3f km/s (impulsive tree-search estimate %.3f km/s "
             "without the Earth transfer), thrusting %.0f days", facts["launch_utc"], facts["duration_days"],
             res.dv_kms, tour["dv_total_kms"], facts["thrust_days"])
    return df, facts


NODE_COLUMNS = ["t_tdb_jd", "utc", "phase", "x_km", "y_km", "vx_kms", "vy_kms", "mass_kg", "ux", "uy", "throttle",
                "thrust_mn", "arc"]


def unvalidated(ranked: pd.DataFrame, cands: list, tried: list, n_skipped: int):
    """(empty node table, facts) when no candidate converged and closed (or none was left to try): the run goes
    on, and the facts say so (``validated`` False, ``status`` the reason, ``tried`` every attempt). A thinned or
    small catalogue is not bad input (issue 32 point 5: ``tours.catalog_stride: 4`` had no tour among its 6
    candidates and stopped the run). The facts still name a sequence (members, start, initial orbit, m0): the
    first candidate in the stage's order (most asteroids, most large ones, lowest impulsive cost with the
    Earth transfer), or the best-ranked sequence when the thrust screen left none; the mass and approach rules
    use its impulsive tree-search geometry, as they use the reference tour's. With no sequence at all they
    name none, and those rules say so."""
    status = (f"no converged, validated low-thrust reference tour among {len(cands)} candidates "
              f"(tours.reference_tour.max_candidates x transfers_per_sequence; {n_skipped} left out by the "
              f"thrust-capability screen)")
    log.warning("%s: the tours' downstream rules use the best-ranked sequence's impulsive geometry", status)
    facts = {"validated": False, "status": status, "tried": tried}
    if len(ranked):
        top = ranked.loc[cands[0][3]] if cands else ranked.iloc[0]     # the first candidate the stage would fly
        facts |= {"members": list(top["members"]), "start_tdb_jd": float(top["start_tdb_jd"]),
                  "initial_orbit_id": int(top["initial_orbit_id"]), "m0_deg": float(top["m0_deg"]),
                  "impulsive_dv_kms": float(top["dv_total_kms"])}
    dtypes = {"utc": "str", "arc": "str", "phase": "int64"}
    return pd.DataFrame({c: pd.Series(dtype=dtypes.get(c, "float64")) for c in NODE_COLUMNS}), facts
