"""What the refinement rules need besides the stage's tables (01 sections 4.2 and 5): the row memos keyed by
the settings that change a row, the verdict counts for the log and the
provenance, and the summary's figures. The rule scripts read, call :mod:`neoflyby.refine.stage` /
:mod:`neoflyby.refine.low_thrust_stage` / :mod:`neoflyby.refine.summary` and write the artifact.
"""

from __future__ import annotations

import logging
import re
import shutil
from pathlib import Path

import numpy as np
import pandas as pd

from ..design_rows import log_reasons
from ..rowmemo import RowMemo
from . import summary as rs

log = logging.getLogger("neoflyby")


def memo(params, name: str, settings: dict, code_module) -> RowMemo:
    """The row memo of a refinement rule (``name``: its table, e.g. ``multi_impulse_cr3bp``): keyed by
    ``settings`` (the memo's subset of the stage's section), the ephemeris model, the CR3BP constants of the
    rule's ``params`` and the code of ``code_module``; ``params.memo_dir`` empty keeps no memo."""
    cfg = {"settings": settings, "ephemeris_model": dict(params.ephemeris_model), "mu": params.mu,
           "length_unit_km": params.length_unit_km}
    return RowMemo(params.memo_dir or None, name, cfg, code=[code_module.__file__])


def feasible_counts(out: pd.DataFrame, reference_col: str, what: str) -> dict:
    """Log how many rows are feasible and their dV above the reference column ``reference_col`` (m/s); the
    counts for the provenance."""
    n_ok = int(out["feasible"].sum()) if len(out) else 0
    if n_ok:
        f = out[out["feasible"]]
        d = (f["dv_total_ms"] - f[reference_col]).to_numpy()
        log.info("%d of %d feasible; dV - %s dV: median %.3f, p90 %.3f, max %.3f m/s", n_ok, len(out), what,
                 np.median(d), np.percentile(d, 90), d.max())
        if "continuation" in f:
            log.info("continuation used %d, extra impulses %d", int(out["continuation"].fillna(False).astype(bool).sum()),
                     int(out["extra_impulses"].fillna(0).sum()))
    return {"rows": len(out), "feasible": n_ok}


def low_thrust_counts(out: pd.DataFrame) -> dict:
    """Log the low-thrust verdicts (suboptimal guesses, optima, IPOPT figures); the counts for the provenance."""
    n_ok = int(out["feasible"].sum()) if len(out) else 0
    n_sub = int(out["subopt_feasible"].sum()) if len(out) else 0
    if len(out):
        log_reasons(log, out, "not feasible")
        n_lin = int((out["subopt_variant"] == "linear").sum())
        log.info("suboptimal guess for %d of %d (%d only with linearly varying directions); optimal %d",
                 n_sub, len(out), n_lin, n_ok)
        f = out[out["feasible"].astype(bool)]
        c = f[rs.collocation_designed(f)]
        if len(f) > len(c):
            log.info("%d of %d optimal rows keep the validated guess (the collocation ended above it or failed)",
                     len(f) - len(c), len(f))
        if len(c):
            log.info("IPOPT iterations median %d, solve time median %.2f s; bang-bang share median %.3f",
                     int(np.median(c["ipopt_iterations"])), float(np.median(c["solve_wall_s"])),
                     float(np.median(c["bangbang_share"])))
    return {"candidates": len(out), "subopt_feasible": n_sub, "feasible": n_ok}


def summary_tables(tables_of) -> tuple[pd.DataFrame, list, pd.DataFrame]:
    """(comparisons, low-thrust facts, per-departure table) of both models; ``tables_of(model)`` gives that
    model's {"impulsive", "multi", "quasi", "lt"} tables."""
    comp, facts, per = [], [], []
    for model in ("cr3bp", "ephemeris"):
        t = tables_of(model)
        log.info("%s: read %s", model, {k: len(v) for k, v in t.items()})
        comp += rs.compare(model, t["impulsive"], t["multi"], t["quasi"], t["lt"])
        facts.append(rs.low_thrust_facts(model, t["impulsive"], t["lt"]))
        per.append(rs.per_departure(model, t["impulsive"], t["multi"], t["quasi"], t["lt"]))
    comp = pd.DataFrame(comp)
    for _, r in comp.iterrows():
        log.info("%s %s: %d/%d computed; dV diff median %.3f p85 %.3f p90 %.3f max %.3f m/s; TOF diff median %.3f d",
                 r["model"], r["comparison"], r["n_computed"], r["n_reference"], r["dv_diff_median_ms"],
                 r["dv_diff_p85_ms"], r["dv_diff_p90_ms"], r["dv_diff_max_ms"], r["tof_diff_median_days"])
    for f in facts:
        log.info("low thrust facts: %s", f)
    return comp, facts, pd.concat(per, ignore_index=True)


def asteroid_figures(per: pd.DataFrame, fig_dir) -> int:
    """One dV/TOF figure per (model, asteroid, encounter, L-point) under ``fig_dir``, built in a scratch folder
    and renamed into place (an interrupted rule leaves no half-written folder); returns how many."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig_dir = Path(fig_dir)
    tmp = fig_dir.with_name(fig_dir.name + ".tmp")
    tmp.mkdir(parents=True, exist_ok=True)
    n = 0
    for (model, des, ca, lp), block in per.groupby(["model", "designation", "ca_tdb_jd", "lpoint"]):
        fig, (a1, a2) = plt.subplots(2, 1, figsize=(6.4, 5.6), sharex=True)
        rs.plot_asteroid(a1, a2, block, f"{des} from {lp}, {model} model (encounter JD {ca:.1f} TDB)")
        a1.legend(fontsize=6)
        fig.tight_layout()
        safe = re.sub(r"[^A-Za-z0-9]+", "_", f"{model}_{lp}_{des}_{ca:.0f}").strip("_")
        fig.savefig(tmp / f"{safe}.png", dpi=90)
        plt.close(fig)
        n += 1
    if fig_dir.exists():
        shutil.rmtree(fig_dir)
    tmp.rename(fig_dir)
    return n
