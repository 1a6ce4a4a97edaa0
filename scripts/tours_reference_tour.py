"""Rule `reference_tour`: low-thrust optimisation of the chosen tour, Earth departure included (study 03 §3)."""
import numpy as np
import pandas as pd

from neoflyby import timescales as ts
from neoflyby.ephem.de421 import helio_ecl_state
from neoflyby.io import provenance, read_meta, read_parquet, write_parquet
from neoflyby.runlog import rule_logging
from neoflyby.tours import members, phasing
from neoflyby.tours import reference_tour as rt

sm = snakemake  # noqa: F821
p = sm.params
q = p.settings
with rule_logging(sm.log[0], "reference_tour") as log:
    seq = read_parquet(sm.input.sequences)
    tour = members.choose(seq, p.rank)
    geo = members.geometry(tour, read_parquet(sm.input.catalog))
    log.info("reference tour: %s from %s (IO %d, M0 %.0f deg), impulsive dV %.3f km/s", ", ".join(tour["members"]),
             tour["start_utc"], tour["initial_orbit_id"], tour["m0_deg"], tour["dv_total_kms"])
    io = read_parquet(sm.input.orbits).set_index("initial_orbit_id").loc[int(tour["initial_orbit_id"])]
    t0 = float(tour["start_tdb_jd"])
    io_s = phasing.io_states(io.a_au, io.e, io.argp_deg, [tour["m0_deg"]], t0, [t0])[0, 0]
    io_planar = np.array([io_s[0], io_s[1], io_s[3], io_s[4]])
    best = None
    tried = []
    for days in q["transfer_days"]:
        tL = t0 - days
        E = helio_ecl_state(399, float(ts.jd_to_et(tL)))
        earth = np.array([E[0], E[1], E[3], E[4]])
        t_ev = np.array([tL, t0, *geo.flyby_tdb_jd])
        r_ev = [earth[:2], io_planar[:2], *[r[:2] for r in geo.r_km]]
        try:
            res = rt.optimise(t_ev, r_ev, earth, io_planar, q["thrust_1au_mn"] * 1e-3, q["isp_s"], q["mass_kg"],
                              q["nodes_per_phase"], q["ipopt_max_iter"], q["ipopt_tol"])
        except RuntimeError as exc:
            log.warning("transfer of %.0f days: %s", days, exc)
            tried.append({"transfer_days": days, "status": str(exc), "dv_kms": np.nan})
            continue
        ok = res.status in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
        log.info("transfer of %.0f days: %s after %d iterations, dV %.3f km/s, propellant %.3f kg, "
                 "validation misses %s km", days, res.status, res.iterations, res.dv_kms, res.propellant_kg,
                 np.array2string(res.misses_km, precision=1))
        tried.append({"transfer_days": days, "status": res.status, "dv_kms": res.dv_kms,
                      "max_miss_km": float(res.misses_km.max())})
        if ok and (best is None or res.dv_kms < best[1].dv_kms):
            best = (days, res)
    if best is None:
        raise RuntimeError(f"no converged low-thrust reference tour for transfer_days {q['transfer_days']}: {tried}")
    days, res = best
    thr = res.throttle
    tmax = q["thrust_1au_mn"] * (1.495978707e8 / np.hypot(res.state[:, 0], res.state[:, 1])) ** 2
    df = pd.DataFrame({"t_tdb_jd": res.t_jd, "utc": ts.tdb_jd_to_utc_iso(res.t_jd), "phase": res.phase,
                       "x_km": res.state[:, 0], "y_km": res.state[:, 1], "vx_kms": res.state[:, 2],
                       "vy_kms": res.state[:, 3], "mass_kg": res.state[:, 4], "ux": res.u[:, 0], "uy": res.u[:, 1],
                       "throttle": thr, "thrust_mn": tmax * np.hypot(res.u[:, 0], res.u[:, 1]),
                       "arc": np.where(thr > q["arc_throttle"], "thrust", "coast")})
    # thrust-arc durations (trapezoid on the node grid)
    dt = np.diff(res.t_jd)
    on = (thr[:-1] > q["arc_throttle"]) | (thr[1:] > q["arc_throttle"])
    facts = {"members": list(tour["members"]), "transfer_days": days, "dv_total_kms": res.dv_kms,
             "propellant_kg": res.propellant_kg, "duration_days": float(res.t_jd[-1] - res.t_jd[0]),
             "launch_utc": str(df.utc.iat[0]), "thrust_days": float(dt[on].sum()),
             "impulsive_dv_kms": float(tour["dv_total_kms"]), "ipopt_status": res.status,
             "validation_miss_km": [float(x) for x in res.misses_km], "tried": tried}
    log.info("reference tour: launch %s, %.0f days, dV %.3f km/s (impulsive tree-search estimate %.3f km/s "
             "without the Earth transfer), thrusting %.0f days", facts["launch_utc"], facts["duration_days"],
             res.dv_kms, tour["dv_total_kms"], facts["thrust_days"])
    up = read_meta(sm.input.sequences)
    write_parquet(df, sm.output[0], provenance("reference_tour", {"settings": dict(q), "rank": p.rank,
                                                                  "upstream": up.get("config")},
                                               up.get("inputs", {}), {"x_km": "km", "vx_kms": "km/s",
                                                                      "mass_kg": "kg", "thrust_mn": "mN"},
                                               facts=facts))
