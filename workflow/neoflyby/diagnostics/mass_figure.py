"""The mass figure of issue 33: the pipeline's Monte Carlo of both model sides, the Cramér-Rao bound and the
study's stated points, the floor by two criteria, and the sampling-time hypothesis (study 03 section 5.3.2,
Eqs. 14-16).

Three parts.

1. **The run** (``--results RUN``): the mass stage's Monte Carlo (``results/mass/summary.parquet``: RMS relative
   error over its noise runs, decade mass grid, both model sides, the 1-km and the most-likely-distance flybys of
   the run's reference tour) beside the independent bound of :mod:`neoflyby.diagnostics.mass_crb` for each
   flyby's speed, distance and ISR noise (tier ``gm``: the stage's estimator's own unknowns).

2. **A fine mass grid** (factor ``--step`` = 2 by default, from 1e6 kg up to at most 1e11 kg: 6.6e10 with
   the factor 2) in the study's own geometry (node on
   the x axis at 1 au, the relative velocity along y, the pair at +-b; the study's four reference-tour speeds
   9.53, 8.91, 7.89, 3.06 km/s; b = 1 km and the study's most likely distance 9.8 km), fitted with the stage's
   estimator (:func:`neoflyby.mass.dual_flyby.fit_mass`: grid, then finer grids, on Eq. 15) for both model
   sides over ``--runs`` noise realisations. The floor by two criteria, each the lowest grid mass from which on
   every larger grid mass passes:

   - ``rms``: the project's criterion, RMS relative error <= 10 %;
   - ``flat``: the study's ("epsilon maintains an approximately constant value below ..."): Eq. 15's cost curve
     over test masses is flat when its dip at the true mass, d = eps(z_min) - eps(M) (z_min the fit grid's
     lowest test mass, 1e4 kg), is not larger than its own run-to-run scatter: mean(d) <= std(d). With the
     noise-free model d = S + 2 sum(n_i Delta_i) (S = sum Delta_i^2, Delta the mass signal), so the curve is
     flat where the bound is about 50 %; with Eq. 16's fresh model noise the scatter is about 4 sigma^2
     sqrt(N) and the curve stays flat up to a far larger signal.

3. **The sampling-time hypothesis** (study 03: "at each timestep in the state propagation the LIDAR
   measurements were simulated"; propagated with MATLAB's ode45): part 2 is run at three samplings - every
   ``--cadence-s`` (the pipeline), at the steps of an ode45 emulation with MATLAB's default tolerances
   (:func:`neoflyby.diagnostics.mass_crb.ode45_instants`), and at those steps with ode45's default Refine = 4
   output points - and set against the study's stated points (its text, section 5.3.2, as quoted by issue 33;
   not in ``shared/methods``): about 100 % at 1e8 kg for the three fastest flybys, about 10 % for the slowest
   (3.06 km/s), about 20 % at 5.69e8 kg, about 1 % above 1e10 kg.

Part 2 and 3 use the stage's estimator, so they are the stage's model under another sampling, a hypothesis
test; the bound (part 1, and the dotted lines) is the independent check.

    python -m neoflyby.diagnostics.mass_figure --results RUN [--out DIR] [--runs 12] [--step 2] [--sigma-mm 0.82]

Writes ``DIR/mass_figure.png``, ``DIR/mass_floors.csv`` and ``DIR/mass_fine_grid.csv`` (default DIR:
RUN/diagnostics/mass, beside the run's results/ and outside every stage's output; ``--fine-csv`` redraws from
an earlier fine grid).
Units: kg, km, km/s, mm; relative errors as fractions in the CSV, percent in the printout.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd

from . import mass_crb as mc
from .. import artifacts
from ..constants import AU_KM
from ..io import read_meta
from ..mass import dual_flyby as dfm
from ..mass.stage import mass_floor

STUDY_SPEEDS_KMS = mc.STUDY_SPEEDS_KMS
STUDY_MOST_LIKELY_KM = 9.8
# the study's stated points (issue 33's quotation of study 03 section 5.3.2): (mass kg, relative error, which)
STUDY_POINTS = ((1e8, 1.0, "three fastest, ~100 %"), (1e8, 0.1, "3.06 km/s, ~10 %"),
                (5.69e8, 0.2, "~20 %"), (1e10, 0.01, "~1 % above 1e10"))
SAMPLINGS = ("cadence", "ode45", "ode45_refine4")
FLOOR_PLOT = 1e-4     # RMS errors below this (the fit grid's quantisation gives exact hits) are drawn at it


def instants(v_kms: float, b_km: float, sampling: str, cadence_s: float = 60.0) -> np.ndarray:
    """Sample instants (s from T0, in (-1 d, +5 d]) of one flyby for a sampling of part 3."""
    fb = mc.Flyby.study(v_kms, b_km)
    if sampling == "cadence":
        n = int(round((fb.before_s + fb.after_s) / cadence_s))
        return -fb.before_s + cadence_s * np.arange(1, n + 1)
    if sampling not in SAMPLINGS:
        raise ValueError(f"sampling {sampling!r}: expected one of {SAMPLINGS}")
    t = mc.ode45_instants(fb, mc.G_KM * 1e8, refine=4 if sampling == "ode45_refine4" else 1)
    return t[t > -fb.before_s]


def fit_runs(v_kms: float, b_km: float, mass_kg: float, sigma_mm: float, t: np.ndarray, runs: int,
             seed, sides=("noise_free", "eq16")) -> dict:
    """``runs`` noisy measurement sets of one study-geometry flyby sampled at ``t`` (s from T0), each fitted with
    the stage's estimator for every model side. Returns {side: DataFrame(run, est_kg, eps_low, eps_true)} with
    the Eq. 15 cost at the fit grid's lowest test mass and at the true mass (same model side)."""
    grid = dfm.FitGrid(4.0, 16.0, 25, 11, 3)
    r = np.array([AU_KM, 0.0, 0.0])
    va = np.array([0.0, np.sqrt(mc.GM_SUN / AU_KM), 0.0])
    vs = va + np.array([0.0, v_kms, 0.0])
    gm = dfm.G_KM3_KG_S2 * mass_kg
    t0 = -86400.0
    y0 = dfm.propagate(dfm.state_at_flyby(r, va, vs, b_km), 0.0, t0, gm)
    truth = dfm.ranges_km(y0, t0, t, gm)
    model = dfm.ModelRanges(y0, t0, t, 10.0 ** grid.log10_max, grid.n_nodes)
    if not model.deviation_km(mass_kg, truth) <= dfm.INTERPOLANT_TOL_KM:
        model = dfm.ModelRanges(y0, t0, t, 10.0 ** grid.log10_max, 0)
    sig = sigma_mm * 1e-6
    out = {}
    for j, side in enumerate(sides):
        rng = np.random.default_rng([*np.atleast_1d(seed), j])
        ms = sig if side == "eq16" else 0.0
        rows = []
        for k in range(runs):
            meas = truth + rng.normal(0.0, sig, truth.size)
            est = dfm.fit_mass(y0, t0, t, meas, grid, ms, rng, model)
            lo = dfm.cost(y0, t0, t, meas, 10.0 ** grid.log10_min, ms, rng, model)
            at = dfm.cost(y0, t0, t, meas, mass_kg, ms, rng, model)
            rows.append({"run": k, "est_kg": est, "eps_low": lo, "eps_true": at})
        out[side] = pd.DataFrame(rows)
    return out


