"""Feasible designs of two runs side by side, per design stage (a consistency check, not a quality verdict).

For the impulsive CR3BP and ephemeris-model tables and the low-thrust tables of two results directories:
feasible rows and (asteroid, L-point) pairs of each, the pairs and rows only one of them has, and on the
rows feasible in both the dV difference B - A (median, p5, p95, min, max, m/s), the count of rows more than
0.5 m/s cheaper or dearer in B, and the TOF difference (median and largest |B - A|, days). Both runs use
the pipeline's own search, so this says how a change moved the rows, not which run is right: the design
stages are judged against the frozen reference by ``tests/benchmarks/design_quality.py``.

    python tests/benchmarks/design_compare.py RUN_A RUN_B

RUN_A and RUN_B are run directories (holding ``results/``) or results directories.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pandas as pd

KEY = ["designation", "ca_tdb_jd", "lpoint", "departure_index"]
TABLES = ("impulsive/cr3bp", "impulsive/ephemeris", "refine/low_thrust_cr3bp", "refine/low_thrust_ephemeris")


def _results(p: Path) -> Path:
    return p / "results" if (p / "results").is_dir() else p


def compare(a: pd.DataFrame, b: pd.DataFrame) -> dict:
    """The figures of the module docstring for two tables of one stage."""
    fa, fb = a[a["feasible"].astype(bool)], b[b["feasible"].astype(bool)]
    pa, pb = set(map(tuple, fa[["designation", "lpoint"]].to_numpy())), set(map(tuple, fb[["designation", "lpoint"]].to_numpy()))
    m = fa[KEY + ["dv_total_ms", "tof_days"]].merge(fb[KEY + ["dv_total_ms", "tof_days"]], on=KEY, suffixes=("_a", "_b"))
    d = (m["dv_total_ms_b"] - m["dv_total_ms_a"]).to_numpy()
    t = (m["tof_days_b"] - m["tof_days_a"]).to_numpy()
    q = (lambda x, k: float(np.percentile(x, k))) if len(d) else (lambda x, k: np.nan)
    return {"rows_a": len(fa), "rows_b": len(fb), "pairs_a": len(pa), "pairs_b": len(pb),
            "pairs_only_a": sorted(pa - pb), "pairs_only_b": sorted(pb - pa),
            "rows_only_a": len(fa) - len(m), "rows_only_b": len(fb) - len(m), "both": len(m),
            "dv_median": q(d, 50), "dv_p5": q(d, 5), "dv_p95": q(d, 95),
            "dv_min": float(d.min()) if len(d) else np.nan, "dv_max": float(d.max()) if len(d) else np.nan,
            "cheaper_b": int((d < -0.5).sum()), "dearer_b": int((d > 0.5).sum()),
            "tof_median": q(t, 50), "tof_max_abs": float(np.abs(t).max()) if len(t) else np.nan}


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    ra, rb = (_results(Path(x)) for x in argv)
    for name in TABLES:
        pa, pb = ra / f"{name}.parquet", rb / f"{name}.parquet"
        if not (pa.is_file() and pb.is_file()):
            print(f"{name}: not in both runs ({pa if not pa.is_file() else pb} missing)")
            continue
        c = compare(pd.read_parquet(pa), pd.read_parquet(pb))
        print(f"{name}: feasible rows A {c['rows_a']}, B {c['rows_b']} (both {c['both']}, only A {c['rows_only_a']}, "
              f"only B {c['rows_only_b']}); pairs A {c['pairs_a']}, B {c['pairs_b']}")
        for side in ("a", "b"):
            if c[f"pairs_only_{side}"]:
                print(f"  pairs only in {side.upper()}: " + "; ".join(f"{d} {lp}" for d, lp in c[f"pairs_only_{side}"]))
        print(f"  dV B - A on common rows (m/s): median {c['dv_median']:+.3f}, p5 {c['dv_p5']:+.3f}, "
              f"p95 {c['dv_p95']:+.3f}, min {c['dv_min']:+.3f}, max {c['dv_max']:+.3f}; "
              f"> 0.5 m/s cheaper in B {c['cheaper_b']}, dearer {c['dearer_b']}")
        print(f"  TOF B - A (d): median {c['tof_median']:+.3f}, largest |diff| {c['tof_max_abs']:.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
