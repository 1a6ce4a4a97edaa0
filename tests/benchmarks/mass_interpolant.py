"""Diagnostic: how exact is the mass fits' model-range interpolant in GM (``dual_flyby.ModelRanges``)?

For each flyby of a finished run's reference tour, at flyby distances ``--distances`` (km), builds the
interpolant with each node count of ``--nodes`` and prints the largest |interpolated - propagated range|
(mm) over the sample times at 15 test masses from 1e4 to 1e16 kg (the default fit grid's span), next to
the propagation's own noise floor (the same flyby propagated at GM = 0 twice differs by nothing, so the
floor shown is the largest deviation at the three smallest masses, where the polynomial's own error is
below 1e-20 mm). Also prints the same table for interpolating the range itself instead of the separation
vector (``--range-too``): why the vector is interpolated.

    python tests/benchmarks/mass_interpolant.py --results results [--nodes 3 4 5 6] [--distances 1 9]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--results", type=Path, default=Path("results"))
    ap.add_argument("--nodes", type=int, nargs="+", default=[3, 4, 5, 6])
    ap.add_argument("--distances", type=float, nargs="+", default=[1.0, 9.0])
    ap.add_argument("--mass-kg", type=float, default=1e12, help="true mass the initial state is made with")
    ap.add_argument("--range-too", action="store_true")
    a = ap.parse_args()

    from bench_mass import reference_geometry
    from neoflyby.mass import dual_flyby as dfm

    geo = reference_geometry(a.results)
    win = dfm.Window(86400.0, 5 * 86400.0, 60.0)
    t = win.grid()
    zmax = 1e16
    zs = np.logspace(4, 16, 15)
    print(f"largest |interpolant - propagation| (mm) over {t.size} samples, 15 test masses 1e4..1e16 kg")
    worst = {}
    for km in range(len(geo)):
        g = geo.iloc[km]
        for b in a.distances:
            y0 = dfm.propagate(dfm.state_at_flyby(g.r_km, g.v_ast_kms, g.v_sc_kms, b), 0.0, -win.before_s,
                               dfm.G_KM3_KG_S2 * a.mass_kg)
            direct = [dfm.ranges_km(y0, -win.before_s, t, dfm.G_KM3_KG_S2 * z) for z in zs]
            for n in a.nodes:
                m = dfm.ModelRanges(y0, -win.before_s, t, zmax, n)
                dev = np.array([np.max(np.abs(m(z) - d)) for z, d in zip(zs, direct)]) * 1e6
                worst[n] = max(worst.get(n, 0.0), dev.max())
                line = f"{g.designation:>20s} {b:5.1f} km  nodes {n}: max {dev.max():.1e} mm, floor {dev[:3].max():.1e}"
                if a.range_too:
                    x = -np.cos(np.pi * np.arange(n) / (n - 1))
                    r0 = dfm.ranges_km(y0, -win.before_s, t, 0.0)
                    D = np.array([dfm.ranges_km(y0, -win.before_s, t, dfm.G_KM3_KG_S2 * zmax * 0.5 * (xi + 1)) - r0
                                  for xi in x])
                    C = np.polynomial.chebyshev.chebfit(x, D, n - 1)
                    rd = max(np.max(np.abs(r0 + np.polynomial.chebyshev.chebval(2 * z / zmax - 1, C) - d))
                             for z, d in zip(zs, direct)) * 1e6
                    line += f"; range interpolated instead: {rd:.1e} mm"
                print(line, flush=True)
    print("worst over all flybys: " + ", ".join(f"{n} nodes {w:.1e} mm" for n, w in worst.items()))


if __name__ == "__main__":
    main()
