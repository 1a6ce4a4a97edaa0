"""Report sections of the design stages (study 01, and the navigation of study 02), one builder per stage.

Every builder takes the :class:`~.page.Page`, the run's artifacts by registry
name (``inp``; :mod:`neoflyby.artifacts`) and adds its section; an artifact
that is missing is named on the page instead of the section being left out.
Captions are the templates of ``workflow/neoflyby/data/captions.yaml``.
"""

from __future__ import annotations

import html
from pathlib import Path

import numpy as np
import pandas as pd

from . import figures
from .page import Page
from . import reproduction as rp
from ..io import read_parquet
from ..design_rows import SCREENED


# captions of tables only a live-mode run has (the CNEOS cross-check): unused in a snapshot run's report
LIVE_ONLY_CAPTIONS = ("cad_crosscheck",)


def _read(inp: dict, name: str) -> pd.DataFrame:
    return read_parquet(inp[name])


def reproduction(page: Page, inp: dict):
    page.section("reproduction", "Reproduction: the studies' headline numbers beside this run's")
    spec = rp.load_spec(Path(inp["reproduction_spec"])) if "reproduction_spec" in inp else None
    rep = rp.table(inp, page.cfg, spec, empty=page.empty)
    page.table(rep, "reproduction", page.cap("reproduction", status_counts=rep["status"].value_counts().to_dict()),
               max_rows=100, css_class="text")


def data(page: Page, inp: dict, counts: dict):
    cfg = page.cfg
    page.section("data", "Data: catalogue, encounters, targets, uncertainties")
    if "targets" in inp:
        ca, tg = _read(inp, "close_approaches"), _read(inp, "targets")
        page.table(pd.DataFrame([
            {"quantity": "catalogue orbits kept", "value": counts.get("kept")},
            {"quantity": "catalogue records skipped", "value": counts.get("skipped")},
            {"quantity": f"Earth encounters < {cfg['close_approaches']['dist_max_au']} au in the window",
             "value": len(ca)},
            {"quantity": f"target encounters (H <= {cfg.get('targets', {}).get('h_max')})", "value": len(tg)},
            {"quantity": "target asteroids", "value": tg["designation"].nunique()}]), "data_counts",
            page.cap("data_counts"))
    else:
        page.missing("Ingest artifacts not built.")
    if "covariances" in inp:
        cov = _read(inp, "covariances")
        p = page.new_figure("sigma3_histogram.png")
        figures.sigma_histogram(cov, p)
        src = str(cov["source"].iloc[0]) if len(cov) else "none"
        method = ("simulated astrometry over the observed arc with the catalogue r.m.s., mapped through the STM"
                  if src.startswith("modelled") else
                  "the service's published covariance of its solution, converted to Cartesian with an analytic "
                  "Jacobian and mapped through the STM")
        page.drawn(p, "uncertainty histogram", page.cap(
            "sigma3_histogram", n=len(cov), model=html.escape(src), method=method,
            median_km=float(np.median(cov["sigma3_pos_km"]))))
    if "cad_crosscheck" in inp:
        xc = _read(inp, "cad_crosscheck")
        f = xc[xc["found"]]
        ad = np.abs(f["ddist_km"].to_numpy())
        page.table(pd.DataFrame([
            {"quantity": "CNEOS approaches of catalogue objects", "value": len(xc)},
            {"quantity": "found by the pipeline (within 1 day)", "value": len(f)},
            {"quantity": "missed", "value": int((~xc["found"]).sum())},
            {"quantity": "median |distance difference| (km)", "value": f"{np.median(ad):.1f}" if len(f) else "-"},
            {"quantity": "95th percentile |distance difference| (km)",
             "value": f"{np.percentile(ad, 95):.1f}" if len(f) else "-"},
            {"quantity": "median |time difference| (min)",
             "value": f"{np.median(np.abs(f['dt_min'])):.2f}" if len(f) else "-"}]), "cad_crosscheck",
            page.cap("cad_crosscheck"))


