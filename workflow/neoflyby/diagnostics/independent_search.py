"""An impulsive CR3BP flyby search that shares no code with the design stage (issue 33; study 01 section 4.1).

The stage designs each candidate with its own compiled DOP853, STM differential corrector, NSGA-II and
SLSQP polish (``neoflyby.impulsive``). This module asks the same question of the same inputs with none of
that code:

* **Model** (study 01 section 4.1): the Sun-EMB circular restricted three-body problem, non-dimensional
  synodic frame (length 1 au, time 1/n with n^2 = (GM_Sun + GM_EMB) / au^3; the Sun at -mu, the
  Earth-Moon barycentre at 1 - mu), the right-hand side written here and integrated by scipy's DOP853
  (``solve_ivp``), many trajectories at once as one vectorised system.
* **Asteroid track**: the ingest ephemerides (heliocentric ECLIPJ2000 km, km/s, TDB) mapped here to the
  pulsating synodic frame of the DE421 Earth-Moon barycentre at each epoch (origin at the Sun-EMB barycentre,
  x to the EMB, z along its orbital angular momentum, lengths divided by the instantaneous Sun-EMB distance)
  and interpolated by scipy's cubic Hermite spline. The EMB state comes from the project's DE421 reader
  (data access, not the corrector).
* **Problem**, as the stage's (departure epoch free in the autonomous CR3BP): leave the halo departure state
  (``results/cr3bp/departures.parquet``) with one impulse dv1 (synodic axes) and meet the asteroid's synodic
  track point at some encounter epoch t_enc after a flight time tau <= 150 d; minimise |dv1|. Feasible: miss
  < 1 km after an independent re-propagation, |dv1| <= the ceiling (100 m/s) and tau <= the TOF limit.
* **Targeting**: a dense grid of departure impulses - ``--directions`` unit vectors (a Fibonacci sphere) times
  ``--magnitudes`` m/s - propagated 150 days; the closest approach of each trajectory to the track (a k-d tree
  of the track points) seeds ``--starts`` local solves. Each local solve is a sequential quadratic programme
  on (dv1, tau, t_enc) with the equality constraint r_sc(tau) = r_ast(t_enc): its Jacobian from finite
  differences in dv1 (three extra trajectories per start), the spacecraft velocity for tau and the track's
  derivative for t_enc; all starts advance together, each trajectory integrated to its own tau in a
  normalised time.

Only single-impulse designs are searched: a stage row whose design has two impulses can be cheaper than what
this search finds, and an infeasible verdict here says only that no single-impulse flyby within the ceiling
exists from that departure point (the rows say which case applies).

    python -m neoflyby.diagnostics.independent_search --results RUN/results [--candidates FILE.csv | --sample N
        --feasible-asteroids K --seed S] [--pairs "2010 XC15:L1" ...] [--out FILE.csv]

Units: m/s, days, km; frames as above; epochs TDB Julian dates.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pandas as pd
from scipy.integrate import solve_ivp
from scipy.interpolate import CubicHermiteSpline
from scipy.spatial import cKDTree

from ..artifacts import PLAN_KEYS, locate
from . import missing, parser
from .. import timescales as ts
from ..config import load_config
from ..constants import GM_EMB, GM_SUN
from ..ephem.de421 import helio_ecl_state
from ..flyby_problem import FlybyProblem, reprop_miss_cr3bp
from ..io import read_parquet

AU_KM = 149597870.7
STATE = ["x_km", "y_km", "z_km", "vx_kms", "vy_kms", "vz_kms"]
DEP = ["x", "y", "z", "vx", "vy", "vz"]


class Units:
    """Sun-EMB CR3BP units from the DE421 GMs (km^3/s^2)."""

    def __init__(self, gm_sun: float, gm_emb: float, length_km: float = AU_KM):
        self.mu = gm_emb / (gm_sun + gm_emb)
        self.L = float(length_km)
        self.T_s = float(np.sqrt(length_km ** 3 / (gm_sun + gm_emb)))
        self.T_d = self.T_s / 86400.0
        self.V = self.L / self.T_s                      # km/s per non-dimensional velocity


def rhs(mu: float, scale: np.ndarray | None = None):
    """Vectorised CR3BP right-hand side of N stacked states (6N,), optionally in a normalised time s with
    dt/ds = scale (one per trajectory)."""
    def f(_t, y):
        s = y.reshape(-1, 6)
        x, yy, z, vx, vy = s[:, 0], s[:, 1], s[:, 2], s[:, 3], s[:, 4]
        r1 = ((x + mu) ** 2 + yy ** 2 + z ** 2) ** 1.5
        r2 = ((x - 1.0 + mu) ** 2 + yy ** 2 + z ** 2) ** 1.5
        out = np.empty_like(s)
        out[:, :3] = s[:, 3:]
        out[:, 3] = 2 * vy + x - (1 - mu) * (x + mu) / r1 - mu * (x - 1 + mu) / r2
        out[:, 4] = -2 * vx + yy - (1 - mu) * yy / r1 - mu * yy / r2
        out[:, 5] = -(1 - mu) * z / r1 - mu * z / r2
        if scale is not None:
            out *= scale[:, None]
        return out.ravel()
    return f


def synodic_positions(states_km: np.ndarray, emb_km: np.ndarray, mu: float, rates: bool = False):
    """Heliocentric ECLIPJ2000 states (m, 6) -> pulsating synodic non-dimensional positions (m, 3), with the EMB
    heliocentric states emb_km (m, 6) at the same epochs; with ``rates`` also their time derivative per second
    (the frame's axes turn with the EMB: d ex/dt = (v - d' ex) / d, d ez/dt neglected - the EMB's orbital
    plane turns by arcseconds per year - and d ey/dt = ez x d ex/dt)."""
    r, v = emb_km[:, :3], emb_km[:, 3:6]
    d = np.linalg.norm(r, axis=1)
    ex = r / d[:, None]
    h = np.cross(r, v)
    ez = h / np.linalg.norm(h, axis=1)[:, None]
    ey = np.cross(ez, ex)
    rel = states_km[:, :3] - mu * r
    X = np.stack([np.einsum("ij,ij->i", rel, e) for e in (ex, ey, ez)], axis=1) / d[:, None]
    if not rates:
        return X
    ddot = np.einsum("ij,ij->i", r, v) / d
    exd = (v - ddot[:, None] * ex) / d[:, None]
    eyd = np.cross(ez, exd)
    reld = states_km[:, 3:6] - mu * v
    Xd = np.stack([np.einsum("ij,ij->i", reld, e) + np.einsum("ij,ij->i", rel, ed)
                   for e, ed in ((ex, exd), (ey, eyd), (ez, np.zeros_like(ez)))], axis=1) / d[:, None]
    return X, Xd - X * (ddot / d)[:, None]


class Track:
    """The asteroid's synodic track: position (non-dimensional) at TDB Julian date t, and its derivative per day."""

    def __init__(self, t_jd: np.ndarray, X: np.ndarray, dX_per_day: np.ndarray):
        o = np.argsort(t_jd)
        self.t = np.asarray(t_jd, float)[o]
        X = np.asarray(X, float)[o]
        dX = np.asarray(dX_per_day, float)[o]
        self.spline = CubicHermiteSpline(self.t, X, dX, axis=0)
        self.d_spline = self.spline.derivative()
        self.X = X
        self.tree = cKDTree(X)

    def __call__(self, t):
        return self.spline(np.clip(t, self.t[0], self.t[-1]))

    def rate(self, t):
        return self.d_spline(np.clip(t, self.t[0], self.t[-1]))


