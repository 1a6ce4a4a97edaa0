"""Figures the report draws itself from the artifacts (the stages' own figures are copied as they are).

Each function writes one PNG (matplotlib, Agg backend) and returns what its
caption needs. Frames and units are in each docstring.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from ..constants import AU_KM
from ..flyby_problem import CR3BP, FlybyProblem


def plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as pyplot

    return pyplot


def save(fig, path: Path):
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt().close(fig)


def sigma_histogram(cov: pd.DataFrame, path: Path):
    """Histogram of log10 of the a priori 3-sigma position uncertainty at the encounter (km)."""
    plt_ = plt()

    v = cov["sigma3_pos_km"].to_numpy(dtype=float)
    v = v[np.isfinite(v) & (v > 0)]
    fig, ax = plt_.subplots(figsize=(6.4, 3.6))
    ax.hist(np.log10(v), bins=40, color="#4c72b0")
    ax.set_xlabel("log10 a-priori 3-sigma position uncertainty at the encounter (km)")
    ax.set_ylabel("encounters")
    ax.axvline(np.log10(100.0), color="k", ls=":", lw=1)
    ax.text(np.log10(100.0), ax.get_ylim()[1] * 0.92, " 100 km", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt_.close(fig)


def selected_flyby(imp: pd.DataFrame, dep: pd.DataFrame, halo_samples: pd.DataFrame, eph: pd.DataFrame, mu: float,
                   length_unit_km: float, path: Path) -> dict | None:
    """Plot the cheapest feasible CR3BP flyby in the synodic frame (EMB-centred, au); returns its row as a dict."""
    plt_ = plt()

    f = imp[imp["feasible"]]
    if not len(f):
        return None
    r = f.sort_values("dv_total_ms").iloc[0]
    d = dep[(dep["lpoint"] == r["lpoint"]) & (dep["departure_index"] == r["departure_index"])].iloc[0]
    e = eph[(eph["designation"] == r["designation"]) & (eph["ca_tdb_jd"] == r["ca_tdb_jd"])]
    pr = FlybyProblem.from_row(r, CR3BP, d, e, mu, length_unit_km)
    traj = pr.path(600)
    tt, X = pr.ast_t, pr.ast_X
    win = (tt >= r["encounter_tdb_jd"] - 40) & (tt <= r["encounter_tdb_jd"] + 10)
    hs = halo_samples[(halo_samples["lpoint"] == r["lpoint"])]
    hs = hs[hs["family"] == hs["family"].iloc[0]]
    x_emb = 1 - mu
    fig, ax = plt_.subplots(figsize=(6.4, 5.2))
    ax.plot(hs["x"] - x_emb, hs["y"], color="0.5", lw=1, label=f"{r['lpoint']} halo")
    ax.plot(traj[:, 0] - x_emb, traj[:, 1], color="#c44e52", lw=1.3, label="spacecraft")
    ax.plot(X[win, 0] - x_emb, X[win, 1], color="#4c72b0", lw=1.3, label=f"{r['designation']} (-40/+10 d)")
    ax.plot([0], [0], "o", color="#55a868", ms=5, label="Earth-Moon barycentre")
    ax.plot(traj[-1, 0] - x_emb, traj[-1, 1], "k*", ms=9, label="flyby")
    ax.set_xlabel("x synodic, from the EMB (au)")
    ax.set_ylabel("y synodic (au)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt_.close(fig)
    return r.to_dict()


def bplane_ellipses(vis: pd.DataFrame, path: Path):
    """B-plane 3-sigma ellipses (B.T, B.R in km) of the case with the most hours of visibility, per strategy."""
    plt_ = plt()

    key = vis.sort_values("visible_h", ascending=False).iloc[0][["designation", "lpoint", "case"]]
    c = vis[(vis["designation"] == key["designation"]) & (vis["lpoint"] == key["lpoint"]) & (vis["case"] == key["case"])]
    fig, ax = plt_.subplots(figsize=(6.0, 5.0))
    t = np.linspace(0, 2 * np.pi, 200)
    lim = 0.0
    for _, r in c.iterrows():
        if r["bplane_sma_3sigma_km"] > 5e3:
            continue
        a, b, ang = r["bplane_sma_3sigma_km"], r["bplane_smi_3sigma_km"], np.radians(r["bplane_angle_deg"])
        x = a * np.cos(t) * np.cos(ang) - b * np.sin(t) * np.sin(ang)
        y = a * np.cos(t) * np.sin(ang) + b * np.sin(t) * np.cos(ang)
        ax.plot(x, y, label=f"{r['strategy']} ({a:.0f} x {b:.0f} km)")
        lim = max(lim, a)
    ax.set_aspect("equal")
    ax.set_xlim(-1.1 * lim, 1.1 * lim)
    ax.set_ylim(-1.1 * lim, 1.1 * lim)
    ax.set_xlabel("B . T (km)")
    ax.set_ylabel("B . R (km)")
    ax.set_title(f"{key['designation']} from {key['lpoint']} ({key['case']}); strategies with 3-sigma < 5,000 km",
                 fontsize=8)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt_.close(fig)


def io_moid_vs_argp(top: pd.DataFrame, moid_max_au: float, path: Path):
    """Asteroids below the MOID threshold per initial orbit of the top (rp, ra) pairs versus argp (deg)."""
    fig, ax = plt().subplots(figsize=(7.5, 3.6))
    for (rp, ra), s in top.groupby(["rp_au", "ra_au"]):
        s = s.sort_values("argp_deg")
        if len(s) == 1:
            ax.axhline(s.n_moid_lt_001.iat[0], ls="--", lw=1, label=f"rp {rp:.2f}, ra {ra:.2f} au (circular)")
        else:
            ax.plot(s.argp_deg, s.n_moid_lt_001, marker=".", label=f"rp {rp:.2f}, ra {ra:.2f} au")
    ax.set_xlabel("argument of perihelion (deg)")
    ax.set_ylabel(f"asteroids with MOID < {moid_max_au} au")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    save(fig, path)


def sequences_grid(seq: pd.DataFrame, large_min_m: float, path: Path):
    """Per start date: total impulsive dV (km/s) versus the number of asteroids, coloured by large members."""
    dates = sorted(seq.start_utc.unique())
    n = len(dates)
    cols = min(4, n)
    rows = int(np.ceil(n / cols))
    fig, axs = plt().subplots(rows, cols, figsize=(2.6 * cols, 2.2 * rows), squeeze=False, sharex=True, sharey=True)
    for k, d in enumerate(dates):
        ax = axs[k // cols][k % cols]
        s = seq[seq.start_utc == d]
        sc = ax.scatter(s.n_asteroids, s.dv_total_kms, c=s.n_large, cmap="viridis", s=12, vmin=0, vmax=3)
        ax.set_title(str(d)[:10], fontsize=8)
    for ax in axs[-1]:
        ax.set_xlabel("asteroids")
    for r in axs:
        r[0].set_ylabel("total dV (km/s)")
    fig.colorbar(sc, ax=axs, shrink=0.6, label=f"asteroids > {large_min_m} m")
    save(fig, path)


def reference_tour(rt: pd.DataFrame, path: Path):
    """The reference tour in the ecliptic plane (au, heliocentric ECLIPJ2000 x-y), thrust arcs in red."""
    fig, ax = plt().subplots(figsize=(6, 6))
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
    save(fig, path)


def acquisition(acq: pd.DataFrame, path: Path):
    """Exposure (s) needed for each acquisition SNR versus days before the flyby, per asteroid."""
    fig, ax = plt().subplots(figsize=(7, 3.6))
    cols_t = [c for c in acq.columns if c.startswith("t_snr_")]
    for des, s in acq.groupby("designation"):
        for c, ls in zip(cols_t, ("-", "--")):
            ax.semilogy(s.days_before, s[c], ls, label=f"{des} SNR {c[6:-2].replace('p', '.')}")
    ax.set_xlabel("days before flyby")
    ax.set_ylabel("exposure (s)")
    ax.legend(fontsize=6)
    ax.grid(alpha=0.3)
    save(fig, path)


def lidar_range(mr: pd.DataFrame, path: Path):
    """Maximum direct-ranging range (km) versus pulse energy (uJ), per detection-probability level."""
    fig, ax = plt().subplots(figsize=(6, 3.4))
    for lvl, s in mr.groupby("p_detect_level"):
        ax.plot(s.energy_uj, s.max_range_km, marker="o", label=f"P_det >= {lvl:.2f}")
    ax.set_xlabel("pulse energy (uJ)")
    ax.set_ylabel("maximum range (km)")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    save(fig, path)


def mass_error(ms: pd.DataFrame, measurable_rel_err: float, path: Path):
    """RMS relative mass error versus true mass (kg) per asteroid, case and model side."""
    fig, ax = plt().subplots(figsize=(7, 3.8))
    for (des, case, side), s in ms.groupby(["designation", "case", "model_side"]):
        ax.loglog(s.true_mass_kg, np.maximum(s.rel_err_rms, 1e-6), marker="o" if side == "eq16" else "x",
                  ls="-" if case == "nominal" else "--",
                  label=f"{des}, {case}, {side} ({s.flyby_km.iat[0]:.1f} km, {s.v_rel_kms.iat[0]:.1f} km/s)")
    ax.axhline(measurable_rel_err, color="k", lw=0.8)
    ax.set_xlabel("true mass (kg)")
    ax.set_ylabel("RMS relative mass error")
    ax.legend(fontsize=6)
    ax.grid(alpha=0.3, which="both")
    save(fig, path)
