"""Flyby catalogue: the study's tables and figures from the impulsive artifacts (01 sections 6, 7.1, 7.2).

Inputs: ``impulsive/cr3bp.parquet`` and ``impulsive/ephemeris.parquet`` rows
(feasible = reachable). Calendar years are UTC years of the *encounter* for
"reachable asteroids per year" and of the *departure* for the likelihood.

Yearly flyby likelihood (section 7.2): an asteroid reached from departure
point k is taken reachable from the arc of phases [k - 1/2, k + 1/2] / n.
The CubeSat's phase advances by 1 per halo period, so an opportunity
departing at t_dep from arc A is open to the initial phases
A - (t_dep - t_ref) / T (mod 1), t_ref = start of the window. The yearly
likelihood is the measure of the union of those sets over the
opportunities departing in that calendar year; windows of two and three
consecutive years take the union over the years. (Choice: the study's text
counts phases along the orbit at departure; with the phase drift included
the result is the probability for a CubeSat inserted at a uniformly random
phase at t_ref.)

Phasing (section 7.1): transfers to a secondary halo cost about 700 m/s
per unit change of the normalised z amplitude beta = A_z / gamma (Gomez
et al.); with the budget the achievable d beta is budget / 700, and the
phase drift per year follows from the period's derivative along our own
corrected family, dT/d beta, by central differences.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np
import pandas as pd

from .. import timescales as ts
from ..artifacts import PLAN_KEYS
from ..cr3bp import halo as halo_mod
from ..dynamics import cr3bp
from ..ingest.rulectx import window_tdb_jd

COST_PER_DBETA_MS = 700.0


@dataclass(frozen=True)
class Settings:
    """The catalogue's settings: the window (UTC strings), departure points per halo, the halo family, the CR3BP
    mass parameter and length unit (km), the dV budget (m/s) and the TOF limit (days) of the curves' axes."""

    start_utc: str
    end_utc: str
    n_points: int
    family: str
    mu: float
    length_unit_km: float
    dv_max_ms: float
    tof_max_days: float

    @classmethod
    def of(cls, params) -> "Settings":
        """From a rule's params (one attribute per field)."""
        return cls(*(getattr(params, f.name) for f in fields(cls)))

    def config(self) -> dict:
        """The provenance's config subset (the fields that change a table)."""
        return {k: getattr(self, k) for k in ("start_utc", "end_utc", "n_points", "family", "dv_max_ms",
                                              "tof_max_days")}


def tables(cr: pd.DataFrame, ep: pd.DataFrame, targets: pd.DataFrame, halos: pd.DataFrame, s: Settings) -> dict:
    """Every table of the catalogue from both impulsive tables (feasible = reachable), the targets and the halo
    orbits: ``per_asteroid``, ``per_year``, ``cumulative`` (1 m/s and 1 d steps up to the budget and the limit),
    ``likelihood`` (section 7.2), ``agreement`` (a dict) and ``phasing`` (section 7.1)."""
    halos = halos[halos["family"] == s.family]
    start, _ = window_tdb_jd(s.start_utc, s.end_utc)
    years = list(range(int(s.start_utc[:4]), int(s.end_utc[:4]) + 1))
    both = (("cr3bp", cr), ("ephemeris", ep))
    dv_grid = np.arange(0, s.dv_max_ms + 1e-9, 1.0)
    tof_grid = np.arange(0, s.tof_max_days + 1e-9, 1.0)
    periods = dict(zip(halos["lpoint"], halos["period_days"]))
    return {
        "per_asteroid": pd.concat([per_asteroid(df, targets, m) for m, df in both], ignore_index=True),
        "per_year": pd.concat([per_year(df, m, years) for m, df in both], ignore_index=True),
        "cumulative": pd.concat([cumulative(df, m, dv_grid, tof_grid) for m, df in both], ignore_index=True),
        "likelihood": pd.concat([likelihood(df, m, s.n_points, periods, start, years) for m, df in both],
                                ignore_index=True),
        "agreement": agreement(cr, ep),
        "phasing": pd.DataFrame([phasing_capability(r, s.mu, s.length_unit_km, s.dv_max_ms)
                                 for _, r in halos.iterrows()]),
    }


