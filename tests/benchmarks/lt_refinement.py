"""Is the low-thrust optimum converged? The refinement table of issue 33 from the design reference's low-thrust part.

The low-thrust reference (``design_reference.py low-thrust``, 01 section 5) starts from each sampled
candidate's cheapest reference impulsive design, runs the stage's suboptimal guess with ``--budget`` times its
generations, then the stage's collocation at ``collocation_intervals`` x 1, 2, 4 (each level from the last,
until the validated dV moves < 0.05 m/s: ``mesh_dv_ms``), and a pattern search of the encounter epoch with the
departure held (``enc_offset_days``). This script reads that table and prints, per found row and in total:

* the mesh: the validated dV at x1, x2, x4 (blank where the level was not needed, ``failed`` where it did
  not validate), how far the optimum moved from the first validated level to the kept one, converged or not;
* the free encounter epoch: the offset kept and how many rows moved;
* against the impulsive design it started from: dV and TOF differences (the study: -20 to +15 m/s, about
  +-10 d in the CR3BP), how many rows lie above +15 m/s at the first level and after the refinement;
* the bang-bang share (the study: "always" bang-bang) and the rows per impulsive-dV band (the sample's
  stratification).

With ``--run RUN_DIR`` it adds the run's low-thrust row of each candidate (dV and ``source``) beside it.

The refinement runs the stage's own guess and collocation (the guess at ``--budget`` x ``low_thrust.ga_gen``
generations, 1 x 8 unless the build's ``args`` metadata says otherwise; a finer mesh; a moved epoch): this is a
consistency check of the stage's optimum, not an independent one.

    python tests/benchmarks/lt_refinement.py REFERENCE_DIR [--model cr3bp] [--run RUN_DIR] [--rows]

REFERENCE_DIR: a frozen reference or the build directory (``low_thrust_{model}.parquet`` or its
``low_thrust_{model}_chunk_*.parquet``). Units: m/s, days.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd

KEY = ["designation", "ca_tdb_jd", "lpoint", "departure_index"]
BANDS = [0, 10, 20, 40, 60, 80, 100]
STUDY_MAX_EXCESS_MS = 15.0


def read_reference(ref_dir: Path, model: str) -> pd.DataFrame:
    """The low-thrust reference rows of ``model`` (the frozen table, else the build's chunks together)."""
    f = ref_dir / f"low_thrust_{model}.parquet"
    files = [f] if f.exists() else sorted(ref_dir.glob(f"low_thrust_{model}_chunk_*.parquet"))
    if not files:
        raise SystemExit(f"{ref_dir}: no low_thrust_{model}.parquet nor low_thrust_{model}_chunk_*.parquet "
                         f"(build them with tests/benchmarks/design_reference.py low-thrust {model} ...)")
    return pd.concat([pd.read_parquet(x) for x in files], ignore_index=True)


def mesh_columns(d: pd.DataFrame) -> pd.DataFrame:
    """x1, x2, x4 validated dV (m/s, NaN where not run or failed), ``failed_levels``, ``first_dv`` (first
    validated level) and ``move_ms`` (kept dV minus first validated)."""
    out = d.copy()
    lv = out["mesh_dv_ms"].apply(lambda v: list(v) + [np.nan] * (3 - len(v)))
    for k, name in enumerate(("x1", "x2", "x4")):
        out[name] = [float(v[k]) for v in lv]
    out["levels_run"] = out["mesh_dv_ms"].apply(len)
    out["failed_levels"] = out["mesh_dv_ms"].apply(lambda v: int(np.sum(~np.isfinite(np.asarray(v, float)))))
    out["first_dv"] = out["mesh_dv_ms"].apply(
        lambda v: next((float(x) for x in v if np.isfinite(x)), np.nan))
    out["move_ms"] = out["dv_total_ms"] - out["first_dv"]
    out["excess_ms"] = out["dv_total_ms"] - out["impulsive_dv_total_ms"]
    out["excess_first_ms"] = out["first_dv"] - out["impulsive_dv_total_ms"]
    out["dtof_days"] = out["tof_days"] - out["impulsive_tof_days"]
    return out


def fmt(x, w=8, p=3):
    return f"{x:{w}.{p}f}" if np.isfinite(x) else " " * (w - 1) + "-"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("reference", type=Path)
    ap.add_argument("--model", choices=("cr3bp", "ephemeris"), default="cr3bp")
    ap.add_argument("--run", type=Path, default=None, help="a finished run's directory: its row beside each")
    ap.add_argument("--rows", action="store_true", help="print every row, not only the summary")
    a = ap.parse_args(argv)

    d = read_reference(a.reference, a.model)
    n_cand = d.drop_duplicates(KEY).shape[0]
    f = mesh_columns(d[d["found"].astype(bool)])
    if f.empty:
        raise SystemExit(f"{a.reference}: no found low-thrust {a.model} row")
    if a.run is not None:
        from neoflyby import artifacts
        from neoflyby.io import read_parquet

        run = read_parquet(a.run / artifacts.path(f"low_thrust_{a.model}"))
        src = (run["source"] if "source" in run.columns else pd.Series(None, index=run.index)).astype(object)
        run = run.assign(run_dv=np.where(run["ceiling_feasible"].astype(bool), run["dv_total_ms"], np.nan),
                         run_source=src.fillna("(before the source column)"))[KEY + ["run_dv", "run_source"]]
        f = f.merge(run, on=KEY, how="left")
    kept = ", ".join(f"{int(k)}: {v}" for k, v in f["intervals"].value_counts().sort_index().items())
    print(f"low-thrust {a.model} reference: {n_cand} candidates, {len(f)} found rows "
          f"({f.drop_duplicates(KEY).shape[0]} candidates); intervals of the kept level (rows): {kept}")
    if a.rows:
        head = f"{'row':<40} {'imp':>7} {'x1':>8} {'x2':>8} {'x4':>8} {'move':>7} {'enc d':>6} {'LT-imp':>7} {'dTOF':>6} {'bang':>5}"
        print(head + ("  run" if a.run else ""))
        for _, r in f.sort_values("impulsive_dv_total_ms").iterrows():
            name = f"{r['designation']} {r['lpoint']} dep {r['departure_index']}"
            lv = " ".join("  failed" if (k < r["levels_run"] and not np.isfinite(r[c])) else fmt(r[c])
                          for k, c in enumerate(("x1", "x2", "x4")))
            line = (f"{name:<40} {r['impulsive_dv_total_ms']:7.2f} {lv} {fmt(r['move_ms'], 7)} "
                    f"{r['enc_offset_days']:+6.3f} {r['excess_ms']:+7.2f} {r['dtof_days']:+6.2f} {r['bangbang_share']:5.3f}")
            if a.run is not None:
                line += f"  {fmt(r['run_dv'])} ({r['run_source']})"
            print(line)

    mv = f["move_ms"].abs()
    print("\nmesh refinement (first validated level -> kept level):")
    print(f"  rows needing x4: {int((f['levels_run'] == 3).sum())}; not converged to 0.05 m/s within x4: "
          f"{int((~f['mesh_converged'].astype(bool)).sum())}; a level that did not validate: "
          f"{int((f['failed_levels'] > 0).sum())}")
    print(f"  |move| median {mv.median():.4f}, p95 {mv.quantile(0.95):.4f}, max {mv.max():.4f} m/s; "
          f"> 0.05: {int((mv > 0.05).sum())}, > 0.5: {int((mv > 0.5).sum())}")
    off = f["enc_offset_days"].to_numpy(float)
    print(f"free encounter epoch (departure held): {int((off != 0).sum())} of {len(f)} rows moved it, "
          f"max |offset| {np.abs(off).max():.4f} d")
    ex, ex1 = f["excess_ms"], f["excess_first_ms"]
    print(f"low thrust - impulsive dV: min {ex.min():+.2f}, median {ex.median():+.2f}, max {ex.max():+.2f} m/s; "
          f"above +{STUDY_MAX_EXCESS_MS:g}: {int((ex1 > STUDY_MAX_EXCESS_MS).sum())} at the first level, "
          f"{int((ex > STUDY_MAX_EXCESS_MS).sum())} after the refinement (study: -20 to +15)")
    dt = f["dtof_days"]
    print(f"TOF low thrust - impulsive: median {dt.median():+.2f} d, max |.| {dt.abs().max():.2f} d (study: about "
          f"+-10 d CR3BP, +-0.3 d ephemeris)")
    bb = f["bangbang_share"]
    print(f"bang-bang share: median {bb.median():.3f}, min {bb.min():.3f}; rows >= 0.95: "
          f"{int((bb >= 0.95).sum())} of {len(f)}")
    band = pd.cut(f["impulsive_dv_total_ms"], BANDS, right=False)
    tab = f.groupby(band, observed=False).agg(rows=("excess_ms", "size"), excess_median=("excess_ms", "median"),
                                              excess_max=("excess_ms", "max"), move_max=("move_ms", lambda s: s.abs().max()))
    print("\nper impulsive-dV band (m/s):")
    print(tab.to_string(float_format=lambda x: f"{x:.2f}"))
    if a.run is not None:
        both = f[np.isfinite(f["run_dv"])]
        gap = both["run_dv"] - both["dv_total_ms"]
        print(f"\nthe run beside it: {len(both)} of {len(f)} rows feasible in the run; run - reference median "
              f"{gap.median():+.3f}, max {gap.max():+.3f} m/s; run cheaper on {int((gap < -0.01).sum())}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
