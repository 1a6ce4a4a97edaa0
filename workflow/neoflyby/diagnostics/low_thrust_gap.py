"""Which impulsive flybys get no low-thrust design, and which cost more than 15 m/s above impulsive.

Study 01 section 6.4 finds optimal low-thrust dV within about +-15 m/s of the
impulsive dV (ephemeris model) and does not say how many rows it solved.
For each model this script reads ``results/refine/low_thrust_<model>.parquet``
and relates every row to the thrust-limited reach of the BET-100 class
thruster: full thrust for the whole flight gives at most
dV_reach = T / m0 x TOF (m/s; T from spacecraft.cubesat.low_thrust.thrust_un,
m0 spacecraft.cubesat.mass_kg, TOF the impulsive row's time of flight). It
prints, by bins of the impulsive dV and of dV_imp / dV_reach, how many rows
have a validated low-thrust design and how many of those are more than
15 m/s above the impulsive dV, and lists the rows without one.

    python -m neoflyby.diagnostics.low_thrust_gap --results results [--config config/config.yaml]

Units: m/s, days; the low-thrust tables' own columns.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import yaml

from ..artifacts import locate
from . import missing, parser
from ..io import read_parquet


def table(lt: pd.DataFrame, thrust_n: float, mass_kg: float) -> pd.DataFrame:
    """Per row: impulsive dV and TOF, the thrust-limited reach (m/s), solved flag and low-thrust excess (m/s)."""
    reach = thrust_n / mass_kg * lt["tof_impulsive_days"].to_numpy(float) * 86400.0
    solved = lt["reason"].fillna("").eq("") & lt["feasible"].fillna(False).astype(bool)
    return pd.DataFrame({"designation": lt["designation"], "lpoint": lt["lpoint"],
                         "departure_index": lt["departure_index"], "dv_imp": lt["dv_impulsive_ms"].astype(float),
                         "tof": lt["tof_impulsive_days"].astype(float), "reach": reach,
                         "ratio": lt["dv_impulsive_ms"].to_numpy(float) / reach, "solved": solved.to_numpy(),
                         "excess": (lt["dv_total_ms"] - lt["dv_impulsive_ms"]).astype(float).where(solved),
                         "reason": lt["reason"].fillna("")})


def _bins(t: pd.DataFrame, col: str, edges) -> None:
    cut = pd.cut(t[col], edges, right=False)
    for b, g in t.groupby(cut, observed=True):
        s = g[g.solved]
        print(f"    {col} {str(b):14s}: {len(g):3d} rows, {len(s):3d} solved ({100 * len(s) / len(g):5.1f} %), "
              f"{int((s.excess > 15).sum()):2d} of them > +15 m/s, median excess "
              f"{s.excess.median() if len(s) else float('nan'):6.2f} m/s")


def main(argv=None) -> int:
    ap = parser(__doc__)
    a = ap.parse_args(argv)
    sc = yaml.safe_load(a.config.read_text())["spacecraft"]["cubesat"]
    thrust_n = sc["low_thrust"]["thrust_un"] * 1e-6
    for model in ("cr3bp", "ephemeris"):
        f = locate(a.results, "low_thrust_{model}", model=model)
        if missing("low_thrust_gap", [f], "refine"):
            return 2
        t = table(read_parquet(f), thrust_n, sc["mass_kg"])
        s = t[t.solved]
        print(f"{model}: {len(t)} impulsive rows, {len(s)} with a validated low-thrust design; excess over impulsive "
              f"median {s.excess.median():.2f} m/s, {100 * (s.excess.abs() <= 15).mean():.1f} % within +-15 m/s, "
              f"{int((s.excess > 15).sum())} above +15")
        _bins(t, "dv_imp", [0, 20, 40, 50, 60, 70, 81])
        _bins(t, "ratio", [0, 0.25, 0.5, 0.75, 1.0, 1.5, np.inf])
        un = t[~t.solved]
        if len(un):
            print(f"    without a design: impulsive dV {un.dv_imp.min():.1f}-{un.dv_imp.max():.1f} m/s (solved rows: "
                  f"{s.dv_imp.min():.1f}-{s.dv_imp.max():.1f}), dV_imp / reach {un.ratio.min():.2f}-{un.ratio.max():.2f}"
                  f"; reasons {un.reason.value_counts().to_dict()}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
