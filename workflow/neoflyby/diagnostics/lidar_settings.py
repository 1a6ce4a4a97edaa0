"""Which SPAD-model setting moves the ISR noise and the direct-ranging reach (study 03 sections 5.1-5.3).

Study 03 quotes 1.13 mm for the two-way ISR single-measurement noise; the
pipeline's LIDAR model (``neoflyby.mass.lidar``, main configuration) gives
about 0.82 mm at the pair's 2-km separation. This script varies one setting
at a time around the configured model and prints the noise (standard
deviation of the range error over ``--pulses`` simulated gates, mm) next to
two closed-form floors:

- timing jitter alone: c sigma_t / 2 (5 ps -> 0.75 mm);
- jitter plus the uniform quantisation of the 10-ps bin: c/2 sqrt(sigma_t^2
  + bin^2/12).

It also runs the hypothesis that the study's clock jitter acts on both
satellites (sqrt(2) x 5 ps). Then the direct-ranging detection probability
of the study's 71-m class target against range, for Eq. 6's collection
fraction as the dimensionally consistent A_col/(2 pi R^2) and as printed,
A_col/(2 pi R) with R in metres.

    python -m neoflyby.diagnostics.lidar_settings [--config config/config.yaml] [--pulses 300]

Units: mm for ISR noise, km for ranges, uJ for pulse energies.
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

import numpy as np
import yaml

from ..mass import lidar as L

C_MS = 299792458.0


def isr_sigma_mm(lid, energy_uj: float, range_km: float, n: int, seed: int) -> tuple[float, float]:
    rng = np.random.default_rng(seed)
    err = np.array([L.simulate_isr(lid, energy_uj * 1e-6, range_km, rng)[1] for _ in range(n)]) * 1e3
    return float(err.std(ddof=1)), float(err.mean())


def p_detect(lid, energy_uj: float, range_km: float, diameter_m: float, thr: float, n: int, seed: int) -> float:
    rng = np.random.default_rng(seed)
    amps = np.array([L.simulate_ranging(lid, energy_uj * 1e-6, range_km, diameter_m, rng)[0] for _ in range(n)])
    return float(np.mean(amps > thr))


def main(argv=None) -> int:
    from threadpoolctl import threadpool_limits

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--config", type=Path, default=Path("config/config.yaml"))
    ap.add_argument("--pulses", type=int, default=300, help="simulated gates per setting")
    ap.add_argument("--range-km", type=float, default=2.0, help="ISR separation (the pair's 2 x 1 km)")
    a = ap.parse_args(argv)
    cfg = yaml.safe_load(a.config.read_text())["mass"]
    base = L.Lidar(**cfg["lidar"])
    E = float(cfg["isr"]["energy_uj"])
    seed = int(cfg["seed"])
    with threadpool_limits(1):
        print(f"ISR noise at {a.range_km} km, {E} uJ, {a.pulses} gates per setting (mm; bias in brackets)")
        s, b = isr_sigma_mm(base, E, a.range_km, a.pulses, seed)
        print(f"  configured model ({base.jitter_ps} ps jitter, {base.bin_ps} ps bins, {base.pulse_ps} ps pulse):"
              f" {s:.3f} ({b:+.2f})")
        for name, values in (("jitter_ps", [0.0, 2.5, 5.0 * np.sqrt(2), 10.0]), ("bin_ps", [5.0, 20.0]),
                             ("pulse_ps", [50.0, 200.0])):
            for v in values:
                lid = dataclasses.replace(base, **{name: v})
                s, b = isr_sigma_mm(lid, E, a.range_km, a.pulses, seed)
                floor_j = C_MS * lid.jitter_ps * 1e-12 / 2 * 1e3
                floor_q = C_MS / 2 * np.sqrt((lid.jitter_ps * 1e-12) ** 2 + (lid.bin_ps * 1e-12) ** 2 / 12) * 1e3
                print(f"  {name} = {v:g}: {s:.3f} ({b:+.2f})   floors: jitter {floor_j:.3f}, jitter+bin {floor_q:.3f}")
        for e in (0.1, 10.0):
            s, b = isr_sigma_mm(base, e, a.range_km, a.pulses, seed)
            print(f"  energy_uj = {e:g}: {s:.3f} ({b:+.2f})")
        rg = cfg["ranging"]
        D = float(rg["diameter_m"])
        n = max(50, a.pulses // 3)
        print(f"\nDirect ranging of a {D:g} m target, P_det over {n} gates (threshold: mean + "
              f"{rg['threshold_sigma']} sigma of {n} dark gates)")
        for form in ("hemisphere", "as_printed"):
            lid = dataclasses.replace(base, f_col_form=form)
            line = []
            for R in (10.0, 40.0, 150.0):
                rng = np.random.default_rng(seed + 1)
                dark = np.array([L.simulate_ranging(lid, 0.0, R, D, rng)[0] for _ in range(n)])
                thr = float(dark.mean() + rg["threshold_sigma"] * dark.std(ddof=1))
                line.append(f"{R:g} km: {p_detect(lid, 1500.0, R, D, thr, n, seed + 2):.2f}")
            print(f"  F_col {form:10s} at 1.5 mJ: " + ", ".join(line))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
