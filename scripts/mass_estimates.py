"""Rule `mass_estimates`: grid-search mass fits of simulated dual flybys (study 03 §5.3.2, Eqs. 15-16), per model side."""
import numpy as np
import pandas as pd

from neoflyby.io import provenance, read_meta, read_parquet, write_parquet
from neoflyby.runlog import rule_logging
from neoflyby.mass import dual_flyby as dfm
from neoflyby.tours import members
from neoflyby.tours.parallel import pmap, rng_for

sm = snakemake  # noqa: F821
p = sm.params
fl = p.flyby
win = dfm.Window(fl["before_days"] * 86400.0, fl["after_days"] * 86400.0, fl["cadence_s"])
grid = dfm.FitGrid(**fl["fit"])

with rule_logging(sm.log[0], "mass_estimates") as log:
    tour = members.reference(read_parquet(sm.input.sequences), read_meta(sm.input.reference)["facts"])
    geo = members.geometry(tour, read_parquet(sm.input.catalog))
    isr = read_parquet(sm.input.isr)
    # noise of one ISR measurement at the range nearest the pair's separation (2 x flyby distance)
    sep = 2 * fl["flyby_km"]
    sigma_mm = float(isr.iloc[int(np.argmin(np.abs(isr.range_km - sep)))]["isr_sigma_mm"])
    log.info("ISR noise %.3f mm (LIDAR model at %.1f km)", sigma_mm, isr.range_km.iloc[int(np.argmin(np.abs(isr.range_km - sep)))])
    sens = read_parquet(sm.input.sensitivity)

    def mode_for(des, mass):
        s = sens[sens.designation == des]
        return float(s.iloc[int(np.argmin(np.abs(np.log10(s.true_mass_kg) - np.log10(mass))))]["most_likely_km"])

    jobs = []
    for km in range(len(geo)):
        des = geo.designation.iat[km]
        for kk, m in enumerate(fl["masses_kg"]):
            for side in fl["model_side"]:
                jobs.append((km, kk, float(m), float(fl["flyby_km"]), "nominal", side))
                jobs.append((km, kk, float(m), mode_for(des, m), "most_likely", side))

    def run(args):
        km, kk, mass, dist, case, side = args
        g = geo.iloc[km]
        # the noise-free side keeps the seeds it had before Eq. 16 was added; Eq. 16 draws its own stream
        rng = rng_for(p.seed, 20, km, kk, 0 if case == "nominal" else 1, *(() if side == "noise_free" else (1,)))
        est, signal_mm = dfm.estimate(g.r_km, g.v_ast_kms, g.v_sc_kms, dist, mass, sigma_mm, win, grid, rng,
                                      fl["n_noise_runs"], side)
        return est, signal_mm

    res = pmap(run, jobs, sm.threads)
    rows = []
    for (km, kk, mass, dist, case, side), (est, signal_mm) in zip(jobs, res):
        for r, e in enumerate(est):
            rows.append({"designation": geo.designation.iat[km], "diameter_m": geo.diameter_m.iat[km],
                         "true_mass_kg": mass, "flyby_km": dist, "case": case, "model_side": side,
                         "v_rel_kms": geo.vflyby_kms.iat[km],
                         "run": r, "est_mass_kg": e, "rel_err": (e - mass) / mass, "signal_mm": signal_mm,
                         "isr_sigma_mm": sigma_mm})
    est = pd.DataFrame(rows)
    g = est.groupby(["designation", "case", "model_side", "true_mass_kg"])
    summ = g.agg(flyby_km=("flyby_km", "first"), v_rel_kms=("v_rel_kms", "first"), signal_mm=("signal_mm", "first"),
                 rel_err_rms=("rel_err", lambda x: float(np.sqrt(np.mean(np.square(x))))),
                 rel_err_max=("rel_err", lambda x: float(np.max(np.abs(x))))).reset_index()
    summ["measurable"] = summ["rel_err_rms"] <= fl["measurable_rel_err"]
    for (des, case, side), s in summ.groupby(["designation", "case", "model_side"]):
        ok = s[s.measurable]
        log.info("%s (%s, model side %s, %.2f km, %.2f km/s): lowest measurable mass %s", des, case, side,
                 s.flyby_km.iat[0], s.v_rel_kms.iat[0], f"{ok.true_mass_kg.min():.0e} kg" if len(ok) else "none in the grid")
    up = read_meta(sm.input.sequences)
    cfg = {"flyby": dict(fl), "seed": p.seed, "upstream": up.get("config")}
    units = {"true_mass_kg": "kg", "est_mass_kg": "kg", "flyby_km": "km", "v_rel_kms": "km/s", "signal_mm": "mm"}
    write_parquet(est, sm.output.estimates, provenance("mass_estimates", cfg, up.get("inputs", {}), units,
                                                       counts={"fits": len(est)}))
    write_parquet(summ, sm.output.summary, provenance("mass_summary", cfg, up.get("inputs", {}), units,
                                                      criterion=f"measurable: RMS relative error over "
                                                                f"{fl['n_noise_runs']} noise runs <= "
                                                                f"{fl['measurable_rel_err']}"))
