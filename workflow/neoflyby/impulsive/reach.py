"""Reachable-set screen of the impulsive CR3BP search: skip a candidate the spacecraft cannot reach.

The search of :mod:`.search` spends about 2.7 s (2 cores, 2019 catalogue) on
every candidate the pruning step lets through, and about nine in ten of them
end without any converged trajectory. Whether a candidate can be feasible at
all is a question about the departure point alone: the CR3BP is autonomous
and the departure epoch free (01 section 4.1), so a flyby exists only if the
asteroid's synodic track passes through the region W that the spacecraft can
occupy at some time t <= TOF_max after one or two impulses of total
|dv1| + |dv2| <= dv_max. This module samples W, once per departure point:

* the *cloud*: ``n_traj`` trajectories from the departure state, half with
  one impulse (|dv1| = dv_max u^(1/3), so uniform over the ball of impulses;
  uniform direction) and half with two (total T = dv_max u^(1/3) split
  uniformly between them, t_dv2 uniform over the GA's range 0.02-0.98
  TOF_max, uniform directions), each sampled at ``n_t`` equally spaced times
  over [0, TOF_max] (synodic, non-dimensional; km below);
* the *gap*: an independent cloud of ``n_check`` trajectories from the same
  distribution, and the largest distance of any of its points from the
  cloud - how far a point of W can lie from the sampled cloud;

and for a candidate the *reach distance* d, the smallest distance between
its asteroid track (cubic Hermite, sampled at no more than ``spacing``
apart) and the cloud. If the track met W at a point w, d <= |w - cloud|, so
d > gap means, up to the sampling of the gap, that the track does not meet
W: the candidate is screened when d > ``factor`` x gap (``factor`` > 1 is
the margin for that sampling). A screened candidate gets an infeasible row
with the reason and both distances; nothing else about the search changes.

This is a statistical bound, not a proof: the gap is the largest of
``n_check`` x ``n_t`` sampled points, not the supremum over W, and the
distribution of distances from the cloud has a heavy tail (trajectories that
swing by the Earth are thrown far and are rarely drawn). On the 2019
catalogue with a 1,000-trajectory cloud and a 300-trajectory check, points of
10,000 further trajectories lay up to 2.1 gaps from the cloud on three
departure points; with the configured 4,000 / 1,000, 10,000 further
trajectories on each of the 18 departure points lay within 1.6 gaps on 13,
within 2.2-2.8 gaps on 3, and up to 3.39 (L1 6) and 5.64 gaps (L2 1) on two,
where 5e-6 and 1.6e-5 of their points are beyond 3 gaps. So the screen can
skip a candidate whose track meets W only in such a rarely drawn filament.
What it skips in practice is measured, not derived: a full run without the
screen found no feasible row among the 1,267 candidates it skips (the
largest reach ratio of a feasible row is 0.32), and the wide search of
``neoflyby.diagnostics.search_completeness --screened`` finds none either.
Set ``factor`` higher (6: 1,033 skipped instead of 1,267, about 5 min more
of the stage on 2 cores) or ``screen: false`` to trade time for that risk.
``neoflyby.diagnostics.reach_screen --tail N`` measures the tail of a run.

The trajectories are sampled every TOF_max / (n_t - 1) (0.5 d at 301): a
spacecraft at 1 km/s in the synodic frame moves about 22,000 km in half a
step, well inside a gap of 98,000-340,000 km, and the check samples the same
times, so that part of the discretisation is inside the gap too.
``neoflyby.diagnostics.reach_screen`` prints the ratios of the feasible rows
of a finished run.

Units: model units (CR3BP synodic, non-dimensional) inside; the tables carry
km (``length_unit_km`` per unit). Deterministic: the draws come from
``seed`` and the departure key.
"""

from __future__ import annotations

import hashlib
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np
from numba import njit
from scipy.spatial import cKDTree

from ..dynamics import dop853, models
from ..interpolation import hermite_many


