"""Comparison tables and figures of the refinement stage (01 sections 4.2 and 5).

Comparisons, per model (CR3BP, ephemeris), each over the rows where both
sides exist:

* ``intermediate_vs_impulsive``: multi-impulse dV - impulsive dV;
* ``quasi_vs_intermediate``: quasi-impulsive dV - intermediate dV;
* ``lt_suboptimal_vs_impulsive``: suboptimal low-thrust dV - impulsive dV
  (TOF difference: suboptimal TOF - impulsive TOF);
* ``lt_optimal_vs_suboptimal``: optimal low-thrust dV - suboptimal dV;
* ``lt_optimal_vs_impulsive`` (extra): optimal low-thrust dV - impulsive dV.

Each row: reference count (rows of the reference model), computed count,
share computed, dV difference median / 85th / 90th percentile / max / min
(m/s) and TOF difference median / max |.| (days). dV of the thrusting
models is the rocket-equation dV of the propellant used.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..design_rows import KEY

COMPARISONS = ["intermediate_vs_impulsive", "quasi_vs_intermediate", "lt_suboptimal_vs_impulsive",
               "lt_optimal_vs_suboptimal", "lt_optimal_vs_impulsive"]


def _stats(name, model, n_ref, d_dv, d_tof):
    d_dv = np.asarray(d_dv, float)
    d_tof = np.asarray(d_tof, float)
    row = {"model": model, "comparison": name, "n_reference": int(n_ref), "n_computed": int(d_dv.size),
           "share_computed": float(d_dv.size / n_ref) if n_ref else np.nan}
    if d_dv.size:
        row.update({"dv_diff_median_ms": float(np.median(d_dv)), "dv_diff_p85_ms": float(np.percentile(d_dv, 85)),
                    "dv_diff_p90_ms": float(np.percentile(d_dv, 90)), "dv_diff_max_ms": float(d_dv.max()),
                    "dv_diff_min_ms": float(d_dv.min()), "tof_diff_median_days": float(np.median(d_tof)),
                    "tof_diff_absmax_days": float(np.abs(d_tof).max())})
    else:
        row.update({k: np.nan for k in ("dv_diff_median_ms", "dv_diff_p85_ms", "dv_diff_p90_ms", "dv_diff_max_ms",
                                        "dv_diff_min_ms", "tof_diff_median_days", "tof_diff_absmax_days")})
    return row


def _feasible(df):
    return df[df["feasible"].astype(bool)] if len(df) else df


def compare(model: str, imp: pd.DataFrame, multi: pd.DataFrame, quasi: pd.DataFrame, lt: pd.DataFrame) -> list[dict]:
    """The comparison rows of one model."""
    imp_f, multi_f, quasi_f = _feasible(imp), _feasible(multi), _feasible(quasi)
    rows = []
    d = multi_f["dv_total_ms"] - multi_f["dv_impulsive_ms"] if len(multi_f) else []
    rows.append(_stats("intermediate_vs_impulsive", model, len(imp_f), d, np.zeros(len(d))))
    d = quasi_f["dv_total_ms"] - quasi_f["dv_intermediate_ms"] if len(quasi_f) else []
    rows.append(_stats("quasi_vs_intermediate", model, len(multi_f), d, np.zeros(len(d))))
    sub = lt[lt["subopt_feasible"].astype(bool)] if len(lt) else lt
    rows.append(_stats("lt_suboptimal_vs_impulsive", model, len(imp_f),
                       sub["subopt_dv_ms"] - sub["dv_impulsive_ms"] if len(sub) else [],
                       sub["subopt_tof_days"] - sub["tof_impulsive_days"] if len(sub) else []))
    opt = _feasible(lt)
    # what the optimiser gains on its guess: over the rows it designed (a kept guess has no gain to measure)
    col = opt[collocation_designed(opt)] if len(opt) else opt
    rows.append(_stats("lt_optimal_vs_suboptimal", model, len(sub),
                       col["dv_total_ms"] - col["subopt_dv_ms"] if len(col) else [],
                       col["tof_days"] - col["subopt_tof_days"] if len(col) else []))
    rows.append(_stats("lt_optimal_vs_impulsive", model, len(imp_f),
                       opt["dv_total_ms"] - opt["dv_impulsive_ms"] if len(opt) else [],
                       opt["tof_days"] - opt["tof_impulsive_days"] if len(opt) else []))
    return rows


def low_thrust_facts(model: str, imp: pd.DataFrame, lt: pd.DataFrame) -> dict:
    """Counts the study asks for: suboptimal failures with an impulsive solution, linear-direction recoveries,
    bang-bang share, IPOPT effort."""
    n_imp = int(_feasible(imp).shape[0])
    out = {"model": model, "impulsive_feasible": n_imp, "lt_rows": int(len(lt))}
    if not len(lt):
        return out
    sub = lt["subopt_feasible"].astype(bool)
    opt = lt["feasible"].astype(bool)
    out.update({
        "subopt_feasible": int(sub.sum()),
        "subopt_failed_with_impulsive": int((~sub).sum()),
        "subopt_fixed": int((lt["subopt_variant"] == "fixed").sum()),
        "subopt_linear_recovered": int((lt["subopt_variant"] == "linear").sum()),
        "optimal_feasible": int(opt.sum()),
        "optimal_better_than_subopt": int((opt & (lt["dv_total_ms"] < lt["subopt_dv_ms"])).sum()),
    })
    if opt.any():
        f = lt[opt]
        out.update({"miss_km_max": float(f["miss_km"].max()),
                    "n_arcs_counts": {str(k): int(v) for k, v in f["n_arcs"].value_counts().sort_index().items()}})
        # the profile's figures are over the rows the collocation designed (a kept guess is full-thrust arcs);
        # the solver's effort over every row with a validated collocation, kept or not
        c = f[collocation_designed(f)]
        solved = f[f["collocation_dv_ms"].notna()] if "collocation_dv_ms" in f.columns else f
        out["optimal_kept_guess"] = int(len(f) - len(c))
        if len(c):
            out.update({"bangbang_share_median": float(np.median(c["bangbang_share"])),
                        "bangbang_share_min": float(c["bangbang_share"].min())})
        if len(solved):
            out.update({"ipopt_iterations_median": float(np.median(solved["ipopt_iterations"])),
                        "ipopt_iterations_p90": float(np.percentile(solved["ipopt_iterations"], 90)),
                        "ipopt_solve_wall_s_median": float(np.median(solved["solve_wall_s"])),
                        "ipopt_solve_wall_s_p90": float(np.percentile(solved["solve_wall_s"], 90)),
                        "collocation_miss_km_median": float(np.median(solved["collocation_miss_km"]))})
    return out


def collocation_designed(lt: pd.DataFrame) -> pd.Series:
    """True for the low-thrust rows whose design is the collocation's (``source`` "collocation"; every row of
    an artifact written before the stage could keep its guess)."""
    if "source" not in lt.columns or lt["source"].isna().all():
        return pd.Series(True, index=lt.index)
    return lt["source"].eq("collocation")


def per_departure(model: str, imp, multi, quasi, lt) -> pd.DataFrame:
    """One row per candidate key with the dV and TOF of every thrusting model (NaN where infeasible), and
    ``lt_optimal_by``: which low-thrust step designed the optimal row ("collocation", or "guess" where the stage
    kept its validated guess, ``low_thrust_stage.keeps_guess``)."""
    base = _feasible(imp)[KEY + ["dv_total_ms", "tof_days"]].rename(
        columns={"dv_total_ms": "dv_impulsive_ms", "tof_days": "tof_impulsive_days"})
    if len(lt):     # which step designed the optimal row: "collocation" or "guess" (kept, keeps_guess)
        lt = lt.assign(lt_optimal_by=np.where(collocation_designed(lt), "collocation", "guess"))
    parts = [(multi, "dv_total_ms", "dv_intermediate_ms", None, None), (quasi, "dv_total_ms", "dv_quasi_ms", None, None),
             (lt, "subopt_dv_ms", "dv_lt_subopt_ms", "subopt_tof_days", "tof_lt_subopt_days"),
             (lt, "dv_total_ms", "dv_lt_optimal_ms", "tof_days", "tof_lt_optimal_days"),
             (lt, "lt_optimal_by", "lt_optimal_by", None, None)]
    for df, col, name, tcol, tname in parts:
        if not len(df):
            base[name] = np.nan
            if tname:
                base[tname] = np.nan
            continue
        ok = df["subopt_feasible"].astype(bool) if col == "subopt_dv_ms" else df["feasible"].astype(bool)
        keep = df.loc[ok, KEY + [col] + ([tcol] if tcol else [])].rename(columns={col: name, **({tcol: tname} if tcol else {})})
        base = base.merge(keep, on=KEY, how="left")
    base.insert(0, "model", model)
    return base


def plot_asteroid(ax_dv, ax_tof, block: pd.DataFrame, title: str):
    """dV and TOF along the halo (departure index) for every thrusting model of one asteroid encounter."""
    b = block.sort_values("departure_index")
    x = b["departure_index"].to_numpy()
    styles = [("dv_impulsive_ms", "tof_impulsive_days", "impulsive", "o-"),
              ("dv_intermediate_ms", None, "intermediate (1.5 m/s every 40 min)", "s--"),
              ("dv_quasi_ms", None, "quasi-impulsive (5 mN, 20 min)", "^:"),
              ("dv_lt_subopt_ms", "tof_lt_subopt_days", "low thrust, suboptimal", "v-."),
              ("dv_lt_optimal_ms", "tof_lt_optimal_days", "low thrust, optimal", "D-")]
    for dv, tof, label, st in styles:
        ax_dv.plot(x, b[dv], st, label=label, ms=4)
        ax_tof.plot(x, b[tof if tof else "tof_impulsive_days"], st, label=label, ms=4)
    ax_dv.set_ylabel("dV (m/s)")
    ax_tof.set_ylabel("TOF (days)")
    ax_tof.set_xlabel("departure point index along the halo")
    ax_dv.set_title(title, fontsize=9)
    ax_dv.grid(alpha=0.3)
    ax_tof.grid(alpha=0.3)