def log_tables(t: dict, log) -> None:
    """The catalogue's headline numbers to the rule's log."""
    for (model, lp), g in t["per_asteroid"].groupby(["model", "lpoint"]):
        log.info("%s %s: %d reachable asteroids (%d encounters)", model, lp, g["designation"].nunique(), len(g))
    lk = t["likelihood"]
    for _, r in lk[lk["start_year"] == -1].iterrows():
        log.info("likelihood %s %s over %d year(s): %.3f", r["model"], r["lpoint"], r["window_years"], r["likelihood"])
    log.info("agreement: %s", t["agreement"])
    log.info("phasing: %s", t["phasing"].to_dict("records"))


def polar_maps(cr: pd.DataFrame, ep: pd.DataFrame, n_points: int, folder) -> int:
    """One polar map (dV against the departure phase) per feasible (asteroid, encounter, L-point) and model,
    under ``folder``; returns how many."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    n = 0
    for model, df in (("cr3bp", cr), ("ephemeris", ep)):
        for (des, ca, lp), _ in df[df["feasible"]].groupby(["designation", "ca_tdb_jd", "lpoint"]):
            polar_map(df[(df.designation == des) & (df.ca_tdb_jd == ca) & (df.lpoint == lp)], n_points,
                      f"{des} from {lp} ({model})", str(folder / f"{lp}_{slug(des)}_{int(ca)}_{model}.png"))
            n += 1
    return n


def _year(jd):
    return pd.Series(ts.tdb_jd_to_utc_iso(np.asarray(jd, dtype=float))).str[:4].astype(int).to_numpy()


PER_ASTEROID_COLS = ["model", "designation", "ca_tdb_jd", "lpoint", "dv_min_ms", "dv_max_ms", "tof_min_days",
                     "tof_max_days", "v_flyby_min_kms", "v_flyby_max_kms", "n_halo_points", "ca_utc", "H",
                     "diameter_m", "ca_dist_au"]


def per_asteroid(df: pd.DataFrame, targets: pd.DataFrame, model: str) -> pd.DataFrame:
    """One row per reachable (asteroid encounter, L-point) of a design table in ``model``: the dV (m/s), TOF
    (days) and flyby speed (km/s) ranges over its feasible departure points, with the target's facts. No
    feasible design: an empty table with the same columns (:data:`PER_ASTEROID_COLS`)."""
    ok = df[df["feasible"]]
    if ok.empty:
        return pd.DataFrame({c: pd.Series(dtype="string" if c in ("model", "designation", "lpoint", "ca_utc")
                                          else "float64") for c in PER_ASTEROID_COLS})
    g = ok.groupby(["designation", "ca_tdb_jd", "lpoint"])
    out = g.agg(dv_min_ms=("dv_total_ms", "min"), dv_max_ms=("dv_total_ms", "max"),
                tof_min_days=("tof_days", "min"), tof_max_days=("tof_days", "max"),
                v_flyby_min_kms=("v_flyby_kms", "min"), v_flyby_max_kms=("v_flyby_kms", "max"),
                n_halo_points=("departure_index", "nunique")).reset_index()
    t = targets.drop_duplicates(["designation", "ca_tdb_jd"])[["designation", "ca_tdb_jd", "ca_utc", "H",
                                                              "diameter_m", "ca_dist_au"]]
    out = out.merge(t, on=["designation", "ca_tdb_jd"], how="left")
    out.insert(0, "model", model)
    return out.sort_values(["lpoint", "ca_tdb_jd"]).reset_index(drop=True)


def per_year(df: pd.DataFrame, model: str, years) -> pd.DataFrame:
    ok = df[df["feasible"]]
    rows = []
    for lp in ("L1", "L2"):
        sub = ok[ok["lpoint"] == lp]
        yrs = _year(sub["encounter_tdb_jd"]) if len(sub) else np.array([], int)
        for y in years:
            rows.append({"model": model, "lpoint": lp, "year": y,
                         "reachable_asteroids": int(sub.loc[yrs == y, "designation"].nunique()) if len(sub) else 0})
    return pd.DataFrame(rows)


def cumulative(df: pd.DataFrame, model: str, dv_grid, tof_grid) -> pd.DataFrame:
    ok = df[df["feasible"]]
    rows = []
    for lp in ("L1", "L2"):
        sub = ok[ok["lpoint"] == lp]
        best_dv = sub.groupby("designation")["dv_total_ms"].min()
        best_tof = sub.groupby("designation")["tof_days"].min()
        for v in dv_grid:
            rows.append({"model": model, "lpoint": lp, "axis": "dv_ms", "value": v, "n": int((best_dv <= v).sum())})
        for v in tof_grid:
            rows.append({"model": model, "lpoint": lp, "axis": "tof_days", "value": v, "n": int((best_tof <= v).sum())})
    return pd.DataFrame(rows)


def agreement(cr: pd.DataFrame, ep: pd.DataFrame) -> dict:
    key = list(PLAN_KEYS)
    a = cr[cr["feasible"]][key + ["dv_total_ms", "tof_days"]]
    b = ep[ep["feasible"]][key + ["dv_total_ms", "tof_days"]]
    m = a.merge(b, on=key, suffixes=("_cr3bp", "_eph"))
    d = (m["dv_total_ms_eph"] - m["dv_total_ms_cr3bp"]).to_numpy()
    t = (m["tof_days_eph"] - m["tof_days_cr3bp"]).to_numpy()

    def stats(x):
        if x.size == 0:
            return {}
        return {"median": float(np.median(x)), "p85": float(np.percentile(x, 85)), "p90": float(np.percentile(x, 90)),
                "max": float(np.max(x)), "min": float(np.min(x)), "mean_abs": float(np.mean(np.abs(x)))}

    return {"cr3bp_feasible_rows": int(len(a)), "ephemeris_feasible_rows": int(len(b)),
            "share_still_reachable_rows": float(len(m) / len(a)) if len(a) else float("nan"),
            "cr3bp_asteroids": int(a["designation"].nunique()), "ephemeris_asteroids": int(b["designation"].nunique()),
            "dv_diff_ms": stats(d), "tof_diff_days": stats(t)}


def _union_length(intervals) -> float:
    """Measure of a union of arcs (start, width <= 1) on the unit circle."""
    segs = []
    for a, w in intervals:
        a %= 1.0
        if a + w <= 1.0:
            segs.append((a, a + w))
        else:
            segs.append((a, 1.0))
            segs.append((0.0, a + w - 1.0))
    if not segs:
        return 0.0
    segs.sort()
    total, cur_a, cur_b = 0.0, segs[0][0], segs[0][1]
    for a, b in segs[1:]:
        if a > cur_b:
            total += cur_b - cur_a
            cur_a, cur_b = a, b
        else:
            cur_b = max(cur_b, b)
    return min(1.0, total + cur_b - cur_a)


def likelihood(df: pd.DataFrame, model: str, n_points: int, period_days: dict, t_ref_jd: float, years) -> pd.DataFrame:
    ok = df[df["feasible"]]
    rows = []
    for lp in ("L1", "L2"):
        sub = ok[ok["lpoint"] == lp]
        if len(sub) == 0:
            yrs = np.array([], int)
        else:
            yrs = _year(sub["departure_tdb_jd"])
        T = period_days.get(lp, np.nan)
        arcs = []
        for (_, r), y in zip(sub.iterrows(), yrs):
            start = (r["departure_index"] - 0.5) / n_points - (r["departure_tdb_jd"] - t_ref_jd) / T
            arcs.append((y, start, 1.0 / n_points))
        for span in (1, 2, 3):
            vals = []
            for y0 in years:
                if y0 + span - 1 > years[-1]:
                    continue
                sel = [(a, w) for (y, a, w) in arcs if y0 <= y <= y0 + span - 1]
                val = _union_length(sel)
                vals.append(val)
                rows.append({"model": model, "lpoint": lp, "window_years": span, "start_year": y0, "likelihood": val})
            rows.append({"model": model, "lpoint": lp, "window_years": span, "start_year": -1,
                         "likelihood": float(np.mean(vals)) if vals else float("nan")})
    return pd.DataFrame(rows)


def phasing_capability(halo_row, mu: float, length_unit_km: float, dv_budget_ms: float) -> dict:
    """Phase drift per year reachable through a secondary halo with the dV budget (section 7.1)."""
    _, gamma = cr3bp.collinear_point(halo_row["lpoint"], mu)
    z_range_km = halo_row["extent_z_km"]
    res = {}
    for f in (0.98, 1.02):
        h = halo_mod.halo_for_extents(halo_row["lpoint"], mu, length_unit_km, (np.nan, np.nan, f * z_range_km),
                                      halo_row["family"], weights=(0, 0, 1))
        res[f] = (h.extents_nd[2] / 2 / gamma, h.period)
    (b1, T1), (b2, T2) = res[0.98], res[1.02]
    dT_dbeta = (T2 - T1) / (b2 - b1)
    T_days = halo_row["period_days"]
    nd_to_days = T_days / halo_row["period_nd"]
    dbeta = dv_budget_ms / COST_PER_DBETA_MS
    dT_days = abs(dT_dbeta * dbeta) * nd_to_days
    drift = 360.0 * dT_days / T_days * (365.25 / T_days)
    return {"lpoint": halo_row["lpoint"], "beta": float(halo_row["extent_z_km"] / 2 / length_unit_km / gamma),
            "dT_dbeta_days": float(dT_dbeta * nd_to_days), "dbeta_budget": dbeta, "dT_days": dT_days,
            "phase_drift_deg_per_year": drift, "cost_per_dbeta_ms": COST_PER_DBETA_MS}


def slug(s: str) -> str:
    return re.sub(r"[^A-Za-z0-9]+", "_", s).strip("_")


def polar_map(rows: pd.DataFrame, n_points: int, title: str, path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(4.2, 4.2), dpi=100)
    ax = fig.add_subplot(projection="polar")
    th = 2 * np.pi * np.arange(n_points) / n_points
    ax.scatter(th, np.zeros(n_points), s=10, color="0.7")
    ok = rows[rows["feasible"]]
    sc = ax.scatter(2 * np.pi * ok["departure_index"] / n_points, ok["dv_total_ms"], c=ok["tof_days"], cmap="viridis",
                    vmin=0, vmax=150, s=40)
    ax.set_rlim(0, 80)
    ax.set_title(title, fontsize=8)
    fig.colorbar(sc, ax=ax, shrink=0.7, label="TOF [days]")
    ax.set_xlabel("phase along the halo; radius = dV [m/s]", fontsize=7)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def plots(per_year_df, cum_df, cr, ep, outdir) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = []
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6), dpi=110, sharey=True)
    for ax, lp in zip(axes, ("L1", "L2")):
        for k, (model, g) in enumerate(per_year_df[per_year_df["lpoint"] == lp].groupby("model")):
            ax.bar(g["year"] + (k - 0.5) * 0.38, g["reachable_asteroids"], width=0.38, label=model)
        ax.set_title(f"reachable asteroids per year from {lp}")
        ax.set_xlabel("encounter year (UTC)")
        ax.legend()
    fig.tight_layout()
    p = f"{outdir}/reachable_per_year.png"
    fig.savefig(p)
    plt.close(fig)
    paths.append(p)
    for axis, label in (("dv_ms", "available dV [m/s]"), ("tof_days", "maximum TOF [days]")):
        fig, ax = plt.subplots(figsize=(5.5, 3.6), dpi=110)
        for (model, lp), g in cum_df[cum_df["axis"] == axis].groupby(["model", "lpoint"]):
            ax.plot(g["value"], g["n"], label=f"{lp} {model}", ls="-" if model == "cr3bp" else "--")
        ax.set_xlabel(label)
        ax.set_ylabel("cumulative reachable asteroids")
        ax.grid(alpha=0.3)
        ax.legend()
        fig.tight_layout()
        p = f"{outdir}/cumulative_vs_{axis}.png"
        fig.savefig(p)
        plt.close(fig)
        paths.append(p)
    key = list(PLAN_KEYS)
    m = cr[cr["feasible"]].merge(ep[ep["feasible"]], on=key, suffixes=("_c", "_e"))
    fig, ax = plt.subplots(figsize=(5.5, 3.6), dpi=110)
    if len(m):
        ax.hist(m["dv_total_ms_e"] - m["dv_total_ms_c"], bins=30)
    ax.set_xlabel("dV ephemeris - dV CR3BP [m/s]")
    ax.set_ylabel("trajectories")
    fig.tight_layout()
    p = f"{outdir}/dv_difference.png"
    fig.savefig(p)
    plt.close(fig)
    paths.append(p)
    return paths