def track_of(eph: pd.DataFrame, key, u: Units) -> Track:
    """The synodic track of the ingest ephemeris block ``key`` (designation, CA TDB JD): heliocentric ECLIPJ2000
    states mapped by :func:`synodic_positions` with the DE421 EMB at each epoch."""
    b = eph[(eph["designation"] == key[0]) & (eph["ca_tdb_jd"] == key[1])].sort_values("tdb_jd")
    emb = helio_ecl_state(3, ts.jd_to_et(b["tdb_jd"].to_numpy()))
    X, Xd = synodic_positions(b[STATE].to_numpy(), emb, u.mu, rates=True)
    return Track(b["tdb_jd"].to_numpy(), X, Xd * 86400.0)


def fibonacci_sphere(n: int) -> np.ndarray:
    k = np.arange(n) + 0.5
    z = 1 - 2 * k / n
    phi = np.pi * (1 + 5 ** 0.5) * k
    rxy = np.sqrt(1 - z * z)
    return np.stack([rxy * np.cos(phi), rxy * np.sin(phi), z], axis=1)


def propagate_to(mu: float, s0: np.ndarray, dv: np.ndarray, tau: np.ndarray, rtol: float) -> np.ndarray:
    """States (N, 6) after flying N trajectories from s0 + [0, dv_i] for their own tau_i (non-dimensional)."""
    y0 = np.repeat(s0[None, :], len(dv), axis=0)
    y0[:, 3:] += dv
    r = solve_ivp(rhs(mu, np.asarray(tau, float)), (0.0, 1.0), y0.ravel(), method="DOP853", rtol=rtol,
                  atol=rtol * 1e-3)
    if not r.success:
        raise RuntimeError(f"propagation failed: {r.message}")
    return r.y[:, -1].reshape(-1, 6)


