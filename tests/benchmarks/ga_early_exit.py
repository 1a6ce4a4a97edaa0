"""Evidence for the impulsive GA's early exit: in which generation does a candidate's first converged
individual appear, and what do the generations after it cost where none ever converges?

Reruns the CR3BP stage's GA (``search.ga_search`` with the run's settings and seeds, the candidates'
departure states and asteroid tracks) on a finished run's candidates:

- every row the stage found feasible (or every ``--stride``-th): the generation of the GA's first
  individual whose corrector converged within the dV budget (-1 if none did: the one-impulse scan found
  the row). An exit after generation g when nothing has converged changes no row whose first converged
  individual came in a generation < g (those GAs run as before, evaluation for evaluation) nor a row
  whose GA never converges (its GA gives nothing either way; only its evaluation count drops);
- a sample of the searched rows the stage found infeasible (``--infeasible N``): CPU seconds per
  generation, so the CPU an exit after g saves on them.

Prints the histogram, the latest first generation, and per g the rows that would change and the CPU saved
on the sampled infeasible rows (scaled to all of them). ``--workers`` processes (default 2).

    python tests/benchmarks/ga_early_exit.py --results results [--stride 1] [--infeasible 60] [--workers 2]
"""

from __future__ import annotations

import os

# one BLAS thread, as in the pipeline's one-thread design jobs (Snakemake sets these to the job's threads):
# a multi-threaded BLAS sums in another order, so the rows would differ from the run's in the last bits, and
# its spinning threads would add CPU time that the rule does not spend
for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")
import argparse
import multiprocessing as mp
import time
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

_CTX = {}


def _init(results: str, config: str):
    from neoflyby.config import validate_config

    cfg = validate_config(yaml.safe_load(Path(config).read_text()))
    R = Path(results)
    _CTX["cfg"] = cfg
    _CTX["dep"] = pd.read_parquet(R / "cr3bp/departures.parquet").set_index(["lpoint", "departure_index"])
    _CTX["groups"] = dict(tuple(pd.read_parquet(R / "ingest/ephemerides.parquet").groupby(
        ["designation", "ca_tdb_jd"], sort=False)))


def _run(row: dict):
    """(first converged generation or -1, CPU s per generation) of one candidate's GA."""
    from neoflyby.flyby_problem import FlybyProblem
    from neoflyby.impulsive import search
    from neoflyby.seeds import candidate_seed

    cfg = _CTX["cfg"]
    p, mu, L = cfg["impulsive"], cfg["cr3bp"]["mu"], cfg["cr3bp"]["length_unit_km"]
    d = _CTX["dep"].loc[(row["lpoint"], int(row["departure_index"]))]
    pr = FlybyProblem.cr3bp(pd.Series(d, index=d.index), _CTX["groups"][(row["designation"], row["ca_tdb_jd"])],
                            mu, L)
    st = search.Setup.from_problem(pr, p["dv_max_ms"], p["tof_max_days"])
    pop = p["ga_pop_size"]
    orig = search.solve_fixed
    log = []

    def wrapped(st_, *a, **k):
        c0 = time.process_time()
        s = orig(st_, *a, **k)
        log.append((bool(s.ok and s.total_ms <= st_.dv_max_ms), time.process_time() - c0))
        return s

    search.solve_fixed = wrapped
    try:
        search.ga_search(st, pop, p["ga_n_gen"], candidate_seed(p["seed"], pd.Series(row)))
    finally:
        search.solve_fixed = orig
    first = next((k // pop for k, (ok, _) in enumerate(log) if ok), -1)
    per_gen = np.zeros(p["ga_n_gen"])
    for k, (_, dt) in enumerate(log):
        per_gen[min(k // pop, p["ga_n_gen"] - 1)] += dt
    return first, per_gen


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--results", type=Path, default=Path("results"))
    ap.add_argument("--config", type=Path, default=Path("config/config.yaml"))
    ap.add_argument("--stride", type=int, default=1)
    ap.add_argument("--infeasible", type=int, default=60)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    cr = pd.read_parquet(a.results / "impulsive/cr3bp.parquet")
    feas = cr[cr.feasible].iloc[:: a.stride]
    searched = cr[(~cr.feasible) & (cr.n_eval > 0)]
    rng = np.random.default_rng(a.seed)
    inf = searched.iloc[np.sort(rng.choice(len(searched), min(a.infeasible, len(searched)), replace=False))]
    cols = ["designation", "ca_tdb_jd", "lpoint", "departure_index"]
    rows = [r._asdict() for r in feas[cols].itertuples(index=False)] + \
        [r._asdict() for r in inf[cols].itertuples(index=False)]
    _init(str(a.results), str(a.config))
    _run(rows[0])                                                   # compile before the pool forks
    t0 = time.perf_counter()
    with mp.get_context("fork").Pool(a.workers, _init, (str(a.results), str(a.config))) as pool:
        out = pool.map(_run, rows, chunksize=1)
    n_f = len(feas)
    first = np.array([o[0] for o in out[:n_f]])
    gen_cpu = np.array([o[1] for o in out[n_f:]]) if len(out) > n_f else np.zeros((0, 1))
    n_gen = gen_cpu.shape[1] if gen_cpu.size else 0
    print(f"{n_f} feasible rows (stride {a.stride}), {len(inf)} of {len(searched)} searched infeasible rows; "
          f"{time.perf_counter() - t0:.0f} s on {a.workers} workers")
    vals, cnt = np.unique(first, return_counts=True)
    print("first converged GA generation of feasible rows (-1: none, the one-impulse scan found it): " +
          ", ".join(f"{int(v)}: {int(c)}" for v, c in zip(vals, cnt)))
    print(f"latest first generation: {int(first.max())}")
    if gen_cpu.size:
        tot = gen_cpu.sum()
        print(f"sampled infeasible rows: {tot:.1f} s CPU in the GA, per generation "
              + " ".join(f"{x:.1f}" for x in gen_cpu.sum(axis=0)))
        for g in range(1, n_gen):
            changed = int((first >= g).sum())     # -1: no GA individual ever converged, so none after the exit either
            saved = gen_cpu[:, g:].sum() / tot
            print(f"  exit after generation {g} without a converged individual: {changed} feasible rows would "
                  f"run a shorter GA; {100 * saved:.0f} % of the infeasible rows' GA CPU saved "
                  f"(~{saved * tot * len(searched) / max(len(inf), 1):.0f} s over all {len(searched)})")


if __name__ == "__main__":
    main()
