"""Evidence for the low-thrust corrector's stall limit (``low_thrust.corrector_stall_iters``, 01 section 5).

Reruns the stage's suboptimal guess (``low_thrust_stage.low_thrust_rows``, the run's settings and seeds)
on every ``--stride``-th feasible impulsive row of a finished run with the stall limit off, records the
miss of every corrector iteration of every GA individual (by wrapping ``low_thrust.fly`` and
``low_thrust.correct_arcs``; the numerics are the stage's own), then replays the histories under stall
limits ``--limits``: for each, the share of propagations left, the corrections that converged without
the limit but would have been given up (their final iteration count), and the failed ones whose GA penalty
would change (the smallest miss, which a failed correction reports, set only after the cut). A replay says
what the limit does to each correction, not to the GA as a whole (one changed verdict or penalty moves the
GA's later generations): that is measured by ``bench_low_thrust.py --out`` with the limit on and off,
compared row by row. "Propagations left" counts the corrector's propagations of the recorded corrections;
it leaves out the cold retry the GA runs after a failed warm-started correction (when the limit gives up a
warm correction that would have converged, the retry is extra cost) and flights that raised.

    python tests/benchmarks/lt_corrector_stall.py --results results --model ephemeris --stride 12
        [--limits 4 6 8 10 12]

Units: misses in units of the corrector's tolerance (0.1 x low_thrust.miss_max_km); iterations; shares of propagations.
"""

from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):   # one BLAS thread, as the rule
    os.environ.setdefault(_v, "1")
import argparse
import logging
from pathlib import Path

import numpy as np


def stall_stop(hist, limit: int):
    """Iteration at which a correction with miss history ``hist`` (tolerance units) stops under the stall
    limit, or None when it ends as it did without one (same rule as ``low_thrust.correct_arcs``; a limit of 0
    is no limit)."""
    if limit <= 0:
        return None
    best, it_best = np.inf, 0
    for it, m in enumerate(hist):
        if m < 1.0:
            return None
        if m < best:
            best, it_best = m, it
        elif it - it_best >= limit:
            return it
    return None


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--results", type=Path, default=Path("results"))
    ap.add_argument("--config", type=Path, default=Path("config/config.yaml"))
    ap.add_argument("--model", choices=("cr3bp", "ephemeris"), default="ephemeris")
    ap.add_argument("--stride", type=int, default=12)
    ap.add_argument("--limits", type=int, nargs="+", default=[4, 6, 8, 10, 12])
    a = ap.parse_args()
    if any(lim < 1 for lim in a.limits):
        ap.error(f"--limits: stall limits are iterations >= 1 (0 is no limit), got {a.limits}")
    logging.getLogger("neoflyby").setLevel(logging.WARNING)

    from bench_low_thrust import stage_inputs
    from neoflyby.refine import low_thrust as lt
    from neoflyby.flyby_problem import DesignModel
    from neoflyby.refine import low_thrust_stage as lts

    cfg, feas, dep, eph = stage_inputs(a.results, a.config, a.model)
    part = feas.iloc[:: a.stride].reset_index(drop=True)
    eph = eph[eph["designation"].isin(set(part["designation"]))]
    p = {**cfg["low_thrust"], "corrector_stall_iters": 0}

    # inside correct_arcs every iteration flies with the STM, then asks for the target at its encounter
    # epoch and takes the miss between the two: record that pair
    miss, state = [], {"inside": None, "y": None}
    fly, correct, target = lt.fly, lt.correct_arcs, lt.Problem.target

    def correct_rec(pr, arcs, ang0, tof0, t_enc0, linear):
        miss.append([])
        state["inside"] = pr
        try:
            return correct(pr, arcs, ang0, tof0, t_enc0, linear)
        finally:
            state["inside"], state["y"] = None, None

    def fly_rec(pr, seg, tf, stm=False, rtol=None):
        out = fly(pr, seg, tf, stm, rtol)
        if stm and state["inside"] is pr:
            state["y"] = out[0][:3].copy()
        return out

    def target_rec(self, t_enc):
        P, V = target(self, t_enc)
        if state["inside"] is self and state["y"] is not None:
            miss[-1].append(float(np.linalg.norm(state["y"] - P)) / self.tol)
            state["y"] = None
        return P, V

    lt.fly, lt.correct_arcs, lt.Problem.target = fly_rec, correct_rec, target_rec
    try:
        dm = DesignModel.of(a.model, cfg["cr3bp"]["mu"], cfg["cr3bp"]["length_unit_km"], dict(cfg["ephemeris_model"]))
        lts.low_thrust_rows(part, dm, dep, eph, p, p["seed"])
    finally:
        lt.fly, lt.correct_arcs, lt.Problem.target = fly, correct, target
    miss = [h for h in miss if h]
    ok = [h for h in miss if h[-1] < 1.0]
    n_fly = sum(len(h) for h in miss)
    print(f"{a.model}: {len(part)} of {len(feas)} feasible impulsive rows (stride {a.stride}): {len(miss)} "
          f"corrections, {len(ok)} converged, {n_fly} corrector propagations without a stall limit")
    its = np.array([len(h) - 1 for h in ok])
    if its.size:
        print(f"  iterations of the converged ones: median {np.median(its):.0f}, p99 {np.quantile(its, 0.99):.0f}, "
              f"max {its.max()}")
    n_fail = len(miss) - len(ok)
    print(f"  {'limit':>5}  {'propagations left':>17}  {'failed ones, penalty changed':>28}  "
          f"{'converged ones given up':>23}  their iterations")
    for lim in a.limits:
        used, lost, moved = 0, [], 0
        for h in miss:
            s = stall_stop(h, lim)
            used += len(h) if s is None else s + 1
            if s is not None and h[-1] < 1.0:
                lost.append(len(h) - 1)
            elif s is not None and min(h[s + 1:], default=np.inf) < min(h[:s + 1]):
                moved += 1
        print(f"  {lim:>5}  {used / max(n_fly, 1):>17.2f}  {moved:>15} of {n_fail:<10}  "
              f"{len(lost):>10} of {len(ok):<10}  {sorted(lost)}")


if __name__ == "__main__":
    main()
