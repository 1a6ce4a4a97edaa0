"""Why CR3BP flybys fail in the ephemeris model, and what the encounter re-selection changes.

Study 01 section 4.1 (and its Table of CR3BP vs ephemeris results) finds
about 95 % of the CR3BP-reachable cases again in the ephemeris model; a run
before this diagnosis found 56 %, with survival rising with the CR3BP time of
flight (0 of 40 rows with TOF <= 100 d). For every CR3BP-feasible row of a
finished run this script builds the ephemeris-model set-up exactly as the
stage does (departure epoch t_enc - TOF_CR3BP, halo state mapped to
ECLIPJ2000 at that epoch) and runs the stage's corrector once, warm-started
from the CR3BP solution's impulse magnitudes, t_dv2 and dv1 direction, in
two ways:

- ``old``: the corrector starts at TOF = tof_max (150 d), i.e. it targets
  the asteroid where it is 150 - TOF_CR3BP days after the encounter;
- ``new``: the TOF is first reset to the closest simultaneous approach
  (``ephemeris_model.encounter_reselect_iters`` iterations).

A single corrector call with the CR3BP magnitudes held fixed is a narrow
probe (the ephemeris solution needs other magnitudes, which the stage's
GA and polish find); ``--full N`` therefore also runs the stage's whole
design in both modes on N sampled rows of short TOF.

It prints, per CR3BP TOF bin, how many converge each way and why the others
fail (TOF pushed past the limit, encounter epoch outside the +-120-day
asteroid track, corrector not converged within its iterations, singular
Jacobian), and - if the run has it - the stage's own survival
(``results/impulsive/ephemeris.parquet``) in the same bins.

    python -m neoflyby.diagnostics.ephemeris_survival --results results [--limit N] [--full 20]

Units: days for TOF, m/s for dV, km for misses; epochs TDB.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from ..artifacts import PLAN_KEYS, locate
from . import missing, parser
from ..flyby_problem import FlybyProblem
from ..impulsive import search, stage
from ..io import read_parquet

BINS = [0.0, 100.0, 130.0, 145.0, 150.0 + 1e-6]
LABELS = ["<=100 d", "100-130 d", "130-145 d", ">145 d"]


def _classify(sol, st) -> str:
    if sol.ok:
        return "converged"
    if sol.tof > st.tof_max * (1 + 1e-7) or sol.tof <= 0.0:
        return "TOF out of (0, limit]"
    t_enc = st.t_dep_fixed + sol.tof * st.time_scale
    if t_enc < st.ast_t[0] or t_enc > st.ast_t[-1]:
        return "encounter outside the asteroid track"
    if sol.iterations >= st.max_iter:
        return "not converged in max_iter"
    return "singular step or propagation failure"


def run(results: Path, cfg: dict, limit: int | None = None) -> pd.DataFrame:
    cr = read_parquet(locate(results, "impulsive_cr3bp"))
    feas = cr[cr["feasible"]].sort_values(["lpoint", "ca_tdb_jd", "designation", "departure_index"])
    if limit:
        feas = feas.iloc[:limit]
    dep = read_parquet(locate(results, "departures")).set_index(["lpoint", "departure_index"])
    eph = read_parquet(locate(results, "ephemerides"))
    groups = dict(tuple(eph.groupby(["designation", "ca_tdb_jd"], sort=False)))
    p, pe = cfg["impulsive"], cfg["ephemeris_model"]
    rows = []
    for _, c in feas.iterrows():
        d = dep.loc[(c["lpoint"], int(c["departure_index"]))]
        e = groups[(c["designation"], c["ca_tdb_jd"])]
        dv1_dir = np.array([c["dv1_syn_x_ms"], c["dv1_syn_y_ms"], c["dv1_syn_z_ms"]])
        two = bool(c["dv2_ms"] > 0)
        t2 = (c["t_dv2_days"] if two else 0.0) * 86400.0
        rec = {"designation": c["designation"], "ca_tdb_jd": c["ca_tdb_jd"], "lpoint": c["lpoint"],
               "departure_index": int(c["departure_index"]),
               "tof_cr3bp_days": float(c["tof_days"]), "dv_cr3bp_ms": float(c["dv_total_ms"])}
        for mode, k in (("old", 0), ("new", int(pe.get("encounter_reselect_iters", 4)) or 4)):
            pr = FlybyProblem.ephemeris(d, e, float(c["departure_tdb_jd"]), pe["bodies"], pe["gr"],
                                        dv1_dir_syn=dv1_dir)
            st = search.Setup.from_problem(pr, p["dv_max_ms"], p["tof_max_days"], reselect_iters=k)
            sol = search.solve_fixed(st, float(c["dv1_ms"]), two, t2, float(c["dv2_ms"]) if two else 0.0)
            rec[f"{mode}_outcome"] = _classify(sol, st)
            rec[f"{mode}_tof_days"] = sol.tof / 86400.0 if sol.ok else np.nan
        rec["track_end_before_tof_max"] = bool(st.t_dep_fixed + st.tof_max > st.ast_t[-1])
        rows.append(rec)
    return pd.DataFrame(rows)


def run_stage(results: Path, cfg: dict, n: int, seed: int, tof_max_days: float) -> pd.DataFrame:
    """The stage's own design (GA + one-impulse scan + polish) on a seeded sample of CR3BP-feasible rows with
    TOF_CR3BP <= ``tof_max_days``, once per start mode. Returns one row per (candidate, mode)."""
    cr = read_parquet(locate(results, "impulsive_cr3bp"))
    feas = cr[cr["feasible"] & (cr["tof_days"] <= tof_max_days)].sort_values(stage.KEY).reset_index(drop=True)
    rng = np.random.default_rng(seed)
    pick = feas.iloc[np.sort(rng.choice(len(feas), size=min(n, len(feas)), replace=False))]
    dep = read_parquet(locate(results, "departures"))
    eph = read_parquet(locate(results, "ephemerides"))
    eph = eph[eph["designation"].isin(set(pick["designation"]))]
    out = []
    for mode, k in (("old", 0), ("new", int(cfg["ephemeris_model"].get("encounter_reselect_iters", 4)) or 4)):
        pe = dict(cfg["ephemeris_model"], encounter_reselect_iters=k)
        r = stage.design_ephemeris(pick, dep, eph, dict(cfg["impulsive"]), pe)
        out.append(r.assign(mode=mode))
    return pd.concat(out, ignore_index=True)


def summarise(df: pd.DataFrame, stage_eph: pd.DataFrame | None) -> str:
    out = []
    df = df.copy()
    df["bin"] = pd.cut(df["tof_cr3bp_days"], BINS, labels=LABELS, right=True)
    out.append(f"CR3BP-feasible rows: {len(df)}")
    out.append(f"rows whose asteroid track ends before t_dep + tof_max: {int(df['track_end_before_tof_max'].sum())}")
    hdr = f"{'CR3BP TOF':>10} {'rows':>5} {'old conv':>9} {'new conv':>9}" + (" stage feasible" if stage_eph is not None else "")
    out.append(hdr)
    if stage_eph is not None:
        key = list(PLAN_KEYS)
        df = df.merge(stage_eph[key + ["feasible"]], on=key, how="left")
    for lab in LABELS:
        g = df[df["bin"] == lab]
        line = f"{lab:>10} {len(g):5d} {int((g['old_outcome'] == 'converged').sum()):9d} " \
               f"{int((g['new_outcome'] == 'converged').sum()):9d}"
        if stage_eph is not None:
            line += f" {int(g['feasible'].fillna(False).astype(bool).sum()):14d}"
        out.append(line)
    for mode in ("old", "new"):
        out.append(f"{mode} outcomes: " + ", ".join(f"{k}: {v}" for k, v in df[f"{mode}_outcome"].value_counts().items()))
    ok = df["new_tof_days"].notna()
    if ok.any():
        dt = (df.loc[ok, "new_tof_days"] - df.loc[ok, "tof_cr3bp_days"]).abs()
        out.append(f"new: |TOF_eph - TOF_CR3BP| median {dt.median():.3f} d, within 0.2 d: {int((dt <= 0.2).sum())}/{ok.sum()}")
    return "\n".join(out)


def main(argv=None) -> int:
    ap = parser(__doc__)
    ap.add_argument("--limit", type=int, default=None, help="first N CR3BP-feasible rows only")
    ap.add_argument("--csv", type=Path, default=None, help="write the per-row outcomes here")
    ap.add_argument("--full", type=int, default=0,
                    help="also run the stage's whole design in both start modes on N sampled rows")
    ap.add_argument("--full-tof-max", type=float, default=100.0, help="sample --full rows with TOF_CR3BP <= this (d)")
    ap.add_argument("--seed", type=int, default=13)
    a = ap.parse_args(argv)
    if missing("ephemeris_survival", [locate(a.results, n) for n in ("impulsive_cr3bp", "departures",
                                                                      "ephemerides")], "impulsive_cr3bp"):
        return 2
    cfg = yaml.safe_load(a.config.read_text())
    df = run(a.results, cfg, a.limit)
    se = locate(a.results, "impulsive_ephemeris")

    print(summarise(df, read_parquet(se) if se.exists() else None))
    if a.csv:
        df.to_csv(a.csv, index=False)
    if a.full:
        full = run_stage(a.results, cfg, a.full, a.seed, a.full_tof_max)
        print(f"\nthe stage's design on {a.full} sampled rows with TOF_CR3BP <= {a.full_tof_max:g} d:")
        for mode, g in full.groupby("mode", sort=False):
            ok = g[g["feasible"]]
            dv = (ok["dv_total_ms"] - ok["dv_total_cr3bp_ms"]).abs()
            print(f"  {mode}: {len(ok)} of {len(g)} feasible; |dV - dV_CR3BP| median "
                  f"{dv.median() if len(ok) else float('nan'):.2f} m/s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
