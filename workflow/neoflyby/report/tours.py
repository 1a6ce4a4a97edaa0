"""Report sections of the tours and mass stages (study 03), one builder per stage.

Called by :func:`neoflyby.report.stage.build` with its page; every artifact
that is missing is named instead of being left out. Captions are the
templates of ``workflow/neoflyby/data/captions.yaml``.
"""

from __future__ import annotations

import html

import pandas as pd

from . import figures
from .page import Page
from ..io import read_meta, read_parquet


def _nan(d: dict, k: str) -> float:
    v = d.get(k)
    return float("nan") if v is None else float(v)


def _initial_orbits(page: Page, inp: dict):
    io = read_parquet(inp["initial_orbits"])
    c = read_meta(inp["initial_orbits"]).get("counts", {})
    p = page.work / "io_moid_vs_argp.png"
    figures.io_moid_vs_argp(io[io.top_pair], page.cfg["tours"]["initial_orbits"]["moid_max_au"], p)
    page.figure(p, page.cap("io_moid_vs_argp", orbits=c.get("orbits"), asteroids=c.get("asteroids"),
                            pairs_computed=c.get("pairs_computed"), census_seconds=c.get("census_seconds")))
    pairs = (io.groupby(["rp_au", "ra_au"]).agg(orbits=("initial_orbit_id", "size"),
                                                 max_per_orbit=("n_moid_lt_001", "max"),
                                                 union=("pair_union_lt_001", "first"),
                                                 rank=("pair_rank", "first")).reset_index().sort_values("rank"))
    page.table(pairs.head(12), "io_pairs", page.cap("io_pairs"))


def _sequences(page: Page, inp: dict):
    if "sequences" not in inp:
        page.missing("Sequences not built.")
        return
    seq = read_parquet(inp["sequences"])
    if not len(seq):
        page.missing("The tree search kept no sequence.")
        return
    p = page.work / "sequences.png"
    figures.sequences_grid(seq, page.cfg["tours"]["sequences"]["large_min_m"], p)
    page.figure(p, page.cap("sequences", lambert_err_km=float(seq.lambert_err_km_max.max())))
    best = seq.sort_values(["n_asteroids", "n_large", "dv_total_kms"], ascending=[False, False, True])
    show = best.head(15)[["start_utc", "initial_orbit_id", "m0_deg", "n_asteroids", "n_large", "dv_total_kms",
                          "vflyby_max_kms", "members"]].copy()
    show["members"] = [", ".join(m) for m in show.members]
    page.table(show, "best_sequences", page.cap("best_sequences"))


def _reference_tour(page: Page, inp: dict):
    if "reference_tour" not in inp:
        page.missing("Reference tour not built.")
        return
    rt = read_parquet(inp["reference_tour"])
    f = read_meta(inp["reference_tour"]).get("facts", {})
    if not f.get("validated", True):
        named = ", ".join(f.get("members", [])) or "none"
        page.missing(f"No validated low-thrust reference tour: {f.get('status', '?')}. The mass and approach "
                     f"sections use the best-ranked sequence's impulsive geometry ({named}).")
        page.table(pd.DataFrame(f.get("tried", [])), "reference_candidates", page.cap("reference_candidates"))
        return
    p = page.work / "reference_tour.png"
    figures.reference_tour(rt, p)
    page.figure(p, page.cap(
        "reference_tour", members=html.escape(", ".join(f.get("members", []))),
        launch=html.escape(str(f.get("launch_utc", "?"))[:10]), transfer_days=f.get("transfer_days"),
        dv_total_kms=_nan(f, "dv_total_kms"), propellant_kg=_nan(f, "propellant_kg"),
        thrust_days=_nan(f, "thrust_days"), duration_days=_nan(f, "duration_days"),
        ipopt_status=html.escape(str(f.get("ipopt_status"))),
        open_loop_km=", ".join(f"{m:.0f}" for m in f.get("collocation_miss_cumulative_km", [])),
        closure_du_max=_nan(f, "closure_du_max"),
        closed_m=", ".join(f"{1e3 * m:.1f}" for m in f.get("validation_miss_km", []))))
    page.table(pd.DataFrame(f.get("tried", [])), "reference_candidates", page.cap("reference_candidates"))


def _approach(page: Page, inp: dict):
    if "acquisition" in inp:
        acq = read_parquet(inp["acquisition"])
        p = page.work / "acquisition.png"
        figures.acquisition(acq, p)
        page.figure(p, page.cap("acquisition", star_background=float(acq.star_background_hz_px.iat[0]),
                                star_uniform_from_mag=acq.star_uniform_from_mag.iat[0]))
    if "reachable" in inp:
        rc = read_parquet(inp["reachable"])
        page.table(rc[["designation", "days_before", "high_axis_min_km", "low_axis_min_km", "sigma3_axis_max_km",
                       "high_margin", "low_margin", "high_covered", "low_covered"]], "reachable", page.cap("reachable"))


def tours(page: Page, inp: dict):
    """Initial orbits, tree-search sequences, the reference tour and the approach (03 sections 2-4)."""
    if not page.begin("tours", "Multi-asteroid tours", inp,
                      "initial_orbits", missing="Tours stage not built."):
        return
    _initial_orbits(page, inp)
    _sequences(page, inp)
    _reference_tour(page, inp)
    _approach(page, inp)


def mass(page: Page, inp: dict):
    """LIDAR model, flyby-distance sensitivity and the dual-flyby mass estimates (03 section 5)."""
    page.section("mass", "Flyby mass measurement")
    if not any(k in inp for k in ("lidar_isr", "lidar_max_range", "mass_summary", "mass_sensitivity")):
        page.missing("Mass stage not built.")
        return
    if "lidar_isr" in inp:
        page.table(read_parquet(inp["lidar_isr"]), "isr_noise", page.cap("isr_noise"))
    if "lidar_max_range" in inp:
        p = page.work / "lidar_range.png"
        figures.lidar_range(read_parquet(inp["lidar_max_range"]), p)
        page.figure(p, page.cap("lidar_range"))
    if "mass_summary" in inp:
        ms = read_parquet(inp["mass_summary"])
        crit = html.escape(read_meta(inp["mass_summary"]).get("criterion", ""))
        if "model_side" not in ms.columns:
            ms = ms.assign(model_side="noise_free")
        p = page.work / "mass_error.png"
        figures.mass_error(ms, page.cfg["mass"]["flyby"]["measurable_rel_err"], p)
        page.figure(p, page.cap("mass_error", criterion=crit))
        low = (ms[ms.measurable].groupby(["designation", "case", "model_side"])
               .agg(lowest_measurable_kg=("true_mass_kg", "min"), flyby_km=("flyby_km", "first"),
                    v_rel_kms=("v_rel_kms", "first")).reset_index())
        page.table(low, "lowest_measurable_mass", page.cap("lowest_measurable_mass", criterion=crit))
    if "mass_sensitivity" in inp:
        se = page.cfg["mass"]["sensitivity"]
        page.table(read_parquet(inp["mass_sensitivity"]), "flyby_distance_sensitivity",
                   page.cap("flyby_distance_sensitivity", sigma_vel_cms=float(se.get("sigma_vel_kms", 0)) * 1e5))