def floor(masses, passes) -> float:
    """Lowest grid mass from which every larger grid mass passes (nan if the largest fails): the mass stage's
    own rule (:func:`neoflyby.mass.stage.mass_floor`)."""
    return mass_floor(masses, passes)


def fine_grid(masses, speeds, distances, samplings, sigma_mm: float, runs: int, seed: int, log=print) -> pd.DataFrame:
    """Part 2/3: one row per (speed, distance, sampling, model side, mass) with the RMS relative error, the
    dip of the cost curve and its scatter, and the bound (tier gm) at the same instants."""
    rows = []
    for iv, v in enumerate(speeds):
        for ib, b in enumerate(distances):
            for isamp, smp in enumerate(samplings):
                t = instants(v, b, smp)
                sens = mc.sensitivities(mc.Flyby.study(v, b), mc.G_KM * 1e8, t)
                for im, m in enumerate(masses):
                    res = fit_runs(v, b, m, sigma_mm, t, runs, [seed, iv, ib, isamp, im])
                    bound = mc.crb(sens, mc.G_KM * m, sigma_mm * 1e-6)
                    for side, d in res.items():
                        dip = d["eps_low"] - d["eps_true"]
                        rel = (d["est_kg"] - m) / m
                        rows.append({"v_rel_kms": v, "flyby_km": b, "sampling": smp, "n_samples": len(t),
                                     "model_side": side, "true_mass_kg": m, "runs": runs,
                                     "rel_err_rms": float(np.sqrt(np.mean(rel ** 2))),
                                     "rel_err_median_abs": float(np.median(np.abs(rel))),
                                     "dip_mean": float(dip.mean()), "dip_std": float(dip.std(ddof=1)),
                                     "crb_rel": bound})
                log(f"  {v:5.2f} km/s, {b:g} km, {smp:>13s} ({len(t)} samples): done")
    return pd.DataFrame(rows)