def coarse(s0: np.ndarray, track: Track, u: Units, dirs: np.ndarray, mags_ms, tof_max_d: float,
           step_d: float = 0.5, rtol: float = 1e-9) -> pd.DataFrame:
    """The grid of departure impulses flown ``tof_max_d`` days: per trajectory the closest approach to the
    track (non-dimensional distance) with its flight time (days) and track epoch (TDB JD)."""
    mu = u.mu
    dv = np.concatenate([d * (m * 1e-3 / u.V) for m in mags_ms for d in [dirs]], axis=0)
    y0 = np.repeat(s0[None, :], len(dv), axis=0)
    y0[:, 3:] += dv
    tt = np.arange(step_d, tof_max_d + 1e-9, step_d) / u.T_d
    r = solve_ivp(rhs(mu), (0.0, tt[-1]), y0.ravel(), method="DOP853", t_eval=tt, rtol=rtol, atol=rtol * 1e-3)
    if not r.success:
        raise RuntimeError(f"coarse propagation failed: {r.message}")
    P = r.y.reshape(len(dv), 6, len(tt))[:, :3, :].transpose(0, 2, 1)      # (N, T, 3)
    dist, idx = track.tree.query(P.reshape(-1, 3))
    dist = dist.reshape(len(dv), len(tt))
    k = np.argmin(dist, axis=1)
    n = np.arange(len(dv))
    return pd.DataFrame({"dv_ms": np.linalg.norm(dv, axis=1) * u.V * 1e3, "dvx": dv[:, 0], "dvy": dv[:, 1],
                         "dvz": dv[:, 2], "dist_nd": dist[n, k], "tau_d": tt[k] * u.T_d,
                         "t_enc_jd": track.t[idx.reshape(len(dv), len(tt))[n, k]]})


def _constraint(mu: float, s0: np.ndarray, track: Track, x: np.ndarray, rtol: float, fd: float):
    """The flyby constraint c = r_sc(tau) - r_ast(t_enc) (n, 3) of the iterates x = (dv nd, tau nd, t_enc JD)
    (n, 5) and its Jacobian (n, 3, 5): finite differences in dv (three extra trajectories per iterate), the
    spacecraft velocity for tau, the track's rate (per day) for t_enc."""
    n = len(x)
    dv, tau, te = x[:, :3], x[:, 3], x[:, 4]
    pert = [dv] + [dv + fd * np.eye(3)[j] for j in range(3)]
    S = propagate_to(mu, s0, np.concatenate(pert), np.tile(tau, 4), rtol).reshape(4, n, 6)
    c = S[0, :, :3] - track(te)
    J = np.empty((n, 3, 5))
    for j in range(3):
        J[:, :, j] = (S[1 + j, :, :3] - S[0, :, :3]) / fd
    J[:, :, 3] = S[0, :, 3:]                       # d r / d tau (non-dimensional)
    J[:, :, 4] = -track.rate(te)                   # per day
    return c, J


class Sqp(NamedTuple):
    """The local solver's effort: SQP iterations, Newton steps of the feasibility restoration, the propagation's
    rtol and the finite-difference step of the constraint Jacobian (non-dimensional)."""

    iters: int = 60
    newton: int = 6
    rtol: float = 1e-11
    fd: float = 1e-7


