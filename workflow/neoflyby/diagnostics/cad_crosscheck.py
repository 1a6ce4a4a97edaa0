"""The run's own close approaches against the CNEOS close-approach table (``cad.api``) for the same objects.

CNEOS rows are kept when their object is in the run's catalogue (``ingest/catalog.parquet``), their time
inside the run's window and their distance below the run's ``close_approaches.dist_max_au``; each is paired
with the run's approach of the same object nearest in time within ``--window-days``
(:func:`neoflyby.ingest.cad.cross_check`). Printed: CNEOS rows, found, missed (with examples), the run's
approaches in the same span without a CNEOS partner, and the time / distance differences. The table is a
recorded answer (``--cad FILE``) or the live API through the verified cache (``--live``, network).

    python -m neoflyby.diagnostics.cad_crosscheck --results results \\
        --cad ../shared/data/fixtures/cad_api/cad_2020_dist_lt1au.json
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from ..artifacts import locate
from ..ingest import cad
from ..io import read_parquet


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--results", type=Path, default=Path("results"))
    ap.add_argument("--config", type=Path, default=Path("config/config.yaml"))
    src = ap.add_mutually_exclusive_group(required=True)
    src.add_argument("--cad", type=Path, help="a recorded cad.api answer (JSON)")
    src.add_argument("--live", action="store_true", help="ask cad.api (cached in ingest.cache_dir)")
    ap.add_argument("--window-days", type=float, default=1.0)
    a = ap.parse_args(argv)

    cfg = yaml.safe_load(a.config.read_text())
    dmax = float(cfg["close_approaches"]["dist_max_au"])
    own = read_parquet(locate(a.results, "close_approaches"))
    catalog = read_parquet(locate(a.results, "catalog"), columns=["designation", "U", "arc_days"])
    if a.live:
        ref, _ = cad.CneosClient(cfg["ingest"]["cache_dir"], cfg["ingest"].get("timeout_s", 60)).close_approaches(
            cfg["window"]["start_utc"], cfg["window"]["end_utc"], dmax)
    else:
        ref = cad.parse(a.cad.read_text())
    keys = set(catalog["designation"].map(cad.match_key))
    lo, hi = float(ref["ca_tdb_jd"].min()), float(ref["ca_tdb_jd"].max())
    w_lo, w_hi = float(own["ca_tdb_jd"].min()), float(own["ca_tdb_jd"].max())
    lo, hi = max(lo, w_lo), min(hi, w_hi)
    sel = ref[ref["match_key"].isin(keys) & (ref["ca_dist_au"] <= dmax) & ref["ca_tdb_jd"].between(lo, hi)]
    own_span = own[own["ca_tdb_jd"].between(lo - a.window_days, hi + a.window_days)]
    t, n = cad.cross_check(own_span, sel, a.window_days)
    print(f"CNEOS rows {len(ref):,}; of objects in the run's catalogue, below {dmax} au, TDB JD {lo:.1f}..{hi:.1f}: "
          f"{n['cad_rows']:,}")
    print(f"found {n['found']:,}, missed {n['missed']:,}; run approaches in the span without a CNEOS partner "
          f"{n['own_without_cad']:,} (of {len(own_span):,})")
    # by the 2019 orbit's quality: the MPC uncertainty parameter U (0 best .. 9) of the run's catalogue
    u = dict(zip(catalog["designation"].map(cad.match_key), pd.to_numeric(catalog["U"], errors="coerce")))
    f = t[t["found"]]
    if len(f):
        ad = np.abs(f["ddist_km"].to_numpy())
        at = np.abs(f["dt_min"].to_numpy())
        print(f"|distance difference| km: median {np.median(ad):.1f}, p95 {np.percentile(ad, 95):.1f}, max {ad.max():.1f}")
        rel = ad / f["cad_dist_km"].to_numpy()
        print(f"relative: median {np.median(rel):.2e}, max {rel.max():.2e}; |time difference| min: median "
              f"{np.median(at):.2f}, max {at.max():.2f}")
        worst = f.assign(a=ad).sort_values("a").tail(3)
        for r in worst.itertuples():
            print(f"  largest: {r.match_key} (U {u.get(r.match_key)}) TDB JD {r.cad_tdb_jd:.4f}: CNEOS "
                  f"{r.cad_dist_km:,.0f} km, run {r.own_dist_km:,.0f} km")
    t["U"] = t["match_key"].map(u)
    for name, m in (("U <= 5", t["U"] <= 5), ("U >= 6 or blank", ~(t["U"] <= 5))):
        g = t[m]
        gf = g[g["found"]]
        med = f"{np.median(np.abs(gf['ddist_km'])):.1f} km" if len(gf) else "-"
        rel = f"{np.median(np.abs(gf['ddist_km']) / gf['cad_dist_km']):.2e}" if len(gf) else "-"
        print(f"  2019 orbit {name:15s}: {len(g):4d} CNEOS rows, found {len(gf):4d}, missed {len(g) - len(gf):3d}; "
              f"median |distance difference| {med} (relative {rel})")
    miss = t[~t["found"]].head(5)
    for r in miss.itertuples():
        print(f"  missed: {r.match_key} (U {r.U}) TDB JD {r.cad_tdb_jd:.4f} at {r.cad_dist_km:,.0f} km")
    return 0


if __name__ == "__main__":
    sys.exit(main())
