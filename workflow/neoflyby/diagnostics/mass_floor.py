"""Which assumption sets the dual-flyby mass floor (study 03 section 5.3.2, Eqs. 14-16).

Study 03 finds masses above about 3e8 kg measurable at a 1 km flyby at
8.93 km/s. This script flies the study's own geometry (node on the x axis,
both spacecraft 1 km from the asteroid, the relative speed along y) for a
set of true masses and fits the mass with the stage's code
(``neoflyby.mass.dual_flyby.estimate``) for every combination of

- model side: ``eq16`` (Eq. 16, fresh ISR noise on the model) or ``noise_free``;
- ISR noise: the pipeline's LIDAR model value and the study's 1.13 mm;

and prints the RMS relative error over ``--runs`` noise realisations, and
the lowest mass with RMS error <= 10 % (the measurable criterion).

    python -m neoflyby.diagnostics.mass_floor [--sigma-mm 0.816 1.13] [--runs 8] [--v-kms 8.93]

Units: kg, mm, km/s; heliocentric ecliptic frame, node at 1 au.
"""

from __future__ import annotations

import argparse

import numpy as np

from ..constants import AU_KM
from ..mass import dual_flyby as dfm


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sigma-mm", type=float, nargs="+", default=[0.816, 1.13])
    ap.add_argument("--masses", type=float, nargs="+", default=[3e7, 1e8, 3e8, 1e9, 3e9])
    ap.add_argument("--runs", type=int, default=8)
    ap.add_argument("--v-kms", type=float, default=8.93, help="flyby (relative) speed")
    ap.add_argument("--cadence-s", type=float, default=60.0)
    ap.add_argument("--seed", type=int, default=20201023)
    a = ap.parse_args(argv)
    r = np.array([AU_KM, 0.0, 0.0])
    va = np.array([0.0, 29.78, 0.0])
    vs = va + np.array([0.0, a.v_kms, 0.0])
    win = dfm.Window(86400.0, 5 * 86400.0, a.cadence_s)
    grid = dfm.FitGrid(4.0, 16.0, 25, 11, 3)
    print(f"1 km flyby at {a.v_kms} km/s, ranges every {a.cadence_s:g} s from -1 d to +5 d, {a.runs} noise runs")
    print(f"{'sigma mm':>8} {'model side':>10} " + " ".join(f"{m:>8.0e}" for m in a.masses) + "  floor (<= 10 %)")
    for sigma in a.sigma_mm:
        for side in ("noise_free", "eq16"):
            errs = []
            for k, m in enumerate(a.masses):
                rng = np.random.default_rng([a.seed, k, int(sigma * 1000), side == "eq16"])
                est, _ = dfm.estimate(dfm.Flyby(r, va, vs, 1.0, m), sigma, win, grid, rng, a.runs, side)
                errs.append(float(np.sqrt(np.mean(((est - m) / m) ** 2))))
            ok = [m for m, e in zip(a.masses, errs) if e <= 0.1]
            print(f"{sigma:8.3f} {side:>10} " + " ".join(f"{100 * e:7.1f}%" for e in errs)
                  + (f"  {min(ok):.0e} kg" if ok else "  none"))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