def departure_seed(base: int, lpoint: str, departure_index: int, stream: str) -> int:
    """Seed of one departure point's cloud (``stream`` 'cloud' or 'check') from the configured base seed."""
    h = hashlib.sha256(f"{base}|reach|{stream}|{lpoint}|{int(departure_index)}".encode()).hexdigest()
    return int(h[:8], 16)


def draw_impulses(n: int, dv_max: float, tof_max: float, rng: np.random.Generator):
    """Impulses of ``n`` trajectories (model velocity units; ``dv_max`` in them): (dv1 (n, 3), t2 (n,), dv2 (n, 3)),
    the even rows one-impulse (dv2 = 0, t2 = 0), the odd rows two-impulse; see the module docstring."""
    def unit(k):
        u = rng.normal(size=(k, 3))
        return u / np.linalg.norm(u, axis=1)[:, None]

    total = dv_max * rng.uniform(size=n) ** (1.0 / 3.0)
    share = np.where(np.arange(n) % 2 == 0, 1.0, rng.uniform(size=n))
    dv1 = unit(n) * (total * share)[:, None]
    dv2 = unit(n) * (total * (1.0 - share))[:, None]
    t2 = np.where(np.arange(n) % 2 == 0, 0.0, rng.uniform(0.02, 0.98, size=n) * tof_max)
    return dv1, t2, dv2


@njit(cache=True, nogil=True)
def cloud_positions(model, ctx, s0, dv1, t2, dv2, grid, rtol, atol):
    """Positions (n * grid.size, 3) of the trajectories from ``s0`` with impulses dv1 at grid[0], dv2 at t2 (when
    grid[0] < t2 < grid[-1] and dv2 != 0), sampled at ``grid``; model units. Rows of a trajectory whose
    propagation failed are NaN."""
    n = dv1.shape[0]
    m = grid.size
    out = np.full((n * m, 3), np.nan)
    hmax = abs(grid[m - 1] - grid[0])
    for k in range(n):
        y = s0.copy()
        y[3:6] += dv1[k]
        two = (dv2[k, 0] != 0.0 or dv2[k, 1] != 0.0 or dv2[k, 2] != 0.0) and grid[0] < t2[k] < grid[m - 1]
        if two:
            k2 = 0
            while k2 < m and grid[k2] < t2[k]:
                k2 += 1
            Ya, _, sa = dop853.propagate_grid(model, ctx, grid[0], y, grid[:k2].copy(), rtol, atol, hmax, 1_000_000)
            ya, _, sb = dop853.propagate(model, ctx, grid[0], y, t2[k], rtol, atol, hmax, 1_000_000)
            ya[3:6] += dv2[k]
            Yb, _, sc = dop853.propagate_grid(model, ctx, t2[k], ya, grid[k2:].copy(), rtol, atol, hmax, 1_000_000)
            if sa != 0 or sb != 0 or sc != 0:
                continue
            for i in range(k2):
                out[k * m + i] = Ya[i, :3]
            for i in range(m - k2):
                out[k * m + k2 + i] = Yb[i, :3]
        else:
            Y, _, st = dop853.propagate_grid(model, ctx, grid[0], y, grid, rtol, atol, hmax, 1_000_000)
            if st != 0:
                continue
            for i in range(m):
                out[k * m + i] = Y[i, :3]
    return out


@dataclass(frozen=True)
class Cloud:
    """The size of a reach cloud: ``n_traj`` sampled trajectories, ``n_check`` more for the gap, ``n_t`` epochs
    per trajectory, the seeds of the two draws, the propagation's ``rtol``."""

    n_traj: int
    n_check: int
    n_t: int
    seed_cloud: int
    seed_check: int
    rtol: float = 1e-10


