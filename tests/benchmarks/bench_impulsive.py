"""Benchmark: impulsive design time per candidate, and a straightforward baseline.

1. From the artifacts (run the pipeline first): per-candidate solve time
   (median, p90) and the stage wall time on 2 cores, CR3BP and ephemeris
   model, from ``results/impulsive/*.parquet`` and the rule logs.
2. Baseline on ``--n`` candidates: pymoo NSGA-II (same population and
   generations) around a pure-Python differential corrector that
   integrates state + STM with scipy ``solve_ivp(DOP853)`` and a numpy
   right-hand side - the same algorithm without the compiled core, the
   one-impulse search or the polish. Prints time per candidate for both and
   the dV each reaches.

    python tests/benchmarks/bench_impulsive.py [--n 10]
"""

from __future__ import annotations

import argparse
import re
import time
import warnings
from pathlib import Path

import numpy as np

warnings.filterwarnings("ignore")


def _rhs(t, y, mu):
    x, yy, z, vx, vy, vz = y[:6]
    d = np.sqrt((x + mu) ** 2 + yy**2 + z**2)
    r = np.sqrt((x - 1 + mu) ** 2 + yy**2 + z**2)
    ax = -(1 - mu) * (x + mu) / d**3 - mu * (x - 1 + mu) / r**3 + x + 2 * vy
    ay = -(1 - mu) * yy / d**3 - mu * yy / r**3 + yy - 2 * vx
    az = -(1 - mu) * z / d**3 - mu * z / r**3
    out = [vx, vy, vz, ax, ay, az]
    if y.size == 6:
        return out
    p = np.array([x + mu, yy, z])
    q = np.array([x - 1 + mu, yy, z])
    U = (3 * (1 - mu) * np.outer(p, p) / d**5 + 3 * mu * np.outer(q, q) / r**5
         - ((1 - mu) / d**3 + mu / r**3) * np.eye(3))
    U[0, 0] += 1
    U[1, 1] += 1
    A = np.zeros((6, 6))
    A[:3, 3:] = np.eye(3)
    A[3:, :3] = U
    A[3, 4], A[4, 3] = 2, -2
    Phi = y[6:].reshape(6, 6)
    return np.concatenate([out, (A @ Phi).ravel()])


def _prop(s, t0, t1, mu, stm):
    from scipy.integrate import solve_ivp

    y0 = np.concatenate([s, np.eye(6).ravel()]) if stm else s
    if t1 == t0:
        return y0
    sol = solve_ivp(_rhs, (t0, t1), y0, method="DOP853", rtol=1e-12, atol=1e-14, args=(mu,))
    return sol.y[:, -1]


def baseline_correct(st, mu, m1, two, t2, m2):
    """Pure-Python twin of neoflyby.impulsive.corrector.correct for the CR3BP (free epoch)."""
    from scipy.integrate import solve_ivp

    from neoflyby.impulsive import corrector as dc

    e1, th1 = dc.angles_of(st.v_unstable)
    e2 = th2 = 0.0
    if two:
        s = st.s0.copy()
        s[3:] += dc.dv_vector(m1, e1, th1)
        e2, th2 = dc.angles_of(_prop(s, 0, t2, mu, False)[3:])
    tof = st.tof_max
    for it in range(st.max_iter):
        dv1 = dc.dv_vector(m1, e1, th1)
        dv2 = dc.dv_vector(m2, e2, th2) if two else np.zeros(3)
        if it < st.reselect_iters:
            s = st.s0.copy()
            s[3:] += dv1
            grid = np.linspace(0, st.tof_max, st.n_sc)
            if two:
                a = solve_ivp(_rhs, (0, t2), s, method="DOP853", rtol=1e-12, atol=1e-14, args=(mu,),
                              t_eval=grid[grid < t2], dense_output=False)
                s2 = _prop(s, 0, t2, mu, False)
                s2[3:] += dv2
                b = solve_ivp(_rhs, (t2, st.tof_max), s2, method="DOP853", rtol=1e-12, atol=1e-14, args=(mu,),
                              t_eval=grid[grid >= t2])
                Y = np.concatenate([a.y.T, b.y.T])
            else:
                Y = solve_ivp(_rhs, (0, st.tof_max), s, method="DOP853", rtol=1e-12, atol=1e-14, args=(mu,),
                              t_eval=grid).y.T
            D = np.linalg.norm(Y[:, None, :3] - st.ast_X[None], axis=2)
            i, j = np.unravel_index(np.argmin(D), D.shape)
            tof = grid[i]
            P = st.ast_X[j]
        if tof <= 0 or tof > st.tof_max or (two and tof <= t2):
            return False, np.inf
        s = st.s0.copy()
        s[3:] += dv1
        if two:
            ya = _prop(s, 0, t2, mu, True)
            sb = ya[:6].copy()
            sb[3:] += dv2
            yb = _prop(sb, t2, tof, mu, True)
            PhiB = yb[6:].reshape(6, 6)
            Phi0 = PhiB @ ya[6:].reshape(6, 6)
        else:
            yb = _prop(s, 0, tof, mu, True)
            Phi0 = yb[6:].reshape(6, 6)
            PhiB = np.eye(6)
        F = yb[:3] - P
        miss = np.linalg.norm(F)
        if miss < st.tol and it >= st.reselect_iters:
            return True, miss
        cols = [Phi0[:3, 3:] @ g for g in dc.dv_partials(m1, e1, th1)]
        if two:
            cols += [PhiB[:3, 3:] @ g for g in dc.dv_partials(m2, e2, th2)]
        cols.append(yb[3:6])
        J = np.column_stack(cols)
        dz = -np.linalg.pinv(J) @ F
        big = np.max(np.abs(dz[:-1]))
        if big > 0.3:
            dz *= 0.3 / big
        e1, th1 = e1 + dz[0], th1 + dz[1]
        if two:
            e2, th2 = e2 + dz[2], th2 + dz[3]
        tof += dz[-1]
    return False, np.inf


