"""Report section of the tours and mass stage (study 03): figures and tables made from its artifacts.

Called by :func:`neoflyby.report.stage.build` with its page; every artifact that is
missing is named instead of being left out.
"""

from __future__ import annotations

import html
from pathlib import Path

import numpy as np
import pandas as pd

from ..constants import AU_KM


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path):
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110, bbox_inches="tight")
    _plt().close(fig)


def section(page, inp: dict, cfg: dict, src: str):
    from ..io import read_meta, read_parquet

    plt = _plt()
    tcfg, mcfg = cfg.get("tours", {}), cfg.get("mass", {})
    tmp = page.out / "_work"
    page.section("tours", "Multi-asteroid tours and mass measurement")
    if "initial_orbits" not in inp:
        page.missing("Tours stage not built.")
        return
    # ---- initial orbits
    io = read_parquet(inp["initial_orbits"])
    meta = read_meta(inp["initial_orbits"])
    c = meta.get("counts", {})
    g = tcfg.get("initial_orbits", {})
    top = io[io.top_pair]
    fig, ax = plt.subplots(figsize=(7.5, 3.6))
    for (rp, ra), s in top.groupby(["rp_au", "ra_au"]):
        s = s.sort_values("argp_deg")
        if len(s) == 1:
            ax.axhline(s.n_moid_lt_001.iat[0], ls="--", lw=1, label=f"rp {rp:.2f}, ra {ra:.2f} au (circular)")
        else:
            ax.plot(s.argp_deg, s.n_moid_lt_001, marker=".", label=f"rp {rp:.2f}, ra {ra:.2f} au")
    ax.set_xlabel("argument of perihelion (deg)")
    ax.set_ylabel(f"asteroids with MOID < {g.get('moid_max_au')} au")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    _save(fig, tmp / "io_moid_vs_argp.png")
    page.figure(tmp / "io_moid_vs_argp.png",
                f"Asteroids (D &lt; {tcfg.get('diameter_max_m')} m) with MOID below {g.get('moid_max_au')} au from "
                f"each initial orbit of the {g.get('n_top_pairs')} most populated (rp, ra) pairs, versus the argument "
                f"of perihelion (i = 0). Census of {c.get('orbits')} orbits x {c.get('asteroids')} asteroids, "
                f"{c.get('pairs_computed')} MOIDs computed (the rest bounded above the threshold), "
                f"{c.get('census_seconds')} s. {src}.")
    pairs = (io.groupby(["rp_au", "ra_au"]).agg(orbits=("initial_orbit_id", "size"),
                                                 max_per_orbit=("n_moid_lt_001", "max"),
                                                 union=("pair_union_lt_001", "first"),
                                                 rank=("pair_rank", "first")).reset_index().sort_values("rank"))
    page.table(pairs.head(12), "io_pairs", "The (rp, ra) pairs by the number of asteroids below the MOID threshold "
               "from at least one of their orbits (union), with the best single orbit.")
    # ---- sequences
    if "sequences" in inp:
        seq = read_parquet(inp["sequences"])
        sq = tcfg.get("sequences", {})
        if len(seq):
            dates = sorted(seq.start_utc.unique())
            n = len(dates)
            cols = min(4, n)
            rows = int(np.ceil(n / cols))
            fig, axs = plt.subplots(rows, cols, figsize=(2.6 * cols, 2.2 * rows), squeeze=False, sharex=True,
                                    sharey=True)
            for k, d in enumerate(dates):
                ax = axs[k // cols][k % cols]
                s = seq[seq.start_utc == d]
                sc = ax.scatter(s.n_asteroids, s.dv_total_kms, c=s.n_large, cmap="viridis", s=12, vmin=0, vmax=3)
                ax.set_title(str(d)[:10], fontsize=8)
            for ax in axs[-1]:
                ax.set_xlabel("asteroids")
            for r in axs:
                r[0].set_ylabel("total dV (km/s)")
            fig.colorbar(sc, ax=axs, shrink=0.6, label=f"asteroids > {sq.get('large_min_m')} m")
            _save(fig, tmp / "sequences.png")
            page.figure(tmp / "sequences.png",
                        f"Tree-search sequences per start date on the selected initial orbits: number of asteroids "
                        f"and total impulsive dV (Lambert legs, impulse after each flyby), kept when dV &lt; "
                        f"{sq.get('dv_max_kms')} km/s, every flyby slower than {sq.get('vflyby_max_kms')} km/s, and at "
                        f"least {sq.get('n_large_min')} asteroid above {sq.get('large_min_m')} m (asteroids below "
                        f"{sq.get('diameter_min_m')} m left out). Best {sq.get('keep_per_n')} per date and size; "
                        f"beam width {sq.get('beam_width')}. Lambert legs re-propagated: largest end-point error "
                        f"{seq.lambert_err_km_max.max():.2g} km.")
            best = seq.sort_values(["n_asteroids", "n_large", "dv_total_kms"], ascending=[False, False, True])
            show = best.head(15)[["start_utc", "initial_orbit_id", "m0_deg", "n_asteroids", "n_large", "dv_total_kms",
                                  "vflyby_max_kms", "members"]].copy()
            show["members"] = [", ".join(m) for m in show.members]
            page.table(show, "best_sequences", "Best sequences (most asteroids, most large ones, lowest dV).")
        else:
            page.missing("The tree search kept no sequence.")
    else:
        page.missing("Sequences not built.")
    # ---- reference tour
    if "reference_tour" in inp:
        rt = read_parquet(inp["reference_tour"])
        facts = read_meta(inp["reference_tour"]).get("facts", {})
        fig, ax = plt.subplots(figsize=(6, 6))
        th = np.linspace(0, 2 * np.pi, 400)
        ax.plot(np.cos(th), np.sin(th), color="0.7", lw=0.8, label="1 au")
        x, y = rt.x_km / AU_KM, rt.y_km / AU_KM
        ax.plot(x, y, color="0.4", lw=0.8)
        on = rt.arc == "thrust"
        ax.scatter(x[on], y[on], s=4, color="tab:red", label="thrust arc")
        ax.scatter(x.iat[0], y.iat[0], marker="o", color="tab:blue", label="Earth departure")
        ends = rt.groupby("phase").tail(1)
        ax.scatter(ends.x_km / AU_KM, ends.y_km / AU_KM, marker="*", s=60, color="k", label="IO junction / flybys")
        ax.set_aspect("equal")
        ax.set_xlabel("x (au, ecliptic J2000)")
        ax.set_ylabel("y (au)")
        ax.legend(fontsize=7)
        _save(fig, tmp / "reference_tour.png")
        q = tcfg.get("reference_tour", {})
        page.figure(tmp / "reference_tour.png",
                    f"Low-thrust reference tour of {html.escape(', '.join(facts.get('members', [])))}: Earth departure "
                    f"(C3 = 0) on {html.escape(str(facts.get('launch_utc', '?'))[:10])}, "
                    f"{facts.get('transfer_days')} days to the initial orbit, then the flybys; total dV "
                    f"{facts.get('dv_total_kms', float('nan')):.3f} km/s ({facts.get('propellant_kg', float('nan')):.2f} kg), "
                    f"{facts.get('thrust_days', float('nan')):.0f} thrust days in {facts.get('duration_days', float('nan')):.0f}. "
                    f"{q.get('thrust_1au_mn')} mN at 1 au scaling with 1/r^2, Isp {q.get('isp_s')} s, {q.get('mass_kg')} kg; "
                    f"Hermite-Simpson collocation (CasADi/IPOPT: {html.escape(str(facts.get('ipopt_status')))}); "
                    f"the collocation's controls re-flown open loop miss the fixed points by "
                    f"{', '.join(f'{m:.0f}' for m in facts.get('collocation_miss_cumulative_km', []))} km; closed on "
                    f"the flown trajectory (Newton on smooth control corrections, largest change "
                    f"{facts.get('closure_du_max', float('nan')):.1e} of T_max) the stored controls re-fly them within "
                    f"{', '.join(f'{1e3 * m:.1f}' for m in facts.get('validation_miss_km', []))} m.")
        page.table(pd.DataFrame(facts.get("tried", [])), "reference_candidates",
                   "Reference-tour candidates tried in order (sequence rank, transfer duration, Lambert proxy of the "
                   "Earth to initial-orbit transfer); the first converged and validated one is the reference.")
    else:
        page.missing("Reference tour not built.")
    # ---- approach
    if "acquisition" in inp:
        acq = read_parquet(inp["acquisition"])
        cam = tcfg.get("approach", {}).get("camera", {})
        fig, ax = plt.subplots(figsize=(7, 3.6))
        cols_t = [c for c in acq.columns if c.startswith("t_snr_")]
        for des, s in acq.groupby("designation"):
            for c, ls in zip(cols_t, ("-", "--")):
                ax.semilogy(s.days_before, s[c], ls, label=f"{des} SNR {c[6:-2].replace('p', '.')}")
        ax.set_xlabel("days before flyby")
        ax.set_ylabel("exposure (s)")
        ax.legend(fontsize=6)
        ax.grid(alpha=0.3)
        _save(fig, tmp / "acquisition.png")
        page.figure(tmp / "acquisition.png",
                    f"Exposure needed to reach the acquisition SNR on approach (straight-line approach at the flyby "
                    f"speed, H-G magnitude at {cam.get('phase_angle_deg')} deg phase, U-I photon flux). Camera: "
                    f"{cam.get('aperture_m')} m aperture, QE {cam.get('qe')}, PSF over {cam.get('psf_px')} pixels of "
                    f"{cam.get('pixel_arcsec')} arcsec, read noise {cam.get('read_e')} e, dark "
                    f"{cam.get('dark_hz')} Hz/px, faint-star background "
                    f"{acq.star_background_hz_px.iat[0]:.3g} Hz/px (bands from m = "
                    f"{acq.star_uniform_from_mag.iat[0]} blend into a uniform background).")
    if "reachable" in inp:
        rc = read_parquet(inp["reachable"])
        page.table(rc[["designation", "days_before", "high_axis_min_km", "low_axis_min_km", "sigma3_axis_max_km",
                       "high_margin", "low_margin", "high_covered", "low_covered"]], "reachable",
                   f"Reachable-deviation ellipsoids at the flyby (smallest semi-axis) of one "
                   f"{tcfg.get('approach', {}).get('reach', {}).get('dv_high_ms')} m/s impulse (high thrust) and of "
                   f"full low thrust in a fixed direction, started n days before, against the asteroid's propagated "
                   f"3-sigma position ellipsoid (largest semi-axis; ingest covariance model). Margin >= 1: the "
                   f"3-sigma ellipsoid lies inside the reachable set.")
    # ---- LIDAR
    if "isr" in inp:
        isr = read_parquet(inp["isr"])
        page.table(isr, "isr_noise", "Two-way inter-satellite ranging: single-measurement noise (standard deviation "
                   "of the range error over simulated pulses at a static range) of the SPAD LIDAR model, with the "
                   "settings it came from.")
    if "max_range" in inp:
        mr = read_parquet(inp["max_range"])
        fig, ax = plt.subplots(figsize=(6, 3.4))
        for lvl, s in mr.groupby("p_detect_level"):
            ax.plot(s.energy_uj, s.max_range_km, marker="o", label=f"P_det >= {lvl:.2f}")
        ax.set_xlabel("pulse energy (uJ)")
        ax.set_ylabel("maximum range (km)")
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
        _save(fig, tmp / "lidar_range.png")
        rg = mcfg.get("ranging", {})
        page.figure(tmp / "lidar_range.png",
                    f"Direct asteroid ranging: largest grid range at which the share of detected pulses (fitted "
                    f"amplitude above the dark-run threshold, mean + {rg.get('threshold_sigma')} sigma of "
                    f"{rg.get('n_dark')} dark gates) is at least P_det, {rg.get('n_pulses')} pulses per point, "
                    f"{rg.get('diameter_m')} m target, slopes uniform in 0-{mcfg.get('lidar', {}).get('slope_max_deg')} "
                    f"deg. Ranges grid: {rg.get('ranges_km')} km.")
    # ---- mass
    if "mass_summary" in inp:
        ms = read_parquet(inp["mass_summary"])
        crit = read_meta(inp["mass_summary"]).get("criterion", "")
        fig, ax = plt.subplots(figsize=(7, 3.8))
        if "model_side" not in ms.columns:
            ms = ms.assign(model_side="noise_free")
        for (des, case, side), s in ms.groupby(["designation", "case", "model_side"]):
            ax.loglog(s.true_mass_kg, np.maximum(s.rel_err_rms, 1e-6), marker="o" if side == "eq16" else "x",
                      ls="-" if case == "nominal" else "--",
                      label=f"{des}, {case}, {side} ({s.flyby_km.iat[0]:.1f} km, {s.v_rel_kms.iat[0]:.1f} km/s)")
        ax.axhline(mcfg.get("flyby", {}).get("measurable_rel_err", 0.1), color="k", lw=0.8)
        ax.set_xlabel("true mass (kg)")
        ax.set_ylabel("RMS relative mass error")
        ax.legend(fontsize=6)
        ax.grid(alpha=0.3, which="both")
        _save(fig, tmp / "mass_error.png")
        page.figure(tmp / "mass_error.png",
                    f"Dual-flyby mass estimation (Sun + asteroid point mass, inter-satellite ranges from "
                    f"{mcfg.get('flyby', {}).get('before_days')} day before to {mcfg.get('flyby', {}).get('after_days')} "
                    f"days after the flyby every {mcfg.get('flyby', {}).get('cadence_s')} s with the LIDAR model's "
                    f"noise, grid then finer grids on the test mass): RMS relative error over the noise runs, at the "
                    f"nominal distance and at the most likely distance of the initial-condition Monte Carlo; circles: "
                    f"Eq. 16 (fresh ISR noise on the model side of every cost evaluation, the study's), crosses: "
                    f"noise-free model side. "
                    f"{html.escape(crit)}.")
        low = (ms[ms.measurable].groupby(["designation", "case", "model_side"])
               .agg(lowest_measurable_kg=("true_mass_kg", "min"), flyby_km=("flyby_km", "first"),
                    v_rel_kms=("v_rel_kms", "first")).reset_index())
        page.table(low, "lowest_measurable_mass", f"Lowest measurable mass per asteroid and case ({html.escape(crit)}).")
    if "sensitivity" in inp:
        sv = read_parquet(inp["sensitivity"])
        se = mcfg.get("sensitivity", {})
        page.table(sv, "flyby_distance_sensitivity",
                   f"True flyby distance under identical initial-condition errors on both spacecraft "
                   f"({se.get('sigma_pos_km')} km, {se.get('sigma_vel_kms', 0) * 1e5:.0f} cm/s per component, 1 sigma, "
                   f"{se.get('n_runs')} runs per mass): most likely value (maximum of the kernel density estimate), median and 5-95 %.")
