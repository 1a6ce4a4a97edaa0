"""Two shortcuts of the design search measured against a finished run: what they would save, what they lose.

    python tests/benchmarks/design_shortcuts.py RUN_DIR ephemeris  [--part K N] [--out FILE]
    python tests/benchmarks/design_shortcuts.py RUN_DIR low_thrust [--part K N] [--out FILE]

``ephemeris`` (impulsive design in the ephemeris model, 01 section 4.1): no GA. Only the GA's seed individual
(the CR3BP row's t_dv2, |dv1|, |dv2| through the corrector), the one-impulse minimum, and the polish from
both. It is the cheap end of "warm-started from the CR3BP solution".

``low_thrust`` (the 100-uN suboptimal guess, 01 section 5): the impulsive seeds of the GA
(:func:`neoflyby.refine.low_thrust.seeds_from_impulsive`) are flown first, with the GA's corrector and warm
chaining. The best converged seed within the propellant replaces the GA. The GA runs as before only where no
seed converges, or where the collocation from the seed's guess ends infeasible.

Both run on RUN_DIR's own inputs: the CR3BP-feasible rows, or the feasible ephemeris-model rows. Both print
feasible rows lost and gained, dV per row against the run's artifact (m/s), and the CPU time. ``--part K N``
takes every N-th row from K, so two processes can split the work. ``--out`` writes the rows (for ``neoflyby
diff``). One BLAS thread, as in the design jobs.
"""
from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")
import argparse
import logging
import time
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

KEY = ["designation", "ca_tdb_jd", "lpoint", "departure_index"]


def _seed_only_design(search):
    """search.design without the GA: the seed individual, the one-impulse minimum and their polish."""
    def design(st, effort, seed, seeds=None):
        one_step, do_polish = effort.one_impulse_step_ms, effort.polish
        t0 = time.perf_counter()
        t2, m1, m2 = seeds[0]
        s = search.solve_fixed(st, m1, True, t2, m2)
        one = search.one_impulse_min(st, one_step)
        cands = ([s] if s.ok and s.total_ms <= st.dv_max_ms else []) + ([one] if one is not None else [])
        info = {"n_eval": 1, "ga_total_ms": s.total_ms if s.ok else np.nan,
                "one_impulse_ms": one.total_ms if one else np.nan, "polish_gain_ms": 0.0}
        best = min(cands, key=lambda c: c.total_ms) if cands else None
        pol = [p for p in (search.polish(st, c) for c in cands) if p is not None] if do_polish else []
        p = min(pol, key=lambda c: c.total_ms) if pol else None
        if p is not None and p.total_ms < best.total_ms - 1e-6:
            info["polish_gain_ms"], best = best.total_ms - p.total_ms, p
        info["solve_wall_s"] = time.perf_counter() - t0
        return best, info
    return design


