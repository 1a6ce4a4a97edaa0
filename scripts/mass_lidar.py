"""Rule `lidar`: SPAD LIDAR model runs - direct asteroid ranging and two-way ISR noise (study 03 §5.1-5.3.1)."""
import dataclasses

import numpy as np
import pandas as pd

from neoflyby.io import provenance, write_parquet
from neoflyby.runlog import rule_logging
from neoflyby.mass import lidar as L
from neoflyby.tours.parallel import pmap, rng_for

sm = snakemake  # noqa: F821
p = sm.params
lid = L.Lidar(**p.lidar)
rg, isr = p.ranging, p.isr


def dark(k_r):
    k, R = k_r
    rng = rng_for(p.seed, 1, k)
    return [L.simulate_ranging(lid, 0.0, R, rg["diameter_m"], rng)[0] for _ in range(rg["n_dark"])]


def pulses(args):
    ke, kr, E, R = args
    rng = rng_for(p.seed, 2, ke, kr)
    return [L.simulate_ranging(lid, E * 1e-6, R, rg["diameter_m"], rng) for _ in range(rg["n_pulses"])]


def isr_run(args):
    k, R = args
    rng = rng_for(p.seed, 3, k)
    return [L.simulate_isr(lid, isr["energy_uj"] * 1e-6, R, rng) for _ in range(isr["n_pulses"])]


with rule_logging(sm.log[0], "lidar") as log:
    ranges = list(rg["ranges_km"])
    energies = list(rg["energies_uj"])
    darks = pmap(dark, list(enumerate(ranges)), sm.threads)
    thr = {R: float(np.mean(a) + rg["threshold_sigma"] * np.std(a, ddof=1)) for R, a in zip(ranges, darks)}
    for R in ranges:
        log.info("dark threshold at %.0f km: %.4g triggers/bin (%d dark gates, %.1f sigma)", R, thr[R],
                 rg["n_dark"], rg["threshold_sigma"])
    jobs = [(ke, kr, E, R) for ke, E in enumerate(energies) for kr, R in enumerate(ranges)]
    res = pmap(pulses, jobs, sm.threads)
    rows = []
    for (ke, kr, E, R), out in zip(jobs, res):
        a = np.array(out)
        det = a[:, 0] > thr[R]
        err_m = (a[det, 1] - R) * 1e3
        rows.append({"energy_uj": E, "range_km": R, "p_detect": float(det.mean()), "threshold": thr[R],
                     "n_pulses": len(a), "range_err_mean_m": float(err_m.mean()) if det.any() else np.nan,
                     "range_err_sigma_m": float(err_m.std(ddof=1)) if det.sum() > 1 else np.nan})
    ranging = pd.DataFrame(rows)
    # maximum range per energy and detection probability: largest grid range with p_detect >= level
    # (and every shorter range too)
    mx = []
    for E in energies:
        sub = ranging[ranging.energy_uj == E].sort_values("range_km")
        for lvl in rg["p_detect_levels"]:
            ok = (sub["p_detect"].to_numpy() >= lvl)
            n = int(np.argmin(ok)) if not ok.all() else len(ok)
            mx.append({"energy_uj": E, "p_detect_level": lvl,
                       "max_range_km": float(sub["range_km"].iloc[n - 1]) if n > 0 else 0.0})
    maxr = pd.DataFrame(mx)
    for _, r in maxr.iterrows():
        log.info("E %.0f uJ, P_det >= %.2f: max range %.0f km", r.energy_uj, r.p_detect_level, r.max_range_km)
    ires = pmap(isr_run, list(enumerate(isr["ranges_km"])), sm.threads)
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
    isr_df = pd.DataFrame(irows)
    cfg = {"lidar": dataclasses.asdict(lid), "ranging": dict(rg), "isr": dict(isr), "seed": p.seed}
    units = {"energy_uj": "uJ", "range_km": "km", "isr_sigma_mm": "mm", "range_err_sigma_m": "m"}
    write_parquet(isr_df, sm.output.isr, provenance("lidar_isr", cfg, {}, units))
    write_parquet(ranging, sm.output.ranging, provenance("lidar_ranging", cfg, {}, units))
    write_parquet(maxr, sm.output.max_range, provenance("lidar_max_range", cfg, {}, units))
