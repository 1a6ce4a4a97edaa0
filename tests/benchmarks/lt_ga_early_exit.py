"""Evidence on an early exit of the low-thrust GAs (``low_thrust.ga_search(exit_gen=)``, 01 section 5's guess).

The suboptimal guess runs a fixed-direction GA and, when that finds nothing, a linear-direction GA, each
``ga_pop`` x ``ga_gen``. On the 465d588 full run 148 of the 515 rows find no guess at all, and those rows
pay both GAs in full: about two thirds of the guess's time. An exit after generation g when no individual has
converged within the propellant changes nothing on a row whose GAs each found their first feasible
individual in a generation <= g (such a GA runs to the end as before, evaluation for evaluation); it
changes a row whose first feasible individual came later (counted here as lost: a fixed-direction row may
still get a linear-direction guess, so the count is an upper bound), and it saves CPU on the rows that
find nothing (estimated: the run's guess wall time of those rows times the CPU share the exit saves on the
sampled ones).

This script reruns the stage's guess (``low_thrust.suboptimal`` with the run's settings, seeds, departure
states and asteroid tracks, exit off) on a finished run's rows:

- every row whose guess the run found (``subopt_variant`` fixed or linear), or every ``--stride``-th: the
  first feasible generation of the GA that found it (and of the fixed GA that failed before a linear
  one), checked against the run's guess (same variant and final mass: the rerun is the run's GA);
- ``--infeasible N`` rows whose guess the run did not find: the CPU of the guess with the exit off and
  with the exit at each ``--exit`` generation, measured here on the same rows;
- per generation, for the rows found after generation 1 and the sampled rows without a guess, the smallest
  miss over the corrector's tolerance of every individual so far and the smallest thrust-on time over the
  propellant's of every converged individual so far (> 1: over the propellant; ``inf``: none converged):
  whether a GA that will find nothing can be told from one that finds its guess late.

Measured on the 465d588 full run (``--infeasible 16 --exit 1 2 3``): first feasible generation up to 8 of 8;
an exit after g=3 changes up to 9 of 191 CR3BP and 8 of 176 ephemeris-model guesses and saves an estimated
200 + 600 s; the late rows' traces overlap those of the rows without a guess (both at ``inf`` or 1.1-1.4 through
generation 3). Not adopted: the stage runs every generation.

Prints the histogram of first feasible generations, then per g the rows an exit at g would lose and the CPU
it saves on the sampled rows (and scaled to all the run's rows without a guess). ``--workers`` processes.

    python tests/benchmarks/lt_ga_early_exit.py RUN_DIR [--model cr3bp ephemeris] [--stride 1] \\
        [--infeasible 20] [--exit 2 3 4] [--workers 2]
"""

from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):   # one BLAS thread, as the rule
    os.environ.setdefault(_v, "1")
import argparse
import logging
import multiprocessing as mp
import time
from pathlib import Path

import numpy as np
import pandas as pd

KEY = ["designation", "ca_tdb_jd", "lpoint", "departure_index"]
_CTX: dict = {}


def _init(results: str, config: str, model: str) -> None:
    from bench_low_thrust import stage_inputs
    from neoflyby.flyby_problem import DesignModel
    from neoflyby.refine.stage import feasible_with_context

    logging.getLogger("neoflyby").setLevel(logging.WARNING)
    cfg, feas, dep, eph = stage_inputs(Path(results), Path(config), model)
    _, groups, dep_i = feasible_with_context(feas, eph, dep)
    _CTX.update(cfg=cfg, groups=groups, dep=dep_i, model=model,
                dm=DesignModel.of(model, cfg["cr3bp"]["mu"], cfg["cr3bp"]["length_unit_km"],
                                  dict(cfg["ephemeris_model"])),
                imp=feas.set_index(KEY))


def _guess(key, exit_gen: int):
    """(info of the stage's guess for the impulsive row ``key`` with the exit at ``exit_gen``, m_final kg or
    NaN, CPU s)."""
    from neoflyby.refine import low_thrust as lt
    from neoflyby.refine.low_thrust_stage import build_problem, ga_generations
    from neoflyby.seeds import row_seed

    r = _CTX["imp"].loc[key].copy()
    r = pd.concat([pd.Series(dict(zip(KEY, key))), r])
    p = dict(_CTX["cfg"]["low_thrust"])
    pr, ref = build_problem(r, _CTX["dm"], _CTX["dep"], _CTX["groups"][(r["designation"], r["ca_tdb_jd"])], p)
    seeds = lt.seeds_from_impulsive(pr, ref["dv1_ms"], ref["dv2_ms"], ref["t_dv2_days"])
    c0 = time.process_time()
    sol, info = lt.suboptimal(pr, lt.Start(ref["dirs"], ref["tof0"], ref["t_enc0"]), seeds, p["ga_pop"],
                              ga_generations(p, _CTX["model"]),
                              row_seed(p["seed"], r), allow_linear=p["linear_direction"], exit_gen=exit_gen)
    return info, (float(sol.m_final_kg) if sol is not None else np.nan), time.process_time() - c0


def _found(job):
    key, variant, m_run = job
    info, m, _ = _guess(key, 0)
    return {"key": key, "variant_run": variant, "variant": info["variant"], "m_run": m_run, "m": m,
            "first_gen_fixed": info["first_gen_fixed"], "first_gen_linear": info["first_gen_linear"],
            "trace_fixed": info["trace_fixed"], "trace_linear": info["trace_linear"]}