class Reach:
    """The sampled reachable region of one departure point (CR3BP, model units) and its gap.

    ``s0``: departure state (synodic, non-dimensional); ``mu``: CR3BP mass parameter; ``dv_max``: impulse
    budget (model velocity units); ``tof_max``: TOF limit (model time units); ``cloud``: its sizes and seeds
    (:class:`Cloud`); ``threads``: propagation threads (the points do not depend on them).
    """

    def __init__(self, s0, mu: float, dv_max: float, tof_max: float, cloud: Cloud, threads: int = 1):
        n_traj, n_check, n_t, rtol = cloud.n_traj, cloud.n_check, cloud.n_t, cloud.rtol
        ctx = models.make_ctx(params=[mu])
        grid = np.linspace(0.0, tof_max, int(n_t))
        atol = np.full(6, 1e-12)
        s0 = np.asarray(s0, dtype=float)
        self.threads = max(1, int(threads))

        def sample(n, seed):
            # the draws first (one stream per seed), then the propagations in ``threads`` chunks (the compiled
            # kernel releases the GIL): the same points whatever the thread count
            dv1, t2, dv2 = draw_impulses(int(n), dv_max, tof_max, np.random.default_rng(seed))
            cuts = np.linspace(0, int(n), self.threads + 1).round().astype(int)
            with ThreadPoolExecutor(self.threads) as ex:
                parts = list(ex.map(lambda ab: cloud_positions(models.CR3BP, ctx, s0, dv1[ab[0]:ab[1]], t2[ab[0]:ab[1]],
                                                               dv2[ab[0]:ab[1]], grid, rtol, atol),
                                    zip(cuts[:-1], cuts[1:])))
            P = np.vstack(parts)
            return P[np.all(np.isfinite(P), axis=1)]

        self.points = sample(n_traj, cloud.seed_cloud)
        if len(self.points) == 0:
            raise ValueError("reach screen: no trajectory of the cloud could be propagated")
        self.tree = cKDTree(self.points)
        check = sample(n_check, cloud.seed_check)
        self.gap = float(self.tree.query(check, k=1, workers=self.threads)[0].max()) if len(check) else np.inf

    def distance(self, ast_t, ast_X, ast_V, spacing: float) -> float:
        """A lower bound (model length units) of the distance between the cloud and the asteroid track (samples
        ``ast_t``, ``ast_X``, ``ast_V`` per track-time unit, cubic Hermite in between).

        The track's samples are measured first; an interval between samples k and k+1 can hold a closer
        point only if min(d_k, d_k+1) - l_k / 2 is below the closest sample (l_k: the arc's length, estimated
        as the larger of the chord and the interval times either end's speed), and only those intervals are
        evaluated at points at most ``spacing`` apart. Returned: the smallest distance found minus
        ``spacing`` / 2 (a track point lies within half a spacing of an evaluated one)."""
        ast_t = np.asarray(ast_t, dtype=float)
        # samples beyond ``far`` come back as inf at a fraction of a full search; ``far`` bounds them below
        far = 50.0 * self.gap
        d = self.tree.query(ast_X, k=1, distance_upper_bound=far, workers=self.threads)[0]
        if not np.isfinite(d).any():
            d = self.tree.query(ast_X, k=1, workers=self.threads)[0]
        d = np.minimum(d, far)
        best = float(d.min())
        h = np.diff(ast_t)
        arc = np.maximum.reduce([np.linalg.norm(np.diff(ast_X, axis=0), axis=1),
                                 h * np.linalg.norm(ast_V[:-1], axis=1), h * np.linalg.norm(ast_V[1:], axis=1)])
        low = np.minimum(d[:-1], d[1:]) - 0.5 * arc
        ks = np.flatnonzero(low < best)
        if ks.size:
            n_sub = np.maximum(2, np.ceil(arc[ks] / spacing).astype(int))
            tq = np.concatenate([ast_t[k] + h[k] * np.arange(1, n) / n for k, n in zip(ks, n_sub)])
            P = hermite_many(ast_t, ast_X, ast_V, tq, derivative=False)
            best = min(best, float(self.tree.query(P, k=1, distance_upper_bound=best)[0].min()))
        return max(0.0, best - 0.5 * spacing)
