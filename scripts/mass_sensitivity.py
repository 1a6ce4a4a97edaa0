"""Rule `mass_sensitivity`: true flyby distance under initial-condition errors (study 03 §5.3.2 set-up)."""
import numpy as np
import pandas as pd

from neoflyby.io import provenance, read_meta, read_parquet, write_parquet
from neoflyby.runlog import rule_logging
from neoflyby.mass import dual_flyby as dfm
from neoflyby.tours import members
from neoflyby.tours.parallel import pmap, rng_for

sm = snakemake  # noqa: F821
p = sm.params
fl, se = p.flyby, p.sensitivity
win = dfm.Window(fl["before_days"] * 86400.0, fl["after_days"] * 86400.0, fl["cadence_s"])

with rule_logging(sm.log[0], "mass_sensitivity") as log:
    tour = members.reference(read_parquet(sm.input.sequences), read_meta(sm.input.reference)["facts"])
    geo = members.geometry(tour, read_parquet(sm.input.catalog))
    log.info("reference tour: %s", ", ".join(tour["members"]))

    def run(args):
        km, kk, mass = args
        g = geo.iloc[km]
        rng = rng_for(p.seed, 10, km, kk)
        return dfm.flyby_distances(g.r_km, g.v_ast_kms, g.v_sc_kms, fl["flyby_km"], mass, se["sigma_pos_km"],
                                   se["sigma_vel_kms"], win, rng, se["n_runs"])

    jobs = [(km, kk, float(m)) for km in range(len(geo)) for kk, m in enumerate(se["masses_kg"])]
    res = pmap(run, jobs, sm.threads)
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
    up = read_meta(sm.input.sequences)
    cfg = {"flyby": dict(fl), "sensitivity": dict(se), "seed": p.seed, "upstream": up.get("config")}
    units = {"flyby_km": "km", "true_mass_kg": "kg", "most_likely_km": "km"}
    write_parquet(pd.concat(rows, ignore_index=True), sm.output.runs,
                  provenance("mass_sensitivity_runs", cfg, up.get("inputs", {}), units))
    write_parquet(pd.DataFrame(summ), sm.output.summary,
                  provenance("mass_sensitivity", cfg, up.get("inputs", {}), units))