class Search(NamedTuple):
    """One candidate's independent search: the coarse grid's unit directions (n, 3) and impulse magnitudes (m/s),
    the TOF limit (days), the dV ceiling (m/s), the local starts per candidate and the feasibility miss (km)."""

    dirs: np.ndarray
    mags_ms: list
    tof_max_d: float
    ceiling_ms: float
    n_starts: int
    miss_max_km: float


def local_solve(s0: np.ndarray, track: Track, u: Units, starts: pd.DataFrame, tof_max_d: float, sqp: Sqp = Sqp()):
    """The SQP of the module docstring from every start at once. Returns a DataFrame of the final iterates
    (dv nd, tau days, t_enc JD, miss km, |dv| m/s)."""
    mu, (iters, newton, rtol, fd) = u.mu, sqp
    x = np.column_stack([starts[["dvx", "dvy", "dvz"]].to_numpy(), starts["tau_d"].to_numpy() / u.T_d,
                         starts["t_enc_jd"].to_numpy()])
    n = len(x)
    tmax = tof_max_d / u.T_d
    for _ in range(iters):
        dv = x[:, :3]
        c, J = _constraint(mu, s0, track, x, rtol, fd)
        # min |dv|^2 subject to c + J delta = 0, with a small weight on tau and t_enc; KKT per start
        H = np.zeros((n, 5, 5))
        H[:, 0, 0] = H[:, 1, 1] = H[:, 2, 2] = 2.0
        H[:, 3, 3] = 1e-10
        H[:, 4, 4] = 1e-14
        g = np.zeros((n, 5))
        g[:, :3] = 2 * dv
        K = np.zeros((n, 8, 8))
        K[:, :5, :5] = H
        K[:, :5, 5:] = np.transpose(J, (0, 2, 1))
        K[:, 5:, :5] = J
        rhs_ = np.concatenate([-g, -c], axis=1)
        try:
            sol = np.linalg.solve(K, rhs_[:, :, None])[:, :, 0]
        except np.linalg.LinAlgError:
            sol = np.stack([np.linalg.lstsq(K[i], rhs_[i], rcond=None)[0] for i in range(n)])
        step = sol[:, :5]
        # damp: at most 20 m/s of impulse change, 10 days of flight or encounter time per iteration
        lim = np.maximum.reduce([np.linalg.norm(step[:, :3], axis=1) / (20e-3 / u.V),
                                 np.abs(step[:, 3]) / (10.0 / u.T_d), np.abs(step[:, 4]) / 10.0, np.ones(n)])
        x = x + step / lim[:, None]
        x[:, 3] = np.clip(x[:, 3], 1.0 / u.T_d, tmax)
        x[:, 4] = np.clip(x[:, 4], track.t[0], track.t[-1])
    # then Newton on the constraint alone (minimum-norm steps, scaled variables): closes the last kilometres
    # the damped SQP leaves without moving the impulse far from its optimum
    w = np.array([1.0, 1.0, 1.0, 1e-3, 1e-4])
    for _ in range(newton):
        c, J = _constraint(mu, s0, track, x, rtol, fd)
        Js = J * w[None, None, :]
        step = -np.einsum("nij,nj->ni", np.linalg.pinv(Js), c) * w[None, :]
        x = x + step
        x[:, 3] = np.clip(x[:, 3], 1.0 / u.T_d, tmax)
        x[:, 4] = np.clip(x[:, 4], track.t[0], track.t[-1])
    dv, tau, te = x[:, :3], x[:, 3], x[:, 4]
    S = propagate_to(mu, s0, dv, tau, 1e-12)
    miss = np.linalg.norm(S[:, :3] - track(te), axis=1) * u.L
    return pd.DataFrame({"dv_ms": np.linalg.norm(dv, axis=1) * u.V * 1e3, "tof_days": tau * u.T_d,
                         "t_enc_jd": te, "miss_km": miss,
                         "dv1_syn_x_ms": dv[:, 0] * u.V * 1e3, "dv1_syn_y_ms": dv[:, 1] * u.V * 1e3,
                         "dv1_syn_z_ms": dv[:, 2] * u.V * 1e3})


