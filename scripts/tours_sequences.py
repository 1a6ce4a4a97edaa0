"""Rule `sequences_batch`: nodal phasing and Lambert tree search for one selected initial orbit."""
import numpy as np
import pandas as pd

from neoflyby import timescales as ts
from neoflyby.io import provenance, read_meta, read_parquet, write_parquet
from neoflyby.runlog import Progress, rule_logging
from neoflyby.tours import search
from neoflyby.tours import sequences_stage as ss

sm = snakemake  # noqa: F821
p = sm.params
q = p.seq
COLS = ["start_tdb_jd", "start_utc", "initial_orbit_id", "rp_au", "ra_au", "argp_deg", "m0_deg", "n_asteroids",
        "n_large", "dv_total_kms", "vflyby_max_kms", "members", "diameters_m", "flyby_tdb_jd", "node", "dv_legs_kms",
        "vflyby_kms", "revs", "v_arr_kms", "io_departure_tdb_jd", "lambert_err_km_max"]
with rule_logging(sm.log[0], f"sequences {p.slot}") as log:
    io = read_parquet(sm.input.orbits)
    sel = ss.selected_orbits(io, p.n_top_pairs, q["argp_per_pair"])
    counts = {"selected_orbits": 0, "sequences": 0, "legs_checked": 0, "legs_over_check": 0}
    if p.slot >= len(sel):
        log.info("slot %d: no selected initial orbit (only %d selected)", p.slot, len(sel))
        df = pd.DataFrame({c: pd.Series(dtype=object) for c in COLS})
    else:
        row = sel.iloc[p.slot]
        counts["selected_orbits"] = 1
        pairs = read_parquet(sm.input.pairs)
        cat = read_parquet(sm.input.catalog)
        desig = pairs.loc[pairs.initial_orbit_id == row.initial_orbit_id, "designation"].tolist()
        t_start = float(ts.utc_to_tdb_jd(q["start_utc"]))
        dates = t_start + q["date_step_days"] * np.arange(q["n_dates"])
        m0 = np.arange(0.0, 360.0, q["m0_step_deg"])
        st = search.Settings(dv_max_kms=q["dv_max_kms"], vflyby_max_kms=q["vflyby_max_kms"],
                             leg_min_days=q["leg_min_days"], leg_max_days=q["leg_max_days"],
                             first_leg_days=q["first_leg_days"], max_revs=q["max_revs"],
                             beam_width=q["beam_width"], tour_max_days=q["tour_max_days"])
        log.info("IO %d (rp %.2f, ra %.2f au, argp %.0f deg): %d asteroids with MOID < threshold; %d dates x %d M0",
                 row.initial_orbit_id, row.rp_au, row.ra_au, row.argp_deg, len(desig), len(dates), len(m0))
        prog = Progress(log, len(dates), "start dates")
        df, stats, ev = ss.run(row, cat, desig, dates, m0, st, q["phasing_max_au"], q["diameter_min_m"],
                               q["large_min_m"], q["n_large_min"], q["keep_per_n"], progress=prog.update)
        counts.update(stats)
        if df.empty:
            df = pd.DataFrame({c: pd.Series(dtype=object) for c in COLS})
        else:
            r1, v1, r2, t1, t2, n = ss.leg_geometry(df, ev, row)
            err = ss.validate_legs(r1, v1, r2, t1, t2, ss.sun_only_context())
            per_row = np.split(err, np.cumsum(n)[:-1])
            df["lambert_err_km_max"] = [float(x.max()) for x in per_row]
            counts["legs_checked"] = int(err.size)
            counts["legs_over_check"] = int((err > q["lambert_check_km"]).sum())
            log.info("Lambert legs re-propagated (Sun only, DOP853): %d legs, max end-point error %.3g km",
                     err.size, err.max())
            if counts["legs_over_check"]:
                raise RuntimeError(f"{counts['legs_over_check']} Lambert legs miss their end point by more than "
                                   f"tours.sequences.lambert_check_km = {q['lambert_check_km']} km")
            df["initial_orbit_id"] = int(row.initial_orbit_id)
            for c in ("rp_au", "ra_au", "argp_deg"):
                df[c] = float(row[c])
            df["start_utc"] = ts.tdb_jd_to_utc_iso(df["start_tdb_jd"].to_numpy(), precision=0)
            df = df[COLS]
            counts["sequences"] = len(df)
        log.info("slot %d: %s", p.slot, counts)
    up = read_meta(sm.input.orbits)
    meta = provenance("sequences", {"sequences": dict(q), "n_top_pairs": p.n_top_pairs, "upstream": up.get("config")},
                      up.get("inputs", {}), counts=counts)
    write_parquet(df, sm.output[0], meta)