def cr3bp(page: Page, inp: dict):
    if not page.begin("cr3bp", "Halo orbits, departures and manifolds (Sun-EMB CR3BP)", inp,
                      "halo", missing="Three-body stage not built."):
        return
    h = _read(inp, "halo")
    cols = [c for c in ["lpoint", "family", "period_days", "extent_x_km", "extent_y_km", "extent_z_km", "jacobi",
                        "stability_index", "closure_err"] if c in h.columns]
    page.table(h[cols], "halo", page.cap("halo"))
    if "manifolds_png" in inp:
        page.figure(Path(inp["manifolds_png"]), page.cap("manifolds_xy"))


def prune(page: Page, inp: dict):
    if not page.begin("prune", "Pruning", inp,
                      "candidates", missing="Pruning not built."):
        return
    c = _read(inp, "candidates")
    g = c.groupby("lpoint").agg(rows=("designation", "size"), asteroids=("designation", "nunique"),
                                encounters=("ca_tdb_jd", "nunique")).reset_index()
    page.table(g, "prune_counts", page.cap("prune_counts"))


def _impulsive_param(cfg: dict) -> str:
    ip, em = cfg.get("impulsive", {}), cfg.get("ephemeris_model", {})
    return (f"dV <= {ip.get('dv_max_ms')} m/s, TOF <= {ip.get('tof_max_days')} d, re-propagated miss < "
            f"{ip.get('miss_max_km')} km; ephemeris model bodies {em.get('bodies')}, GR {em.get('gr')}")


def impulsive(page: Page, inp: dict):
    """Impulsive designs and the flyby catalogue built from them (01 sections 4.1-4.2)."""
    cfg = page.cfg
    if not page.begin("impulsive", "Impulsive flyby catalogue (CR3BP and ephemeris model)", inp,
                      "impulsive_cr3bp", missing="Impulsive stage not built."):
        return
    param = _impulsive_param(cfg)
    cr, ep = _read(inp, "impulsive_cr3bp"), _read(inp, "impulsive_ephemeris")
    if "departures" in inp and "halo_samples" in inp and "ephemerides" in inp:
        p = page.new_figure("selected_flyby.png")
        row = figures.selected_flyby(cr, _read(inp, "departures"), _read(inp, "halo_samples"),
                                     _read(inp, "ephemerides"), cfg["cr3bp"]["mu"], cfg["cr3bp"]["length_unit_km"], p)
        if row is not None:
            page.drawn(p, "selected flyby", page.cap(
                "selected_flyby", impulsive_param=param, designation=html.escape(str(row["designation"])),
                lpoint=row["lpoint"], departure_index=row["departure_index"], dv_total_ms=row["dv_total_ms"],
                tof_days=row["tof_days"], v_flyby_kms=row["v_flyby_kms"],
                encounter_utc=html.escape(str(row["encounter_utc"]))))
    if "flyby_catalogue_csv" in inp:
        page.table(pd.read_csv(inp["flyby_catalogue_csv"]), "catalogue_per_asteroid",
                   page.cap("catalogue_per_asteroid", impulsive_param=param), max_rows=80)
    for key, cap in (("per_year_png", "reachable_per_year"), ("cum_dv_png", "cumulative_vs_dv"),
                     ("cum_tof_png", "cumulative_vs_tof"), ("dv_diff_png", "dv_difference")):
        if key in inp:
            page.figure(Path(inp[key]), page.cap(cap, impulsive_param=param))
    if "likelihood_csv" in inp:
        lk = pd.read_csv(inp["likelihood_csv"])
        page.table(lk[lk["start_year"] == -1] if "start_year" in lk else lk, "likelihood", page.cap("likelihood"))
    if "agreement_json" in inp:
        page.json_block(page.cap("agreement"), inp["agreement_json"])
    if "polar" in inp:
        page.gallery("dV/TOF maps along the halo, per asteroid", inp["polar"], "polar",
                     page.cap("polar", impulsive_param=param))
    page.text(f"Feasible rows: CR3BP {int(cr['feasible'].sum())} of {len(cr)}, ephemeris model "
              f"{int(ep['feasible'].sum()) if len(ep) else 0} of {len(ep)}.")
    if "reach_ratio" in cr:
        f = cr.loc[cr["feasible"], "reach_ratio"]
        page.text(f"Reach screen (neoflyby.impulsive.reach): {int((cr['reason'] == SCREENED).sum())} of {len(cr)} "
                  f"CR3BP candidates not searched, their asteroid track more than "
                  f"{cfg['impulsive']['reach']['factor']:g} gaps from the sampled reachable region of their "
                  f"departure point; the largest reach ratio (distance / gap) of a feasible row is "
                  f"{f.max() if len(f) else float('nan'):.2f}.")


