"""Direct-ranging reach at the study's one stated point, with both forms of Eq. 6 (study 03 section 5.3.1).

Study 03 states one reach of the asteroid LIDAR in words (section 5.3.1, the
paragraph after Fig. 22): "for low ranges in the up 20 km region, low pulse
energies of 125 uJ are sufficient, even for a 98 % pulse detection
probability". This script measures, with the pipeline's SPAD model
(``neoflyby.mass.lidar``, the main configuration's settings and target), the
detection probability at 125 uJ from 10 to 150 km for both readings of the
collection fraction of Eq. 6:

- ``hemisphere``: F_col = A_col / (2 pi R^2), the fraction of a hemisphere of
  radius R that the collector covers - what the study's text says the target
  does ("reflect isotropically across a hemisphere with radius equal to the
  range") and what the pipeline uses;
- ``as_printed``: F_col = A_col / (2 pi R) with R in metres, Eq. 6 as printed
  (not dimensionless; capped at 1).

Protocol as in section 5.3.1: ``--pulses`` gates per (energy, range) (study:
200), a detection threshold of mean + 3 sigma of the largest fitted spike
over ``--dark`` dark gates (E_pulse = 0; study: 1000) at the same range (the
solar background depends on the range), P_det = share of gates whose fitted
amplitude exceeds it. It then scans the pulse energy at the stated range for
the hemisphere form, to say what energy the stated reach needs in the
pipeline's model. The row of the reproduction table is the largest range at
which P_det >= 0.98 at 125 uJ (``mass.ranging`` in the run; this script is
the same model at the study's sample sizes, so it is a consistency check of
the model's reading, not an independent model).

    python -m neoflyby.diagnostics.ranging_reach [--config config/config.yaml] [--pulses 200] [--dark 1000]

Units: uJ for pulse energies, km for ranges; P_det dimensionless.
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from ..mass import lidar as L
from ..mass.stage import max_range as rule

STATED_ENERGY_UJ = 125.0
STATED_RANGE_KM = 20.0
STATED_P_DET = 0.98
RANGES_KM = (10.0, 15.0, 20.0, 30.0, 40.0, 60.0, 80.0, 100.0, 125.0, 150.0)
ENERGIES_UJ = (125.0, 250.0, 500.0, 1000.0, 1500.0)


def threshold(lid, range_km: float, diameter_m: float, k_sigma: float, n_dark: int, seed: int) -> float:
    """Detection threshold at ``range_km``: mean + k sigma of the largest fitted amplitude of dark gates
    (``mass.lidar.dark_threshold``)."""
    return L.dark_threshold(lid, n_dark, k_sigma, np.random.default_rng(seed), range_km, diameter_m)[0]


def p_detect(lid, energy_uj: float, range_km: float, diameter_m: float, thr: float, n: int, seed: int) -> float:
    """Share of ``n`` simulated gates at ``energy_uj`` uJ and ``range_km`` km whose fitted amplitude exceeds ``thr``."""
    rng = np.random.default_rng(seed)
    amps = np.array([L.simulate_ranging(lid, energy_uj * 1e-6, range_km, diameter_m, rng)[0] for _ in range(n)])
    return float(np.mean(amps > thr))


def max_range(ranges, p, level: float) -> float:
    """The mass stage's reach rule (:func:`neoflyby.mass.stage.max_range`)."""
    return rule(ranges, p, level)


def reach_table(lid, diameter_m: float, k_sigma: float, n_pulses: int, n_dark: int, seed: int,
                ranges=RANGES_KM, energy_uj: float = STATED_ENERGY_UJ) -> pd.DataFrame:
    """P_det at ``energy_uj`` for both forms of Eq. 6 over ``ranges`` (km): columns range_km, threshold,
    p_det_hemisphere, p_det_as_printed."""
    rows = []
    for i, R in enumerate(ranges):
        thr = threshold(lid, R, diameter_m, k_sigma, n_dark, seed + 1 + i)
        row = {"range_km": R, "threshold": thr}
        for form in ("hemisphere", "as_printed"):
            row[f"p_det_{form}"] = p_detect(dataclasses.replace(lid, f_col_form=form), energy_uj, R, diameter_m,
                                            thr, n_pulses, seed + 101 + i)
        rows.append(row)
    return pd.DataFrame(rows)


def main(argv=None) -> int:
    from threadpoolctl import threadpool_limits

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--config", type=Path, default=Path("config/config.yaml"), help="main configuration (mass.*)")
    ap.add_argument("--pulses", type=int, default=200, help="gates per (energy, range); study: 200")
    ap.add_argument("--dark", type=int, default=1000, help="dark gates per range for the threshold; study: 1000")
    a = ap.parse_args(argv)
    cfg = yaml.safe_load(a.config.read_text())["mass"]
    lid = L.Lidar(**cfg["lidar"])
    rg = cfg["ranging"]
    D, k, seed = float(rg["diameter_m"]), float(rg["threshold_sigma"]), int(cfg["seed"])
    with threadpool_limits(1):
        t = reach_table(lid, D, k, a.pulses, a.dark, seed)
        print(f"Direct ranging of a {D:g} m target at {STATED_ENERGY_UJ:g} uJ ({a.pulses} gates, threshold mean + "
              f"{k:g} sigma of {a.dark} dark gates per range)")
        print(f"  {'range km':>9} {'threshold':>9} {'P_det A/(2 pi R^2)':>19} {'P_det A/(2 pi R), as printed':>29}")
        for r in t.itertuples():
            print(f"  {r.range_km:9g} {r.threshold:9.3f} {r.p_det_hemisphere:19.3f} {r.p_det_as_printed:29.3f}")
        for form in ("hemisphere", "as_printed"):
            print(f"  largest range with P_det >= {STATED_P_DET}: {form} {max_range(t.range_km, t[f'p_det_{form}'], STATED_P_DET):g} km"
                  f" (study: up to {STATED_RANGE_KM:g} km)")
        thr = float(t.loc[t.range_km == STATED_RANGE_KM, "threshold"].iat[0])
        print(f"\nP_det at {STATED_RANGE_KM:g} km against pulse energy, A_col/(2 pi R^2):")
        for j, e in enumerate(ENERGIES_UJ):
            print(f"  {e:6g} uJ: {p_detect(lid, e, STATED_RANGE_KM, D, thr, a.pulses, seed + 201 + j):.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