def _seed_first_suboptimal(lt, flag):
    """lt.suboptimal that flies the impulsive seeds first and runs the GA only when none converges."""
    ga = lt.suboptimal

    def suboptimal(pr, start, seeds_days, pop_size, n_gen, seed, allow_linear=True, exit_gen=0, linear_exit_gen=None):
        if not flag["seed_first"]:
            return ga(pr, start, seeds_days, pop_size, n_gen, seed, allow_linear, exit_gen, linear_exit_gen)
        dirs, tof0, t_enc0 = start.dirs, start.tof0, start.t_enc0
        t0 = time.perf_counter()
        c_mdot = pr.ctx[6][2 if pr.cr3bp else 4]
        dt_max = (pr.m0_kg - pr.m_dry_kg) / (c_mdot * pr.thrust_n) / pr.day
        S = np.clip(np.asarray(seeds_days, float).reshape(-1, 3), [0.05, 0.0, 0.0],
                    [dt_max, dt_max, 0.98 * pr.tof_max / pr.day])
        best, warm = None, {}
        for x in S:
            if x[0] + x[1] > dt_max:
                continue
            arcs = lt._arcs_of(pr, x)
            w = warm.get(len(arcs))
            x0 = (w.ang, w.tof, w.t_enc) if w is not None else (lt._guess_angles(arcs, dirs, False), tof0, t_enc0)
            sol = lt.correct_arcs(pr, arcs, *x0, False)
            if not sol.ok and w is not None:
                sol = lt.correct_arcs(pr, arcs, lt._guess_angles(arcs, dirs, False), tof0, t_enc0, False)
            if sol.ok and sol.m_final_kg >= pr.m_dry_kg:
                warm[len(sol.arcs)] = sol
                best = sol if best is None or sol.m_final_kg > best.m_final_kg else best
        if best is not None:
            return best, {"evaluations_fixed": len(S), "evaluations_linear": 0, "variant": "seed",
                          "first_gen_fixed": 0, "first_gen_linear": 0, "seconds": time.perf_counter() - t0}
        flag["ran_ga"] = True
        sol, info = ga(pr, start, seeds_days, pop_size, n_gen, seed, allow_linear, exit_gen, linear_exit_gen)
        info["seconds"] += time.perf_counter() - t0
        return sol, info
    return suboptimal


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run", type=Path)
    ap.add_argument("stage", choices=("ephemeris", "low_thrust"))
    ap.add_argument("--config", type=Path, default=Path("config/config.yaml"))
    ap.add_argument("--part", type=int, nargs=2, default=(0, 1), metavar=("K", "N"))
    ap.add_argument("--out", type=Path, default=None)
    a = ap.parse_args(argv)
    logging.getLogger("neoflyby").setLevel(logging.WARNING)
    from neoflyby.config import validate_config
    from neoflyby.impulsive import search, stage
    from neoflyby.io import read_parquet
    from neoflyby.refine import low_thrust as lt
    from neoflyby.flyby_problem import DesignModel
    from neoflyby.refine import low_thrust_stage as lts

    cfg = validate_config(yaml.safe_load(a.config.read_text()))
    R = a.run / "results"
    dep = read_parquet(R / "cr3bp" / "departures.parquet")
    eph = read_parquet(R / "ingest" / "ephemerides.parquet")
    k, n = a.part
    c0 = time.process_time()
    if a.stage == "ephemeris":
        cr = read_parquet(R / "impulsive" / "cr3bp.parquet")
        rows = cr[cr["feasible"]].iloc[k::n]
        ref = read_parquet(R / "impulsive" / "ephemeris.parquet")
        search.design = _seed_only_design(search)
        out = stage.design_ephemeris(rows, dep, eph, cfg["impulsive"], cfg["ephemeris_model"])
    else:
        imp = read_parquet(R / "impulsive" / "ephemeris.parquet")
        rows = imp[imp["feasible"]].sort_values(KEY).reset_index(drop=True).iloc[k::n].reset_index(drop=True)
        ref = read_parquet(R / "refine" / "low_thrust_ephemeris.parquet")
        flag = {"seed_first": True, "ran_ga": False}
        lt.suboptimal = _seed_first_suboptimal(lt, flag)
        one = lts._one

        def one_row(*args):
            flag["seed_first"], flag["ran_ga"] = True, False
            r = one(*args)
            if not r["feasible"] and not flag["ran_ga"]:        # the seed's guess failed downstream: the GA
                flag["seed_first"] = False
                r = one(*args)
            return r
        lts._one = one_row
        p = dict(cfg["low_thrust"])
        dm = DesignModel.of("ephemeris", cfg["cr3bp"]["mu"], cfg["cr3bp"]["length_unit_km"], dict(cfg["ephemeris_model"]))
        out = lts.low_thrust_rows(rows, dm, dep, eph[eph["designation"].isin(set(rows["designation"]))], p, p["seed"])
    cpu = time.process_time() - c0
    m = ref.merge(out, on=KEY, suffixes=("_run", "_new"))
    fr, fn = m["feasible_run"].astype(bool), m["feasible_new"].astype(bool)
    d = (m["dv_total_ms_new"] - m["dv_total_ms_run"])[fr & fn]
    print(f"{a.stage}: {len(m)} rows (part {k}/{n}); feasible run {int(fr.sum())}, shortcut {int(fn.sum())} "
          f"(lost {int((fr & ~fn).sum())}, gained {int((~fr & fn).sum())}); dV shortcut - run on rows feasible in "
          f"both: higher by > 0.01 m/s on {int((d > 0.01).sum())} (median {d[d > 0.01].median() if (d > 0.01).any() else 0:.2f},"
          f" max {d.max():+.2f}), lower by > 0.01 on {int((d < -0.01).sum())}; shortcut CPU {cpu:.0f} s")
    if a.out:
        out.to_parquet(a.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