def refine(page: Page, inp: dict):
    if not page.begin("refine", "Thrusting models: intermediate, quasi-impulsive, low thrust", inp,
                      "comparisons_csv", missing="Refinement stage not built."):
        return
    page.table(pd.read_csv(inp["comparisons_csv"]), "refine_comparisons", page.cap("refine_comparisons"))
    if "lt_facts" in inp:
        page.json_block(page.cap("lt_facts"), inp["lt_facts"])
    if "refine_figures" in inp:
        page.gallery("dV and TOF along the halo per asteroid and thrusting model", inp["refine_figures"], "refine")


def _navigation_param(nv: dict) -> str:
    return (f"navigation model bodies {nv.get('bodies')}, V_lim {nv.get('vlim')}, dV budget {nv.get('dv_budget_ms')} "
            f"m/s, {nv.get('runs')} runs per case and strategy (seed {nv.get('seed')}), initial errors "
            f"{nv.get('initial_pos_3sigma_km')} km / {nv.get('initial_vel_3sigma_kms')} km/s (3-sigma)")


def navigation(page: Page, inp: dict):
    """Ground campaign, B-plane accuracy per strategy and the sensitivity scenarios (02)."""
    if not page.begin("navigation", "Navigation and guidance: ground campaign, B-plane accuracy, feasibility", inp,
                      "ground_campaign", "navigation_baseline", missing="Navigation stage not built."):
        return
    nparam = _navigation_param(page.cfg.get("navigation", {}))
    gcamp = _read(inp, "ground_campaign")
    gcols = [c for c in ("designation", "lpoint", "observable", "arc_before_days", "arc_after_days",
                         "sigma3_before_km", "sigma3_after_km", "n_campaign_obs") if c in gcamp.columns]
    page.table(gcamp[gcols], "ground_campaign", page.cap("ground_campaign"))
    m = _read(inp, "navigation_baseline")
    vis = m[m["visible"].astype(bool)] if len(m) else m
    if len(vis):
        piv = vis.pivot_table(index=["designation", "lpoint", "case"], columns="strategy",
                              values="bplane_sma_3sigma_km").reset_index()
        page.table(piv, "bplane_per_strategy", page.cap("bplane_per_strategy", navigation_param=nparam), max_rows=80)
        cols = [c for c in ("designation", "lpoint", "case", "strategy", "bplane_sma_3sigma_km",
                            "bplane_smi_3sigma_km", "miss_p997_km", "tcm1_dv_median_ms", "tcm2_dv_median_ms",
                            "over_budget_share", "rel_err_tcm2_3sigma_km", "visible_h") if c in vis.columns]
        page.table(vis[cols], "montecarlo", page.cap("montecarlo", navigation_param=nparam), max_rows=40)
        p = page.new_figure("bplane_ellipses.png")
        figures.bplane_ellipses(vis, p)
        page.drawn(p, "B-plane ellipses", page.cap("bplane_ellipses", navigation_param=nparam))
    if "navigation_scenarios" in inp:
        sc = _read(inp, "navigation_scenarios")
        if len(sc):
            cnt = sc.pivot_table(index="scenario", columns="outcome", values="designation", aggfunc="count",
                                 fill_value=0).reset_index()
            page.table(cnt, "scenario_outcomes", page.cap("scenario_outcomes"))
