"""Rule `flyby_catalogue`: the flyby catalogue tables and figures from both impulsive artifacts."""
import json
from pathlib import Path

import numpy as np
import pandas as pd

from neoflyby.ingest.rulectx import window_tdb_jd
from neoflyby.flyby_catalogue import stage as cg
from neoflyby.io import provenance, read_meta, read_parquet, write_parquet, write_text_atomic
from neoflyby.runlog import rule_logging

sm = snakemake  # noqa: F821
p = sm.params
with rule_logging(sm.log[0], "flyby_catalogue") as log:
    cr = read_parquet(sm.input.cr3bp)
    ep = read_parquet(sm.input.ephemeris)
    tg = read_parquet(sm.input.targets)
    halos = read_parquet(sm.input.halo)
    halos = halos[halos["family"] == p.family]
    log.info("read %d CR3BP rows (%d feasible), %d ephemeris rows (%d feasible)", len(cr), int(cr["feasible"].sum()),
             len(ep), int(ep["feasible"].sum()) if len(ep) else 0)
    start, end = window_tdb_jd(p.start_utc, p.end_utc)
    years = list(range(int(p.start_utc[:4]), int(p.end_utc[:4]) + 1))
    pa = pd.concat([cg.per_asteroid(cr, tg, "cr3bp"), cg.per_asteroid(ep, tg, "ephemeris")], ignore_index=True)
    py = pd.concat([cg.per_year(cr, "cr3bp", years), cg.per_year(ep, "ephemeris", years)], ignore_index=True)
    dv_grid = np.arange(0, p.dv_max_ms + 1e-9, 1.0)
    tof_grid = np.arange(0, p.tof_max_days + 1e-9, 1.0)
    cu = pd.concat([cg.cumulative(cr, "cr3bp", dv_grid, tof_grid), cg.cumulative(ep, "ephemeris", dv_grid, tof_grid)],
                   ignore_index=True)
    periods = dict(zip(halos["lpoint"], halos["period_days"]))
    lk = pd.concat([cg.likelihood(cr, "cr3bp", p.n_points, periods, start, years),
                    cg.likelihood(ep, "ephemeris", p.n_points, periods, start, years)], ignore_index=True)
    ag = cg.agreement(cr, ep)
    ph = pd.DataFrame([cg.phasing_capability(r, p.mu, p.length_unit_km, p.dv_max_ms) for _, r in halos.iterrows()])
    for (model, lp), g in pa.groupby(["model", "lpoint"]):
        log.info("%s %s: %d reachable asteroids (%d encounters)", model, lp, g["designation"].nunique(), len(g))
    for _, r in lk[lk["start_year"] == -1].iterrows():
        log.info("likelihood %s %s over %d year(s): %.3f", r["model"], r["lpoint"], r["window_years"], r["likelihood"])
    log.info("agreement: %s", ag)
    log.info("phasing: %s", ph.to_dict("records"))
    meta = provenance("flyby_catalogue", {k: getattr(p, k) for k in ("start_utc", "end_utc", "n_points", "family",
                                                              "dv_max_ms", "tof_max_days")},
                      {"impulsive_cr3bp": read_meta(sm.input.cr3bp).get("config_sha256"),
                       "impulsive_ephemeris": read_meta(sm.input.ephemeris).get("config_sha256")},
                      counts={"rows": len(pa)})
    write_parquet(pa, sm.output.per_asteroid, meta)
    write_text_atomic(sm.output.per_asteroid_csv, pa.to_csv(index=False))
    write_text_atomic(sm.output.per_year, py.to_csv(index=False))
    write_text_atomic(sm.output.cumulative, cu.to_csv(index=False))
    write_text_atomic(sm.output.likelihood, lk.to_csv(index=False))
    write_text_atomic(sm.output.agreement, json.dumps(ag, indent=1))
    write_text_atomic(sm.output.phasing, ph.to_csv(index=False))
    outdir = str(Path(sm.output.per_year_png).parent)
    cg.plots(py, cu, cr, ep, outdir)
    polar = Path(sm.output.polar)
    polar.mkdir(parents=True, exist_ok=True)
    n = 0
    for model, df in (("cr3bp", cr), ("ephemeris", ep)):
        for (des, ca, lp), g in df[df["feasible"]].groupby(["designation", "ca_tdb_jd", "lpoint"]):
            cg.polar_map(df[(df.designation == des) & (df.ca_tdb_jd == ca) & (df.lpoint == lp)], p.n_points,
                         f"{des} from {lp} ({model})", str(polar / f"{lp}_{cg.slug(des)}_{int(ca)}_{model}.png"))
            n += 1
    log.info("wrote tables and %d polar maps under %s", n, outdir)
