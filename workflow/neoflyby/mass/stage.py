"""Mass stage tables (study 03 section 5): LIDAR runs, flyby-distance Monte Carlo, dual-flyby mass fits.

Tables in, tables out; no file I/O (the rule scripts ``scripts/mass_*.py``
read, call these, write). Every random draw comes from ``generator(seed, ...)``
with a fixed per-job key, so results do not depend on the number of workers.

Units: ranges km, energies uJ, noise mm (ISR) / m (direct ranging), masses kg,
speeds km/s; times s; frame heliocentric ECLIPJ2000 (the flyby geometry of
:func:`neoflyby.tours.members.geometry`).
"""

from __future__ import annotations

import itertools

import logging

import numpy as np
import pandas as pd

from ..seeds import generator
from ..runlog import Progress
from ..parallel import pmap
from . import dual_flyby as dfm
from . import lidar as L

log = logging.getLogger("neoflyby")


def lidar_tables(lid: "L.Lidar", rg: dict, isr: dict, seed: int, threads: int):
    """Direct ranging (detection probability and range error per energy and range, thresholds from dark runs:
    mean + ``threshold_sigma`` standard deviations), the largest range per energy and detection level, and the
    two-way ISR single-measurement noise per range (03 sections 5.1-5.3.1, Eqs. 4-12).
    Returns (ranging, max_range, isr) DataFrames."""
    ranges = list(rg["ranges_km"])
    energies = list(rg["energies_uj"])

    def dark(k_r):
        k, R = k_r
        rng = generator(seed, 1, k)
        return [L.simulate_ranging(lid, 0.0, R, rg["diameter_m"], rng)[0] for _ in range(rg["n_dark"])]

    def pulses(args):
        ke, kr, E, R = args
        rng = generator(seed, 2, ke, kr)
        return [L.simulate_ranging(lid, E * 1e-6, R, rg["diameter_m"], rng) for _ in range(rg["n_pulses"])]

    def isr_run(args):
        k, R = args
        rng = generator(seed, 3, k)
        return [L.simulate_isr(lid, isr["energy_uj"] * 1e-6, R, rng) for _ in range(isr["n_pulses"])]

    darks = pmap(dark, list(enumerate(ranges)), threads, Progress(log, len(ranges), "dark-gate runs").update)
    thr = {R: float(np.mean(a) + rg["threshold_sigma"] * np.std(a, ddof=1)) for R, a in zip(ranges, darks)}
    for R in ranges:
        log.info("dark threshold at %.0f km: %.4g triggers/bin (%d dark gates, %.1f sigma)", R, thr[R],
                 rg["n_dark"], rg["threshold_sigma"])
    jobs = [(ke, kr, E, R) for ke, E in enumerate(energies) for kr, R in enumerate(ranges)]
    res = pmap(pulses, jobs, threads, Progress(log, len(jobs), "ranging runs (energy x range)").update)
    rows = []
    for (ke, kr, E, R), out in zip(jobs, res):
        a = np.array(out)
        det = a[:, 0] > thr[R]
        err_m = (a[det, 1] - R) * 1e3
        rows.append({"energy_uj": E, "range_km": R, "p_detect": float(det.mean()), "threshold": thr[R],
                     "n_pulses": len(a), "range_err_mean_m": float(err_m.mean()) if det.any() else np.nan,
                     "range_err_sigma_m": float(err_m.std(ddof=1)) if det.sum() > 1 else np.nan})
    ranging = pd.DataFrame(rows)
    # maximum range per energy and detection probability (max_range: every shorter range passes too)
    mx = []
    for E in energies:
        sub = ranging[ranging.energy_uj == E].sort_values("range_km")
        for lvl in rg["p_detect_levels"]:
            mx.append({"energy_uj": E, "p_detect_level": lvl,
                       "max_range_km": max_range(sub["range_km"], sub["p_detect"], lvl)})
    maxr = pd.DataFrame(mx)
    for _, r in maxr.iterrows():
        log.info("E %.0f uJ, P_det >= %.2f: max range %.0f km", r.energy_uj, r.p_detect_level, r.max_range_km)
    ires = pmap(isr_run, list(enumerate(isr["ranges_km"])), threads,
                Progress(log, len(isr["ranges_km"]), "ISR runs").update)
    irows = []
    for R, out in zip(isr["ranges_km"], ires):
        a = np.array(out)
        err_mm = a[:, 1] * 1e3
        irows.append({"range_km": R, "energy_uj": isr["energy_uj"], "n_pulses": len(a),
                      "isr_sigma_mm": float(err_mm.std(ddof=1)), "isr_bias_mm": float(err_mm.mean()),
                      "amplitude_median": float(np.median(a[:, 0])), "pulse_ps": lid.pulse_ps, "bin_ps": lid.bin_ps,
                      "jitter_ps": lid.jitter_ps, "isr_divergence_rad": lid.isr_divergence_rad,
                      "aperture_diam_m": lid.aperture_diam_m, "n_px": lid.n_px, "dcr_hz": lid.dcr_hz,
                      "eta_q": lid.eta_q})
        log.info("ISR at %.1f km: sigma %.3f mm, bias %.3f mm (%d pulses of %.2g uJ)", R, irows[-1]["isr_sigma_mm"],
                 irows[-1]["isr_bias_mm"], len(a), isr["energy_uj"])
    return ranging, maxr, pd.DataFrame(irows)