def floors(fine: pd.DataFrame) -> pd.DataFrame:
    """Both floors per (speed, distance, sampling, model side)."""
    out = []
    for key, g in fine.groupby(["v_rel_kms", "flyby_km", "sampling", "model_side"]):
        out.append(dict(zip(["v_rel_kms", "flyby_km", "sampling", "model_side"], key),
                        n_samples=int(g["n_samples"].iat[0]),
                        floor_rms_kg=floor(g["true_mass_kg"], g["rel_err_rms"] <= 0.1),
                        floor_flat_kg=floor(g["true_mass_kg"], g["dip_mean"] > g["dip_std"]),
                        floor_crb10_kg=floor(g["true_mass_kg"], g["crb_rel"] <= 0.1),
                        err_at_1e8=float(np.interp(8.0, np.log10(g["true_mass_kg"]), g["rel_err_rms"]))))
    return pd.DataFrame(out)


def run_rows(results: Path) -> pd.DataFrame:
    """Part 1: the run's mass Monte Carlo with the bound per row (:func:`mass_crb.against_pipeline`)."""
    f = results / Path(artifacts.path("mass_summary")).relative_to("results")
    fl = (read_meta(f).get("config") or {}).get("flyby", {})
    est = pd.read_parquet(results / Path(artifacts.path("mass_estimates")).relative_to("results"))
    d = mc.against_pipeline(pd.read_parquet(f), est, fl.get("before_days", 1.0), fl.get("after_days", 5.0),
                            fl.get("cadence_s", 60.0))
    return d


def figure(run: pd.DataFrame | None, fine: pd.DataFrame, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(17, 5.6), sharey=True)
    style = {"noise_free": "-", "eq16": "--"}
    if run is not None:
        for ax, case, title in ((axes[0], "nominal", "run: 1 km flybys"),
                                (axes[1], "most_likely", "run: most likely distance")):
            sub = run[run["case"] == case]
            for i, (des, g) in enumerate(sub.groupby("designation")):
                c = f"C{i}"
                for side, h in g.groupby("model_side"):
                    h = h.sort_values("true_mass_kg")
                    ax.plot(h["true_mass_kg"], h["rel_err_rms"].clip(lower=FLOOR_PLOT), style[side], color=c, marker="o", ms=3,
                            label=f"{des} {h['v_rel_kms'].iat[0]:.2f} km/s, {h['flyby_km'].iat[0]:.1f} km, {side}")
                h = g[g["model_side"] == g["model_side"].iat[0]].sort_values("true_mass_kg")
                ax.plot(h["true_mass_kg"], h["crb_rel"], ":", color=c, lw=1.5)
            ax.set_title(title + " (dotted: Cramér-Rao bound)")
    else:
        for ax in axes[:2]:
            ax.set_title("no run given (--results)")
    ax = axes[2]
    sub = fine[(fine["flyby_km"] == fine["flyby_km"].min())]
    for i, (v, g) in enumerate(sub.groupby("v_rel_kms")):
        for smp, lw in (("cadence", 0.8), ("ode45", 2.0)):
            for side, h in g[g["sampling"] == smp].groupby("model_side"):
                h = h.sort_values("true_mass_kg")
                ax.plot(h["true_mass_kg"], h["rel_err_rms"].clip(lower=FLOOR_PLOT), style[side], color=f"C{i}", lw=lw,
                        label=f"{v:.2f} km/s, {smp}, {side}")
    ax.set_title(f"study geometry, {sub['flyby_km'].min():g} km: 60-s cadence (thin) vs ode45 steps (thick)")
    for ax in (axes[0], axes[2]):        # the study's points are of its 1-km flybys
        for m, e, lab in STUDY_POINTS:
            ax.plot([m], [e], "k*", ms=12)
            ax.annotate(lab, (m, e), textcoords="offset points", xytext=(6, 4), fontsize=7)
    for ax in axes:
        ax.axhline(0.1, color="grey", lw=0.6)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("true mass (kg)")
        ax.set_ylim(1e-4, 30)
        ax.legend(fontsize=5.5, loc="lower left")
        ax.grid(alpha=0.3, which="both", lw=0.3)
    axes[0].set_ylabel("RMS relative mass error (black stars: study 03's stated points)")
    fig.tight_layout()
    tmp = path.with_suffix(".tmp.png")
    fig.savefig(tmp, dpi=130)
    plt.close(fig)
    tmp.replace(path)


