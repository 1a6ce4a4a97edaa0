"""What the tour beam search misses (study 03 section 3.3): configured settings against wider ones.

Study 03 reports tours of up to 15 asteroids under dV < 2 km/s and flybys
< 10 km/s, but for a search with "no limitations on the size of the NEO"
and "a mission lifetime of over seven years" (section 3); with its size
filters (asteroids > 50 m only, at least one > 150 m per sequence, section
3.2) the typical tour has 3-4 asteroids and the longest in 2023 has 5. The
pipeline's default search applies the size filters and a 3-year tour limit.
For one initial orbit of a finished run (the most populated one, or
``--io rp ra argp``) and a few start dates, this script runs the stage's
own search (``neoflyby.tours.sequences_stage.run``) once with the
configured settings and once per variant - wider search (10x beam, 2
revolutions, other first-leg durations, longer tours) and the study's
unfiltered population (D < 500 m only, no large member, 7 years) - and
prints the longest sequence and the count of sequences by size for each,
with the time it took.

    python -m neoflyby.diagnostics.tour_search --results results [--dates 3] [--m0-step 2]
        [--io 1.0 1.1 95] [--start 2023-11-30] [--only configured "no size filter, 7 years"]

Units: days, km/s, degrees; two-body heliocentric as the stage.
"""

from __future__ import annotations

import dataclasses
import sys
import time

import numpy as np
import yaml

from ..artifacts import locate
from . import missing, parser
from .. import timescales as ts
from ..io import read_parquet
from ..tours import search, sequences_stage as ss


def main(argv=None) -> int:
    ap = parser(__doc__)
    ap.add_argument("--dates", type=int, default=3, help="first N start dates of the configured grid")
    ap.add_argument("--m0-step", type=float, default=None, help="M0 grid step (deg); default the configured one")
    ap.add_argument("--only", nargs="*", default=None, help="run only these variants (names as printed)")
    ap.add_argument("--io", nargs=3, type=float, default=None, metavar=("RP_AU", "RA_AU", "ARGP_DEG"),
                    help="this initial orbit instead of the most populated one")
    ap.add_argument("--start", default=None, help="first start date (UTC) instead of the configured one")
    a = ap.parse_args(argv)
    need = [locate(a.results, n) for n in ("initial_orbits", "moid_pairs", "tours_catalog")]
    if missing("tour_search", need, "tours"):
        return 2
    q = yaml.safe_load(a.config.read_text())["tours"]["sequences"]
    io = read_parquet(need[0])
    if a.io is None:
        row = ss.selected_orbits(io, 1, 1).iloc[0]
    else:
        hit = io[np.isclose(io.rp_au, a.io[0]) & np.isclose(io.ra_au, a.io[1]) & np.isclose(io.argp_deg, a.io[2])]
        if hit.empty:
            print(f"tour_search: no initial orbit rp {a.io[0]}, ra {a.io[1]} au, argp {a.io[2]} deg in {need[0]}",
                  file=sys.stderr)
            return 2
        row = hit.iloc[0]
    pairs = read_parquet(need[1])
    cat = read_parquet(need[2])
    desig = pairs.loc[pairs.initial_orbit_id == row.initial_orbit_id, "designation"].tolist()
    dates = float(ts.utc_to_tdb_jd(a.start or q["start_utc"])) + q["date_step_days"] * np.arange(a.dates)
    m0 = np.arange(0.0, 360.0, a.m0_step or q["m0_step_deg"])
    base = search.Settings.of(q)
    unfiltered = {"diameter_min_m": 0.0, "n_large_min": 0}
    seven = 7 * 365.25
    variants = [("configured", {}), ("beam x10", {"beam_width": 10 * base.beam_width}),
                ("2 revolutions", {"max_revs": 2}), ("first leg 90 d", {"first_leg_days": 90.0}),
                ("first leg 365 d", {"first_leg_days": 365.0}), ("tour 5 years", {"tour_max_days": 1826.0}),
                ("tour 10 years", {"tour_max_days": 3652.0}),
                ("all of these", {"beam_width": 10 * base.beam_width, "max_revs": 2, "tour_max_days": 1826.0}),
                ("no size filter", unfiltered), ("no size filter, 7 years", {**unfiltered, "tour_max_days": seven}),
                ("no size filter, 7 years, beam x10",
                 {**unfiltered, "tour_max_days": seven, "beam_width": 10 * base.beam_width}),
                ("no size filter, 10 years", {**unfiltered, "tour_max_days": 3652.0})]
    if a.only:
        variants = [v for v in variants if v[0] in a.only]
    print(f"IO {int(row.initial_orbit_id)} (rp {row.rp_au:.2f}, ra {row.ra_au:.2f} au, argp {row.argp_deg:.0f} deg), "
          f"{len(desig)} asteroids with MOID < 0.01 au, {len(dates)} start dates x {len(m0)} M0")
    for name, change in variants:
        filt = {k: change.get(k, q[k]) for k in ("diameter_min_m", "n_large_min")}
        st = dataclasses.replace(base, **{k: v for k, v in change.items() if k not in filt})
        t0 = time.perf_counter()
        members = ss.Members(q["phasing_max_au"], filt["diameter_min_m"], q["large_min_m"], filt["n_large_min"], 10**9)
        df, stats, _ = ss.run(row, cat, desig, dates, m0, st, members)
        dt = time.perf_counter() - t0
        by = df["n_asteroids"].value_counts().sort_index().to_dict() if len(df) else {}
        longest = int(df["n_asteroids"].max()) if len(df) else 0
        print(f"  {name:16s}: longest {longest}, sequences by size {by}, {stats['asteroids']} asteroids "
              f"searched, {dt:.0f} s", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
