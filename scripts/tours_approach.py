"""Rule `approach`: acquisition SNR and reachable-deviation sets for the reference tour's asteroids (study 03 §4)."""
import numpy as np
import pandas as pd

from neoflyby import timescales as ts
from neoflyby.ingest import live, stage as ingest
from neoflyby.ingest.rulectx import model_context
from neoflyby.dynamics import nbody, thrust
from neoflyby.io import provenance, read_meta, read_parquet, write_parquet
from neoflyby.runlog import rule_logging
from neoflyby.tours import approach as ap
from neoflyby.tours import members

sm = snakemake  # noqa: F821
p = sm.params
cam, rc = p.camera, p.reach
with rule_logging(sm.log[0], "approach") as log:
    cat = read_parquet(sm.input.catalog)
    tour = members.reference(read_parquet(sm.input.sequences), read_meta(sm.input.reference)["facts"])
    geo = members.geometry(tour, cat)
    acq = []
    for _, g in geo.iterrows():
        rows = ap.acquisition(g.H, 0.15, np.linalg.norm(g.r_km) / 1.495978707e8, g.vflyby_kms,
                              np.asarray(cam["days_before"], dtype=float), cam)
        for r in rows:
            acq.append({"designation": g.designation, "diameter_m": g.diameter_m, "v_rel_kms": g.vflyby_kms, **r})
    acq = pd.DataFrame(acq)
    log.info("acquisition: star background %.3g Hz/px (bands from m = %s blend), dark %.0f Hz/px",
             acq.star_background_hz_px.iat[0], acq.star_uniform_from_mag.iat[0], cam["dark_hz"])
    # 3-sigma ephemeris ellipsoids at the flyby times, from the run's covariance source (covariances.source:
    # the ingest stage's model, or a service's published covariance mapped to the flyby)
    tgt = pd.DataFrame({"designation": geo.designation, "ca_tdb_jd": geo.flyby_tdb_jd})
    settings = dict(p.covariances)
    source = settings.pop("source", "modelled")
    fallback = settings.pop("fallback_modelled", False)
    ctx_cov = model_context(p.propagator)

    def modelled(rows):
        return ingest.covariances(rows, cat, ctx_cov, **settings)

    if source == "modelled":
        cov = modelled(tgt)
    else:
        cov, _ = live.service_covariances(source, tgt, ctx_cov, p.cache_dir, p.timeout_s, retries=p.retries, log=log,
                                          fallback=modelled if fallback else None)
    ctx = nbody.make_context(bodies=[], gr=False)
    tctx = thrust.nbody_ctx([], False, rc["low_isp_s"])
    dirs = ap.fibonacci_sphere(rc["n_directions"])
    rows = []
    for k, g in geo.iterrows():
        C = cov.iloc[k][[f"cov_{i}{j}" for i in range(3) for j in range(3)]].to_numpy(dtype=float).reshape(3, 3)
        sig3 = 3 * np.sqrt(np.clip(np.linalg.eigvalsh(C), 0, None))
        state_f = np.concatenate([g.r_km, g.v_sc_kms])
        et_f = float(ts.jd_to_et(g.flyby_tdb_jd))
        for n in rc["days_before"]:
            Ah, _ = ap.reachable_high(ctx, et_f, state_f, n, rc["dv_high_ms"] * 1e-3, dirs)
            Al, _ = ap.reachable_low(tctx, ctx, et_f, state_f, n, rc["low_thrust_1au_mn"] * 1e-3, rc["mass_kg"], dirs)
            sh = np.linalg.svd(Ah, compute_uv=False)
            sl = np.linalg.svd(Al, compute_uv=False)
            rows.append({"designation": g.designation, "days_before": float(n), "high_axis_min_km": sh.min(),
                         "high_axis_max_km": sh.max(), "low_axis_min_km": sl.min(), "low_axis_max_km": sl.max(),
                         "sigma3_axis_min_km": sig3.min(), "sigma3_axis_max_km": sig3.max(),
                         "high_margin": ap.covered(Ah, C), "low_margin": ap.covered(Al, C)})
        r = [x for x in rows if x["designation"] == g.designation]
        first_h = next((x["days_before"] for x in r if x["high_margin"] >= 1), None)
        first_l = next((x["days_before"] for x in r if x["low_margin"] >= 1), None)
        log.info("%s: 3-sigma ellipsoid semi-axes %.3g-%.3g km; covered by the high-thrust set from %s days, "
                 "by the low-thrust set from %s days before the flyby", g.designation, sig3.min(), sig3.max(),
                 first_h, first_l)
    reach = pd.DataFrame(rows)
    reach["high_covered"] = reach["high_margin"] >= 1
    reach["low_covered"] = reach["low_margin"] >= 1
    up = read_meta(sm.input.sequences)
    cfg = {"camera": dict(cam), "reach": dict(rc), "upstream": up.get("config")}
    write_parquet(acq, sm.output.acquisition, provenance("acquisition", cfg, up.get("inputs", {})))
    write_parquet(reach, sm.output.reachable, provenance("reachable", cfg, up.get("inputs", {})))
    write_parquet(cov, sm.output.covariances, provenance("tour_covariances", cfg, up.get("inputs", {})))