def trace(t: dict) -> str:
    """One GA's per-generation trace (``ga_search``) as text: smallest miss / tolerance, smallest thrust time /
    the propellant's."""
    return ("miss " + " ".join(f"{v:.3g}" for v in t.get("miss", [])) + " | need " +
            " ".join(f"{v:.3g}" for v in t.get("need", []))) if t else "not run"


def _none(job):
    key, exits = job
    out = {"key": key}
    for g in [0, *exits]:
        info, m, cpu = _guess(key, g)
        out[f"cpu_{g}"] = cpu
        out[f"found_{g}"] = info["variant"] != ""
        if g == 0:
            out["trace_fixed"], out["trace_linear"] = info["trace_fixed"], info["trace_linear"]
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run", type=Path, help="a finished run's directory (holds results/)")
    ap.add_argument("--config", type=Path, default=None, help="default RUN_DIR/config/config.yaml")
    ap.add_argument("--model", nargs="+", choices=("cr3bp", "ephemeris"), default=["cr3bp", "ephemeris"])
    ap.add_argument("--stride", type=int, default=1)
    ap.add_argument("--infeasible", type=int, default=20)
    ap.add_argument("--exit", type=int, nargs="+", default=[2, 3, 4])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0, help="seed of the sample of rows without a guess")
    a = ap.parse_args(argv)
    from neoflyby import artifacts
    from neoflyby.io import read_parquet

    config = a.config or a.run / "config" / "config.yaml"
    for model in a.model:
        lt_rows = read_parquet(a.run / artifacts.path(f"low_thrust_{model}")).sort_values(KEY)
        keys = [tuple(k) for k in lt_rows[KEY].itertuples(index=False)]
        found = lt_rows["subopt_variant"].isin(["fixed", "linear"]).to_numpy()
        jobs_f = [(k, v, m) for k, v, m, f in zip(keys, lt_rows["subopt_variant"], lt_rows["subopt_m_final_kg"],
                                                   found) if f][:: a.stride]
        none = [k for k, f in zip(keys, found) if not f]
        rng = np.random.default_rng(a.seed)
        pick = sorted(rng.choice(len(none), size=min(a.infeasible, len(none)), replace=False)) if none else []
        jobs_n = [(none[i], tuple(a.exit)) for i in pick]
        if not jobs_f:
            print(f"\n{model}: no row of the run has a guess; nothing to measure")
            continue
        with mp.Pool(a.workers, initializer=_init, initargs=(str(a.run / "results"), str(config), model)) as pool:
            F = pd.DataFrame(pool.map(_found, jobs_f, chunksize=1))
            N = pd.DataFrame(pool.map(_none, jobs_n, chunksize=1)) if jobs_n else pd.DataFrame()
        same = (F["variant"] == F["variant_run"]) & np.isclose(F["m"], F["m_run"], rtol=0, atol=1e-9)
        print(f"\n{model}: {len(F)} rows with a guess (stride {a.stride}); the rerun gives the run's guess on "
              f"{int(same.sum())} of them")
        for _, x in F[~same].iterrows():
            print(f"  differs: {x['key']}: run {x['variant_run']} {x['m_run']:.6f} kg, rerun {x['variant']} "
                  f"{x['m']:.6f} kg")
        # the generation that decides a row: its fixed GA's first feasible one, or - for a linear row - the
        # linear GA's (the fixed GA found nothing, so the exit cuts it without loss)
        gen = np.where(F["variant"] == "linear", F["first_gen_linear"], F["first_gen_fixed"]).astype(int)
        h = pd.Series(gen).value_counts().sort_index()
        print("  first feasible generation (fixed GA; linear GA for linear rows): " +
              ", ".join(f"g{g}: {n}" for g, n in h.items()))
        print("  per generation: smallest miss / tolerance so far, smallest thrust time / propellant's so far")
        for (_, x), g in zip(F.iterrows(), gen):
            if g > 1:
                t = x["trace_linear"] if x["variant"] == "linear" else x["trace_fixed"]
                print(f"    {x['key'][0]} {x['key'][2]} {x['key'][3]} (first feasible g{g}): {trace(t)}")
        for _, x in N.iterrows():
            print(f"    no guess {x['key'][0]} {x['key'][2]} {x['key'][3]}: fixed {trace(x['trace_fixed'])}; "
                  f"linear {trace(x['trace_linear'])}")
        for g in a.exit:
            lost = F[gen > g]
            line = f"  exit after g={g}: changes (at most loses) {len(lost)} of {len(F)} guesses"
            if lost.size:
                line += " (" + "; ".join(f"{k[0]} {k[2]} {k[3]} g{v}" for k, v in zip(lost['key'], gen[gen > g])) + ")"
            if not N.empty:
                c0, cg = N["cpu_0"].sum(), N[f"cpu_{g}"].sum()
                total = float(lt_rows.loc[~found, "subopt_wall_s"].sum())
                line += (f"; on {len(N)} sampled rows without a guess CPU {c0:.1f} -> {cg:.1f} s "
                         f"({100 * (1 - cg / c0):.0f} % saved; the run's {len(none)} such rows spent {total:.0f} s "
                         f"of guess wall time, so an estimated {total * (1 - cg / c0):.0f} s saved); "
                         f"guesses found there with the exit: {int(N[f'found_{g}'].sum())} (exit off: "
                         f"{int(N['found_0'].sum())})")
            print(line)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