def solve_candidate(s0: np.ndarray, track: Track, u: Units, search: Search) -> dict:
    """The cheapest feasible single-impulse flyby of one candidate (or the closest miss when none)."""
    tof_max_d, ceiling_ms, n_starts, miss_max_km = search.tof_max_d, search.ceiling_ms, search.n_starts, search.miss_max_km
    g = coarse(s0, track, u, search.dirs, search.mags_ms, tof_max_d)
    # starts: the closest approaches overall and the closest per impulse magnitude (diversity)
    best = pd.concat([g.nsmallest(n_starts, "dist_nd"),
                      g.loc[g.groupby(g["dv_ms"].round(3))["dist_nd"].idxmin()]]).drop_duplicates()
    sol = local_solve(s0, track, u, best, tof_max_d)
    ok = sol[(sol["miss_km"] < miss_max_km) & (sol["dv_ms"] <= ceiling_ms) & (sol["tof_days"] <= tof_max_d + 1e-9)]
    out = {"coarse_min_dist_km": float(g["dist_nd"].min() * u.L), "n_starts": len(best),
           "n_converged": int((sol["miss_km"] < miss_max_km).sum())}
    keys = ("dv_ms", "tof_days", "t_enc_jd", "miss_km", "dv1_syn_x_ms", "dv1_syn_y_ms", "dv1_syn_z_ms")
    if len(ok):
        r = ok.loc[ok["dv_ms"].idxmin()]
        out.update(feasible=True, **{k: float(r[k]) for k in keys})
    else:
        conv = sol[sol["miss_km"] < miss_max_km]
        r = conv.loc[conv["dv_ms"].idxmin()] if len(conv) else sol.loc[sol["miss_km"].idxmin()]
        out.update(feasible=False, **{k: float(r[k]) for k in keys})
    return out


def eph_blocks(eph: pd.DataFrame, key) -> pd.DataFrame:
    return eph[(eph["designation"] == key[0]) & (eph["ca_tdb_jd"] == key[1])]


def stage_model_miss(dep_row: pd.Series, r: dict, u: Units, block: pd.DataFrame, mu: float) -> float:
    """The bridge back to the stage: the independent solution flown by the stage's own re-propagation
    (``flyby_problem.reprop_miss_cr3bp``) against the stage's own synodic track and interpolation
    (``FlybyProblem.cr3bp(...).target``): its miss (km). Small means the trajectory exists in the stage's model,
    so a stage verdict of 'infeasible' on it is a miss of the stage's search, not a difference of models."""
    pr = FlybyProblem.cr3bp(dep_row, block, mu, u.L)
    dv = np.array([r["dv1_syn_x_ms"], r["dv1_syn_y_ms"], r["dv1_syn_z_ms"]]) * pr.dv_unit
    two = "dv2_syn_x_ms" in r        # a two-impulse design (independent_two_impulse): dv2 at t_dv2_days
    dv2 = np.array([r[f"dv2_syn_{a}_ms"] for a in "xyz"]) * pr.dv_unit if two else np.zeros(3)
    t2 = pr.days(r["t_dv2_days"]) if two else 0.0
    P, _ = pr.target(r["t_enc_jd"])
    _, miss = reprop_miss_cr3bp(pr.s0, dv, t2, dv2, pr.days(r["tof_days"]), mu, P)
    return miss * pr.L


def run_inputs(results, who: str):
    """(impulsive CR3BP rows, departures indexed by (lpoint, departure_index), ephemerides) of a finished run's
    ``results`` folder, or None (after naming what is missing) when an input is absent; ``who`` names the
    diagnosis in that message."""
    need = [locate(results, "impulsive_cr3bp"), locate(results, "departures"), locate(results, "ephemerides")]
    if missing(who, need, "impulsive"):
        return None
    return (read_parquet(need[0]), read_parquet(need[1]).set_index(["lpoint", "departure_index"]),
            read_parquet(need[2]))


# the study's (designation, L-point) pairs issue 33 found missing from the stage's reachable set
DEFAULT_PAIRS = ("2010 XC15:L1", "1999 AN10:L1", "2005 WD:L2", "2015 BK509:L2", "2004 UE:L2", "2012 EY11:L2",
                 "2011 LJ19:L2")
DEFAULT_SAMPLE = 100              # seeded infeasible candidates of other asteroids
DEFAULT_FEASIBLE_ASTEROIDS = 5    # asteroids with a feasible row whose every candidate is searched
DEFAULT_SEED = 20261221