def window(fl: dict) -> "dfm.Window":
    """The ranging window of the mass settings (``mass.flyby``): before/after the flyby, cadence (s)."""
    return dfm.Window(fl["before_days"] * 86400.0, fl["after_days"] * 86400.0, fl["cadence_s"])


def sensitivity_tables(geo: pd.DataFrame, fl: dict, se: dict, seed: int, threads: int):
    """True flyby distance under initial-condition errors (03 section 5.3.2 set-up): ``n_runs`` flybys per
    (asteroid, mass) with identical 5 km / 10 cm/s errors on both spacecraft; the most likely distance is the
    density maximum. Returns (runs, summary) DataFrames."""
    win = window(fl)

    def run(args):
        km, kk, mass = args
        g = geo.iloc[km]
        rng = generator(seed, 10, km, kk)
        return dfm.flyby_distances(dfm.Flyby(g.r_km, g.v_ast_kms, g.v_sc_kms, fl["flyby_km"], mass), se["sigma_pos_km"],
                                   se["sigma_vel_kms"], win, rng, se["n_runs"])

    jobs = [(km, kk, float(m)) for km in range(len(geo)) for kk, m in enumerate(se["masses_kg"])]
    res = pmap(run, jobs, threads, Progress(log, len(jobs), "flyby-distance Monte Carlo (asteroid x mass)").update)
    rows, summ = [], []
    for (km, kk, mass), d in zip(jobs, res):
        des = geo.designation.iat[km]
        rows.append(pd.DataFrame({"designation": des, "true_mass_kg": mass, "run": np.arange(d.size),
                                  "flyby_km": d}))
        mode = dfm.most_likely(d, se["n_grid"])
        summ.append({"designation": des, "true_mass_kg": mass, "most_likely_km": mode,
                     "median_km": float(np.median(d)), "p05_km": float(np.percentile(d, 5)),
                     "p95_km": float(np.percentile(d, 95)), "min_km": float(d.min()), "n_runs": int(d.size),
                     "v_rel_kms": float(geo.vflyby_kms.iat[km])})
        log.info("%s, %.0e kg: most likely flyby distance %.2f km (median %.2f, 5-95 %% %.2f-%.2f)", des, mass,
                 mode, summ[-1]["median_km"], summ[-1]["p05_km"], summ[-1]["p95_km"])
    return pd.concat(rows, ignore_index=True), pd.DataFrame(summ)


def isr_row(isr: pd.DataFrame, separation_km: float) -> pd.Series:
    """The ISR table's row (``mass/lidar.parquet``) at the range nearest the pair's separation (km)."""
    return isr.iloc[int(np.argmin(np.abs(isr.range_km - separation_km)))]


def isr_noise_mm(isr: pd.DataFrame, separation_km: float) -> tuple[float, float]:
    """(ISR single-measurement noise in mm, the LIDAR-model range in km it was taken at) of :func:`isr_row`."""
    r = isr_row(isr, separation_km)
    return float(r["isr_sigma_mm"]), float(r["range_km"])