def main(argv=None) -> int:
    from threadpoolctl import threadpool_limits

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--results", type=Path, default=None, help="a finished run (its directory or its results/)")
    ap.add_argument("--out", type=Path, default=None, help="output directory (default RUN/diagnostics/mass)")
    ap.add_argument("--runs", type=int, default=12, help="noise realisations per (flyby, mass, side)")
    ap.add_argument("--step", type=float, default=2.0, help="mass grid factor (1e6 .. 1e11 kg)")
    ap.add_argument("--sigma-mm", type=float, default=0.82, help="ISR noise, 1 sigma (mm)")
    ap.add_argument("--speeds", type=float, nargs="+", default=list(STUDY_SPEEDS_KMS), help="km/s")
    ap.add_argument("--distances", type=float, nargs="+", default=[1.0, STUDY_MOST_LIKELY_KM], help="km")
    ap.add_argument("--samplings", nargs="+", default=list(SAMPLINGS), choices=SAMPLINGS)
    ap.add_argument("--seed", type=int, default=20201023)
    ap.add_argument("--fine-csv", type=Path, default=None,
                    help="reuse the fine grid of an earlier call (its mass_fine_grid.csv) instead of computing it")
    a = ap.parse_args(argv)
    if a.runs < 3 or a.step <= 1.0:
        ap.error("--runs must be >= 3 and --step > 1")
    results = None
    if a.results is not None:
        results = a.results if a.results.name == "results" else a.results / "results"
        if not results.is_dir():
            ap.error(f"--results {a.results}: no results/ directory there")
    out = a.out or (results.parent / "diagnostics" / "mass" if results else Path("diagnostics") / "mass")
    out.mkdir(parents=True, exist_ok=True)
    masses = 1e6 * a.step ** np.arange(0, int(np.floor(np.log(1e5) / np.log(a.step) + 1e-9)) + 1)
    with threadpool_limits(1):
        run = run_rows(results) if results else None
        print(f"fine grid: {len(masses)} masses {masses[0]:.0e}..{masses[-1]:.2g} kg, {a.runs} runs, "
              f"sigma {a.sigma_mm} mm")
        if a.fine_csv is not None:
            fine = pd.read_csv(a.fine_csv)
            a.distances, a.samplings = sorted(fine["flyby_km"].unique()), list(fine["sampling"].unique())
        else:
            fine = fine_grid(masses, a.speeds, a.distances, a.samplings, a.sigma_mm, a.runs, a.seed)
    fl = floors(fine)
    if a.fine_csv is None or a.fine_csv.resolve() != (out / "mass_fine_grid.csv").resolve():
        fine.to_csv(out / "mass_fine_grid.csv", index=False)
    fl.to_csv(out / "mass_floors.csv", index=False)
    figure(run, fine, out / "mass_figure.png")
    if run is not None:
        print("\nthe run's Monte Carlo against the bound (ratio = RMS / CRB):")
        with pd.option_context("display.width", 160, "display.max_rows", 200):
            print(run.to_string(index=False, float_format=lambda x: f"{x:.3g}"))
    print("\nfloors (kg) on the fine grid; rms: RMS <= 10 %; flat: cost dip > its scatter; crb10: bound <= 10 %")
    with pd.option_context("display.width", 160, "display.max_rows", 200):
        print(fl.to_string(index=False, float_format=lambda x: f"{x:.3g}"))
    print("\nat the study's points (RMS relative error, percent):")
    for smp in a.samplings:
        for side in ("noise_free", "eq16"):
            g = fine[(fine["sampling"] == smp) & (fine["model_side"] == side) & (fine["flyby_km"] == min(a.distances))]
            parts = []
            for v, h in g.groupby("v_rel_kms"):
                lm = np.log10(h["true_mass_kg"])
                parts.append(f"{v:.2f}: " + "/".join(f"{100 * np.interp(np.log10(m), lm, h['rel_err_rms']):.1f}"
                                                    for m in (1e8, 5.69e8, 1e10)))
            print(f"  {smp:>13s} {side:>10s} (1e8 / 5.69e8 / 1e10 kg)  " + "   ".join(parts))
    print(f"\nwrote {out / 'mass_figure.png'}, {out / 'mass_floors.csv'}, {out / 'mass_fine_grid.csv'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