def pick(cr: pd.DataFrame, pairs, n_infeasible: int, feasible_asteroids: int, seed: int) -> pd.DataFrame:
    """The candidates of issue 33: every candidate of the named (designation, L-point) pairs, every candidate
    of ``feasible_asteroids`` asteroids with a feasible row (seeded choice) and ``n_infeasible`` seeded
    infeasible candidates of other asteroids."""
    rng = np.random.default_rng(seed)
    key = list(PLAN_KEYS)
    parts = []
    for p in pairs:
        des, lp = p.rsplit(":", 1)
        parts.append(cr[cr["designation"].str.contains(des, regex=False) & (cr["lpoint"] == lp)].assign(why=f"pair {p}"))
    feas = sorted(cr.loc[cr["feasible"].astype(bool), "designation"].unique())
    chosen = list(rng.choice(feas, size=min(feasible_asteroids, len(feas)), replace=False)) if feas else []
    parts.append(cr[cr["designation"].isin(chosen)].assign(why="feasible asteroid"))
    taken = pd.concat(parts)[key] if parts else pd.DataFrame(columns=key)
    rest = cr[~cr["feasible"].astype(bool) & ~cr["designation"].isin(chosen)]
    rest = rest.merge(taken.assign(_t=1), on=key, how="left")
    rest = rest[rest["_t"].isna()].drop(columns="_t")
    k = min(n_infeasible, len(rest))
    parts.append(rest.iloc[np.sort(rng.choice(len(rest), size=k, replace=False))].assign(why="infeasible sample"))
    return pd.concat(parts).drop_duplicates(key).reset_index(drop=True)


def main(argv=None) -> int:
    from threadpoolctl import threadpool_limits

    ap = parser(__doc__)
    ap.add_argument("--pairs", nargs="*", default=list(DEFAULT_PAIRS),
                    help="(designation:L-point) pairs whose every candidate is searched (default: issue 33's seven)")
    ap.add_argument("--sample", type=int, default=DEFAULT_SAMPLE, help="seeded infeasible candidates of other asteroids")
    ap.add_argument("--feasible-asteroids", type=int, default=DEFAULT_FEASIBLE_ASTEROIDS,
                    help="asteroids with a feasible row, all candidates")
    ap.add_argument("--seed", type=int, default=DEFAULT_SEED)
    ap.add_argument("--directions", type=int, default=400)
    ap.add_argument("--magnitudes", type=float, nargs="+", default=[1, 3, 6, 10, 15, 20, 30, 40, 55, 70, 85, 100],
                    help="impulse grid (m/s)")
    ap.add_argument("--starts", type=int, default=16, help="closest coarse trajectories refined per candidate")
    ap.add_argument("--ceiling-ms", type=float, default=100.0)
    ap.add_argument("--tof-max-days", type=float, default=150.0)
    ap.add_argument("--miss-max-km", type=float, default=1.0)
    ap.add_argument("--limit", type=int, default=None, help="only the first N candidates (a quick look)")
    ap.add_argument("--out", type=Path, default=None, help="CSV of one row per candidate")
    a = ap.parse_args(argv)
    inputs = run_inputs(a.results, "independent_search")
    if inputs is None:
        return 2
    cr, dep, eph = inputs
    cands = pick(cr, a.pairs, a.sample, a.feasible_asteroids, a.seed)
    if a.limit:
        cands = cands.head(a.limit)
    u = Units(GM_SUN, GM_EMB)
    mu_stage = float(load_config(a.config)["cr3bp"]["mu"])     # the stage's mu (the run's configuration)
    dirs = fibonacci_sphere(a.directions)
    tracks: dict = {}
    rows = []
    t_all = time.perf_counter()
    with threadpool_limits(1):
        for i, c in cands.iterrows():
            key = (c["designation"], float(c["ca_tdb_jd"]))
            if key not in tracks:
                tracks[key] = track_of(eph, key, u)
            s0 = dep.loc[(c["lpoint"], int(c["departure_index"])), DEP].to_numpy(dtype=float)
            t0 = time.perf_counter()
            r = solve_candidate(s0, tracks[key], u, Search(dirs, a.magnitudes, a.tof_max_days, a.ceiling_ms, a.starts,
                                                           a.miss_max_km))
            if r["feasible"]:
                r["stage_model_miss_km"] = stage_model_miss(dep.loc[(c["lpoint"], int(c["departure_index"]))], r, u,
                                                            eph_blocks(eph, key), mu_stage)
            stage_ok = bool(c["feasible"]) or bool(c.get("ceiling_feasible", False))
            row = {"designation": c["designation"], "ca_tdb_jd": c["ca_tdb_jd"], "lpoint": c["lpoint"],
                   "departure_index": int(c["departure_index"]), "why": c["why"],
                   "stage_feasible": bool(c["feasible"]), "stage_ceiling_feasible": stage_ok,
                   "stage_dv_ms": float(c["dv_total_ms"]) if stage_ok else np.nan,
                   "stage_n_impulses": float(c["n_impulses"]) if stage_ok else np.nan,
                   "stage_reason": c["reason"], **{f"ind_{k}": v for k, v in r.items()}, "wall_s": time.perf_counter() - t0}
            rows.append(row)
            print(f"[{len(rows)}/{len(cands)} {time.perf_counter() - t_all:.0f} s] {c['designation']} {c['lpoint']} "
                  f"dep {int(c['departure_index'])} ({c['why']}): stage "
                  f"{'%.2f m/s (%d imp.)' % (row['stage_dv_ms'], row['stage_n_impulses']) if stage_ok else 'infeasible'}"
                  f"; independent {'%.2f m/s, %.1f d (flown by the stage: miss %.3f km)' % (r['dv_ms'], r['tof_days'], r['stage_model_miss_km']) if r['feasible'] else ('none within the limits (cheapest converged %.1f m/s, %.1f d)' % (r['dv_ms'], r['tof_days']) if r['miss_km'] < a.miss_max_km else 'none (closest %.0f km)' % r['miss_km'])}",
                  flush=True)
    d = pd.DataFrame(rows)
    if a.out:
        d.to_csv(a.out, index=False)
    summarize(d, a.ceiling_ms)
    return 0