def baseline_design(st, mu, pop, gens, seed):
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.core.problem import ElementwiseProblem
    from pymoo.optimize import minimize

    best = [np.inf]

    class P(ElementwiseProblem):
        def __init__(self):
            super().__init__(n_var=3, n_obj=1, n_ieq_constr=1, xl=np.array([0.02 * st.tof_max, 0, 0]),
                             xu=np.array([0.98 * st.tof_max, st.dv_max_ms, st.dv_max_ms]))

        def _evaluate(self, x, out, *a, **k):
            ok, miss = baseline_correct(st, mu, x[1] * st.dv_unit, True, x[0], x[2] * st.dv_unit)
            tot = x[1] + x[2]
            if ok and tot <= st.dv_max_ms:
                best[0] = min(best[0], tot)
            out["F"] = [tot if ok else 2 * st.dv_max_ms + 1]
            out["G"] = [tot - st.dv_max_ms]

    minimize(P(), NSGA2(pop_size=pop), ("n_gen", gens), seed=seed, verbose=False)
    return best[0]


def _wall(logdir, pattern):
    tot = 0.0
    for f in Path(logdir).glob(pattern):
        m = re.search(r"finished in ([0-9.]+) s", f.read_text())
        if m:
            tot += float(m.group(1))
    return tot


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=10)
    a = ap.parse_args()
    import pandas as pd

    from neoflyby.config import load_config
    from neoflyby.flyby_problem import FlybyProblem
    from neoflyby.impulsive import search as impulsive
    from neoflyby.seeds import candidate_seed

    cfg = load_config()
    for name in ("cr3bp", "ephemeris"):
        p = Path(f"results/impulsive/{name}.parquet")
        if p.exists():
            df = pd.read_parquet(p)
            s = df["solve_wall_s"].dropna()
            busy = _wall("logs/impulsive", f"{name}_[0-9]*.log")
            print(f"{name}: {len(df)} candidates, {int(df.feasible.sum())} feasible; per candidate median "
                  f"{s.median():.2f} s, p90 {s.quantile(0.9):.2f} s; sum of batch wall times {busy / 60:.1f} min "
                  f"(2 batches at a time on 2 cores: about {busy / 120:.1f} min wall)")
        else:
            print(f"{name}: no artifact (run the pipeline first)")
    cand = pd.read_parquet("results/prune/candidates.parquet").sample(a.n, random_state=7)
    dep = pd.read_parquet("results/cr3bp/departures.parquet")
    eph = pd.read_parquet("results/ingest/ephemerides.parquet")
    mu, L = cfg["cr3bp"]["mu"], cfg["cr3bp"]["length_unit_km"]
    imp = cfg["impulsive"]
    ours, base = [], []
    for _, c in cand.iterrows():
        d = dep[(dep.lpoint == c.lpoint) & (dep.departure_index == c.departure_index)].iloc[0]
        e = eph[(eph.designation == c.designation) & (eph.ca_tdb_jd == c.ca_tdb_jd)]
        st = impulsive.Setup.from_problem(FlybyProblem.cr3bp(d, e, mu, L), imp["dv_max_ms"], imp["tof_max_days"])
        seed = candidate_seed(imp["seed"], c)
        t = time.perf_counter()
        sol, info = impulsive.design(st, impulsive.Effort.of(imp), seed)
        t_ours = time.perf_counter() - t
        t = time.perf_counter()
        ga_only, _ = impulsive.ga_search(st, imp["ga_pop_size"], imp["ga_n_gen"], seed)
        t_ga = time.perf_counter() - t
        t = time.perf_counter()
        b = baseline_design(st, mu, imp["ga_pop_size"], imp["ga_n_gen"], seed)
        t_base = time.perf_counter() - t
        ours.append((t_ours, t_ga, sol.total_ms if sol else np.nan, ga_only.total_ms if ga_only else np.nan))
        base.append((t_base, b if np.isfinite(b) else np.nan))
        print(f"  {c.designation:>22s} {c.lpoint} {int(c.departure_index)}: ours {t_ours:6.2f} s -> "
              f"{ours[-1][2]:6.2f} m/s (GA part {t_ga:5.2f} s -> {ours[-1][3]:6.2f} m/s); baseline {t_base:7.2f} s -> "
              f"{base[-1][1]:6.2f} m/s")
    o = np.array(ours)
    b = np.array(base)
    print(f"per candidate: ours median {np.median(o[:, 0]):.2f} s (GA alone {np.median(o[:, 1]):.2f} s), baseline "
          f"median {np.median(b[:, 0]):.2f} s -> baseline/ours(GA alone) = {np.median(b[:, 0] / o[:, 1]):.0f}x")
    print(f"feasible: ours {int(np.isfinite(o[:, 2]).sum())}/{len(o)}, GA alone {int(np.isfinite(o[:, 3]).sum())}, "
          f"baseline {int(np.isfinite(b[:, 1]).sum())}")


if __name__ == "__main__":
    main()