def estimate_tables(geo: pd.DataFrame, isr: pd.DataFrame, sens: pd.DataFrame, fl: dict, seed: int, threads: int):
    """Grid-search mass fits of simulated dual flybys (03 section 5.3.2, Eqs. 15-16) per asteroid, true mass,
    case (the nominal ``flyby_km`` and the most likely distance of ``sens``) and model side; ``n_noise_runs``
    fits each. Returns (estimates, summary) DataFrames; a mass is measurable when the RMS relative error over
    the noise runs is at most ``measurable_rel_err``."""
    win = window(fl)
    grid = dfm.FitGrid(**fl["fit"])
    sigma_mm, at_km = isr_noise_mm(isr, 2 * fl["flyby_km"])
    log.info("ISR noise %.3f mm (LIDAR model at %.1f km)", sigma_mm, at_km)

    def mode_for(des, mass):
        s = sens[sens.designation == des]
        return float(s.iloc[int(np.argmin(np.abs(np.log10(s.true_mass_kg) - np.log10(mass))))]["most_likely_km"])

    # one job per flyby (asteroid, mass, case): its model sides share the model ranges of its test masses
    # (dual_flyby.ModelRanges); each side keeps its own generator, so the estimates are those of one job
    # per side
    sides = tuple(fl["model_side"])
    jobs = []
    for km in range(len(geo)):
        des = geo.designation.iat[km]
        for kk, m in enumerate(fl["masses_kg"]):
            jobs.append((km, kk, float(m), float(fl["flyby_km"]), "nominal"))
            jobs.append((km, kk, float(m), mode_for(des, m), "most_likely"))

    def run(args):
        km, kk, mass, dist, case = args
        g = geo.iloc[km]
        # the noise-free side keeps the seeds it had before Eq. 16 was added; Eq. 16 draws its own stream
        rngs = tuple(generator(seed, 20, km, kk, 0 if case == "nominal" else 1,
                               *(() if side == "noise_free" else (1,))) for side in sides)
        info = {}
        out = dfm.estimate(dfm.Flyby(g.r_km, g.v_ast_kms, g.v_sc_kms, dist, mass), sigma_mm, win, grid, rngs,
                           fl["n_noise_runs"], sides, info)
        return out, info

    res = pmap(run, jobs, threads, Progress(log, len(jobs), "mass fits (asteroid x mass x case, every model side)").update)
    rows = []
    by_job = {(km, kk, case): (mass, dist, out) for (km, kk, mass, dist, case), out in zip(jobs, res)}
    # rows in the order asteroid, mass, side, case, run
    for km, kk, side, case in itertools.product(range(len(geo)), range(len(fl["masses_kg"])), sides,
                                                ("nominal", "most_likely")):
        mass, dist, ((est_by_side, signal_mm), info) = by_job[(km, kk, case)]
        for r, e in enumerate(est_by_side[side]):
            rows.append({"designation": geo.designation.iat[km], "diameter_m": geo.diameter_m.iat[km],
                         "true_mass_kg": mass, "flyby_km": dist, "case": case, "model_side": side,
                         "v_rel_kms": geo.vflyby_kms.iat[km],
                         "run": r, "est_mass_kg": e, "rel_err": (e - mass) / mass, "signal_mm": signal_mm,
                         "isr_sigma_mm": sigma_mm, "model_dev_mm": info["model_dev_km"] * 1e6,
                         "model_interpolated": info["interpolated"], "model_propagations": info["n_propagations"]})
    est = pd.DataFrame(rows)
    n_interp = sum(info["interpolated"] for _, info in res)
    log.info("model ranges: interpolated in GM (%d nodes) for %d of %d flybys, largest deviation from the truth "
             "propagation %.2g mm; %d flybys propagated every test mass (interpolant off, or over %.0e mm)",
             grid.n_nodes, n_interp, len(jobs), float(est.model_dev_mm.max()), len(jobs) - n_interp,
             dfm.INTERPOLANT_TOL_KM * 1e6)
    g = est.groupby(["designation", "case", "model_side", "true_mass_kg"])
    summ = g.agg(flyby_km=("flyby_km", "first"), v_rel_kms=("v_rel_kms", "first"), signal_mm=("signal_mm", "first"),
                 rel_err_rms=("rel_err", lambda x: float(np.sqrt(np.mean(np.square(x))))),
                 rel_err_max=("rel_err", lambda x: float(np.max(np.abs(x))))).reset_index()
    summ["measurable"] = summ["rel_err_rms"] <= fl["measurable_rel_err"]
    for (des, case, side), s in summ.groupby(["designation", "case", "model_side"]):
        low = mass_floor(s.true_mass_kg, s.measurable)
        log.info("%s (%s, model side %s, %.2f km, %.2f km/s): mass floor %s", des, case, side,
                 s.flyby_km.iat[0], s.v_rel_kms.iat[0], f"{low:.0e} kg" if np.isfinite(low) else "none in the grid")
    return est, summ


def max_range(ranges_km, p_detect, level: float) -> float:
    """Largest range (km) of the leading run of ``ranges_km`` (ascending) with detection probability >= ``level``;
    0 when the shortest already fails: a range counts only when every shorter one does too, so that a false
    alarm at long range is not a reach (study 03 section 5.3.1, Fig. 21)."""
    out = 0.0
    for r, q in zip(ranges_km, p_detect):
        if q < level:
            break
        out = float(r)
    return out


def mass_floor(masses, passes) -> float:
    """The mass floor of a grid of true masses (kg): the lowest grid mass from which every larger grid mass
    passes (is measurable); nan when the largest fails. A low mass that passes by a lucky noise draw below a
    failing one does not lower it."""
    m = np.asarray(masses, dtype=float)
    o = np.argsort(m)
    m, ok = m[o], np.asarray(passes, dtype=bool)[o]
    if not len(m) or not ok[-1]:
        return float("nan")
    k = len(ok) - 1
    while k > 0 and ok[k - 1]:
        k -= 1
    return float(m[k])
