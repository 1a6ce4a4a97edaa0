"""What the tour beam search misses (study 03 section 3.3): configured settings against wider ones.

Study 03 reports tours of up to 15 asteroids (3-5 typical) under dV < 2
km/s and flybys < 10 km/s; the pipeline's default search (beam width 100,
at most 1 Lambert revolution per leg, first leg 180 days) finds at most 5.
For the most populated initial orbit of the top (rp, ra) pair of a finished
run and a few start dates, this script runs the stage's own search
(``neoflyby.tours.sequences_stage.run``) once with the configured settings
and once per wider variant - a 10x beam, 2 revolutions, other first-leg
durations, a longer tour - and prints the longest sequence and the count of
sequences by size for each, with the time it took.

    python -m neoflyby.diagnostics.tour_search --results results [--dates 3] [--m0-step 2]

Units: days, km/s, degrees; two-body heliocentric as the stage.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np
import yaml


def main(argv=None) -> int:
    from .. import timescales as ts
    from ..io import read_parquet
    from ..tours import search
    from ..tours import sequences_stage as ss

    from . import missing, parser

    ap = parser(__doc__)
    ap.add_argument("--dates", type=int, default=3, help="first N start dates of the configured grid")
    ap.add_argument("--m0-step", type=float, default=None, help="M0 grid step (deg); default the configured one")
    ap.add_argument("--only", nargs="*", default=None, help="run only these variants (names as printed)")
    a = ap.parse_args(argv)
    need = [a.results / "tours" / f for f in ("initial_orbits.parquet", "moid_pairs.parquet", "catalog.parquet")]
    if missing("tour_search", need, "tours"):
        return 2
    q = yaml.safe_load(a.config.read_text())["tours"]["sequences"]
    io = read_parquet(need[0])
    row = ss.selected_orbits(io, 1, 1).iloc[0]
    pairs = read_parquet(need[1])
    cat = read_parquet(need[2])
    desig = pairs.loc[pairs.initial_orbit_id == row.initial_orbit_id, "designation"].tolist()
    dates = float(ts.utc_to_tdb_jd(q["start_utc"])) + q["date_step_days"] * np.arange(a.dates)
    m0 = np.arange(0.0, 360.0, a.m0_step or q["m0_step_deg"])
    base = search.Settings(dv_max_kms=q["dv_max_kms"], vflyby_max_kms=q["vflyby_max_kms"],
                           leg_min_days=q["leg_min_days"], leg_max_days=q["leg_max_days"],
                           first_leg_days=q["first_leg_days"], max_revs=q["max_revs"], beam_width=q["beam_width"],
                           tour_max_days=q["tour_max_days"])
    variants = [("configured", {}), ("beam x10", {"beam_width": 10 * base.beam_width}),
                ("2 revolutions", {"max_revs": 2}), ("first leg 90 d", {"first_leg_days": 90.0}),
                ("first leg 365 d", {"first_leg_days": 365.0}), ("tour 5 years", {"tour_max_days": 1826.0}),
                ("tour 10 years", {"tour_max_days": 3652.0}),
                ("all of these", {"beam_width": 10 * base.beam_width, "max_revs": 2, "tour_max_days": 1826.0})]
    if a.only:
        variants = [v for v in variants if v[0] in a.only]
    print(f"IO {int(row.initial_orbit_id)} (rp {row.rp_au:.2f}, ra {row.ra_au:.2f} au, argp {row.argp_deg:.0f} deg), "
          f"{len(desig)} asteroids with MOID < 0.01 au, {len(dates)} start dates x {len(m0)} M0")
    for name, change in variants:
        st = dataclasses.replace(base, **change)
        t0 = time.perf_counter()
        df, stats, _ = ss.run(row, cat, desig, dates, m0, st, q["phasing_max_au"], q["diameter_min_m"],
                              q["large_min_m"], q["n_large_min"], 10**9)
        dt = time.perf_counter() - t0
        by = df["n_asteroids"].value_counts().sort_index().to_dict() if len(df) else {}
        longest = int(df["n_asteroids"].max()) if len(df) else 0
        print(f"  {name:16s}: longest {longest}, sequences by size {by}, {dt:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