def summarize(d: pd.DataFrame, ceiling_ms: float, budget_ms: float = 80.0) -> None:
    st, ind = d["stage_ceiling_feasible"], d["ind_feasible"].astype(bool)
    print(f"\n{len(d)} candidates; stage feasible (to its {ceiling_ms:g}-m/s ceiling) {int(st.sum())}, independent "
          f"single-impulse search feasible {int(ind.sum())}")
    new = ind & ~st
    print(f"found by the independent search and not by the stage: {int(new.sum())}"
          + (f" ({int((new & (d['ind_dv_ms'] <= budget_ms)).sum())} within {budget_ms:g} m/s; flown by the stage's own "
             f"propagation and track they miss by at most {d.loc[new, 'ind_stage_model_miss_km'].max():.3f} km)"
             if new.any() else ""))
    lost = st & ~ind
    print(f"found by the stage and not by the independent single-impulse search: {int(lost.sum())} "
          f"(of them {int((lost & (d['stage_n_impulses'] == 2)).sum())} two-impulse designs)")
    both = st & ind
    if both.any():
        one = both & (d["stage_n_impulses"] == 1)
        gap = (d.loc[one, "stage_dv_ms"] - d.loc[one, "ind_dv_ms"])
        if len(gap):
            print(f"single-impulse rows feasible in both ({int(one.sum())}): stage - independent dV median "
                  f"{gap.median():+.2f} m/s, p95 {gap.quantile(0.95):+.2f}, max {gap.max():+.2f}, min {gap.min():+.2f}; "
                  f"independent cheaper by > 0.5 m/s in {int((gap > 0.5).sum())}")
    for p, g in d[d["why"].str.startswith("pair")].groupby("why"):
        best = g[g["ind_feasible"].astype(bool)]
        print(f"  {p}: {len(g)} candidates, stage feasible {int(g['stage_ceiling_feasible'].sum())}, independent "
              + (f"feasible {len(best)} (cheapest {best['ind_dv_ms'].min():.2f} m/s)" if len(best)
                 else f"none (closest miss {g['ind_miss_km'].min():.0f} km, coarse {g['ind_coarse_min_dist_km'].min():.0f} km)"))


if __name__ == "__main__":
    raise SystemExit(main())
