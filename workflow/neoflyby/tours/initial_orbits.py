"""The grid of heliocentric initial orbits (IOs) and its MOID census (study 03 §3.1).

An IO is a coplanar (i = 0, ecliptic J2000) solar orbit given by perihelion
and aphelion distances ``rp_au <= ra_au`` on a regular grid and, when it is
not circular, an argument of perihelion ``argp_deg`` on a regular grid (the
node is put at 0, so ``argp_deg`` is the longitude of perihelion). A circular
IO has one row (argp 0): its MOID does not depend on the angle, and counting
it 72 times would only repeat one number (the study's 3240 counts the
circular ones per angle too; with the angle dropped the default grid has
9 + 36 * 72 = 2601 orbits).

The MOID of every catalogue asteroid against every IO comes from
:func:`neoflyby.moid.moid_pair` (the pruning stage's code). Most pairs can
be ruled out rigorously without it: every IO of one (rp, ra) pair lies in
the planar annulus S = {z = 0, rp <= rho <= ra}, and the distance from an
asteroid orbit to S,

    d_S = min over the orbit of sqrt(z^2 + (rho - clip(rho, rp, ra))^2),

is a lower bound of its MOID with every IO of that pair. ``d_S`` is taken
on a grid of eccentric anomaly and lowered by the largest distance an orbit
point can be from the nearest grid point (a * dE / 2, since |dr/dE| <= a),
so the bound stays a bound.

The pairs the annulus keeps are then bounded per orbit
(:func:`orbit_lower_bound`): only asteroid grid points G with |z_G| <= T + h
(T the threshold, h = a dE / 2 the grid error) can be within T of a planar
orbit; for such a point at (rho, phi, z) and the IO's polar curve
r(theta) = p / (1 + e cos(theta - omega)),

    |G - Q(theta)|^2 = z^2 + (rho - r)^2 + 4 rho r sin^2(dtheta / 2),

so a curve point more than delta away in angle is at least
2 min(rho, rp) sin(delta / 2) away, and one within delta at least
|rho - r(phi)| - delta max|dr/dtheta| (max|dr/dtheta| = e ra^2 / p). With
delta chosen so that the first is 1.5 (T + h) the bound is one cosine per
point and orbit. Pairs with either bound above the threshold are not
computed (their MOID is not needed for a count below the threshold); the
artifact says how many were computed. The bounds only decide which pairs are
computed: every MOID that is computed is the exact one, so the counts are
those of computing every pair (tested).

Inputs: elements in au and degrees, ecliptic J2000. Outputs in au.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit, prange

from ..moid import moid_pair

N_BOUND_GRID = 4096


class IOGrid(NamedTuple):
    """The initial orbits of the census (03 section 3.1), one entry per orbit: perihelion and aphelion radii
    (au), argument of perihelion (deg; i = node = 0, ecliptic J2000), semi-major axis (au), eccentricity."""

    rp_au: np.ndarray
    ra_au: np.ndarray
    argp_deg: np.ndarray
    a_au: np.ndarray
    e: np.ndarray


def grid(r_min_au: float, r_max_au: float, r_step_au: float, argp_step_deg: float) -> IOGrid:
    """IO grid (:class:`IOGrid`): arrays rp_au, ra_au, argp_deg, a_au, e (circular orbits once, argp 0)."""
    n = int(round((r_max_au - r_min_au) / r_step_au)) + 1
    if n < 1 or abs(r_min_au + (n - 1) * r_step_au - r_max_au) > 1e-9:
        raise ValueError(f"tours.initial_orbits: ({r_min_au}, {r_max_au}) is not a whole number of {r_step_au} au steps")
    radii = np.round(r_min_au + r_step_au * np.arange(n), 10)
    n_w = int(round(360.0 / argp_step_deg))
    if n_w < 1 or abs(n_w * argp_step_deg - 360.0) > 1e-9:
        raise ValueError(f"tours.initial_orbits.argp_step_deg: {argp_step_deg} does not divide 360")
    argps = argp_step_deg * np.arange(n_w)
    rows = []
    for i, rp in enumerate(radii):
        for ra in radii[i:]:
            for w in ([0.0] if ra == rp else argps):
                rows.append((rp, ra, w))
    g = np.array(rows, dtype=float)
    rp, ra, w = g[:, 0], g[:, 1], g[:, 2]
    return IOGrid(rp, ra, w, 0.5 * (rp + ra), (ra - rp) / (ra + rp))


@njit(cache=True)
def _axes(inc, node, peri):
    """Perifocal unit vectors P (to perihelion) and Q of an orbit, ecliptic components (radians in)."""
    cO, sO, cw, sw, ci, si = np.cos(node), np.sin(node), np.cos(peri), np.sin(peri), np.cos(inc), np.sin(inc)
    return (cO * cw - sO * sw * ci, sO * cw + cO * sw * ci, sw * si,
            -cO * sw - sO * cw * ci, -sO * sw + cO * cw * ci, cw * si)


@njit(cache=True, parallel=True)
def annulus_lower_bound(el_ast, rp, ra, n_grid):
    """Lower bound (au) of the MOID between each asteroid and every IO of each (rp, ra).

    el_ast: (n, 5) a_au, e, i, node, peri (radians). rp, ra: (m,) au.
    Returns (n, m).
    """
    n = el_ast.shape[0]
    m = rp.size
    out = np.empty((n, m))
    dE = 2.0 * np.pi / n_grid
    for k in prange(n):
        a, e, inc, node, peri = el_ast[k, 0], el_ast[k, 1], el_ast[k, 2], el_ast[k, 3], el_ast[k, 4]
        P0, P1, P2, Q0, Q1, Q2 = _axes(inc, node, peri)
        b = a * np.sqrt(1.0 - e * e)
        best = np.full(m, np.inf)
        for j in range(n_grid):
            E = j * dE
            xp = a * (np.cos(E) - e)
            yp = b * np.sin(E)
            x = xp * P0 + yp * Q0
            y = xp * P1 + yp * Q1
            z = xp * P2 + yp * Q2
            rho = np.sqrt(x * x + y * y)
            for c in range(m):
                dr = 0.0
                if rho < rp[c]:
                    dr = rp[c] - rho
                elif rho > ra[c]:
                    dr = rho - ra[c]
                d = np.sqrt(z * z + dr * dr)
                if d < best[c]:
                    best[c] = d
        for c in range(m):
            out[k, c] = best[c] - 0.5 * a * dE
    return out


@njit(cache=True, parallel=True)
def orbit_lower_bound(el_io, el_ast, need, threshold_au, n_grid):
    """Lower bound (au) of the MOID of IO i and asteroid j where need[i, j] (+inf elsewhere).

    The scan of a pair stops at the first grid point whose bound is at or below ``threshold_au``: the pair
    must be computed then, and the value returned only says "at or below the threshold". A value above
    the threshold is a full scan and a lower bound of the MOID.

    el_io: (m, 5) a_au, e, i (= 0), node (= 0), argp (radians). el_ast: (n, 5) a_au, e, i, node, peri
    (radians). need: (m, n) bool. Returns (m, n) au.
    """
    na, nb = el_io.shape[0], el_ast.shape[0]
    out = np.full((na, nb), np.inf)
    dE = 2.0 * np.pi / n_grid
    rp_min = np.inf
    for i in range(na):
        rp_min = min(rp_min, el_io[i, 0] * (1.0 - el_io[i, 1]))
    for k in prange(nb):
        a, e, inc, node, peri = el_ast[k, 0], el_ast[k, 1], el_ast[k, 2], el_ast[k, 3], el_ast[k, 4]
        P0, P1, P2, Q0, Q1, Q2 = _axes(inc, node, peri)
        b = a * np.sqrt(1.0 - e * e)
        h = 0.5 * a * dE
        s = threshold_au + h
        sp = 1.5 * s
        z2 = np.empty(n_grid)
        rho = np.empty(n_grid)
        phi = np.empty(n_grid)
        delta = np.empty(n_grid)
        nk = 0
        far = np.inf                    # smallest |z| of the points left out: they are at least that far
        for j in range(n_grid):
            E = j * dE
            xp = a * (np.cos(E) - e)
            yp = b * np.sin(E)
            z = xp * P2 + yp * Q2
            if abs(z) > s:
                far = min(far, abs(z))
                continue
            x = xp * P0 + yp * Q0
            y = xp * P1 + yp * Q1
            z2[nk] = z * z
            rho[nk] = np.sqrt(x * x + y * y)
            phi[nk] = np.arctan2(y, x)
            m = min(rho[nk], rp_min)    # min(rho, rp) >= this for every IO: delta only grows, still a bound
            delta[nk] = 2.0 * np.arcsin(sp / (2.0 * m)) if 2.0 * m > sp else -1.0
            nk += 1
        for i in range(na):
            if not need[i, k]:
                continue
            ai, ei, wi = el_io[i, 0], el_io[i, 1], el_io[i, 4]
            p = ai * (1.0 - ei * ei)
            rp = ai * (1.0 - ei)
            ra = ai * (1.0 + ei)
            K = ei * ra * ra / p
            best = far - h
            for q in range(nk):
                r_ = rho[q]
                lp = 0.0
                if r_ < rp:
                    lp = rp - r_
                elif r_ > ra:
                    lp = r_ - ra
                if lp < sp and delta[q] > 0.0:
                    inner = abs(r_ - p / (1.0 + ei * np.cos(phi[q] - wi))) - delta[q] * K
                    lp = max(lp, min(sp, inner))
                d = np.sqrt(z2[q] + lp * lp) - h
                if d < best:
                    best = d
                    if best <= threshold_au:
                        break
            out[i, k] = best
    return out


@njit(cache=True, parallel=True)
def moid_where(el_io, el_ast, need, n_grid):
    """MOID (au) of IO i and asteroid j where need[i, j]; NaN elsewhere. Radians in."""
    na = el_io.shape[0]
    nb = el_ast.shape[0]
    out = np.full((na, nb), np.nan)
    for i in prange(na):
        for j in range(nb):
            if need[i, j]:
                d, u, f = moid_pair(el_io[i, 0], el_io[i, 1], el_io[i, 2], el_io[i, 3], el_io[i, 4],
                                    el_ast[j, 0], el_ast[j, 1], el_ast[j, 2], el_ast[j, 3], el_ast[j, 4], n_grid)
                out[i, j] = d
    return out


def census(io: IOGrid, ast_el_deg: np.ndarray, threshold_au: float, n_grid: int, use_bound: bool = True,
           progress=None, n_chunks: int = 20, orbit_bound: bool = True):
    """MOID census of the IO grid ``io`` (:class:`IOGrid`) against asteroids.

    ast_el_deg: (n, 5) a_au, e, i_deg, node_deg, peri_deg (ecliptic J2000). The asteroids are processed in
    ``n_chunks`` chunks; ``progress(k)`` is called after each with the number of asteroids done (results do
    not depend on the chunking). ``use_bound`` False computes every pair; ``orbit_bound`` False keeps the
    annulus bound alone (for benchmarks).
    Returns (moid_au (m, n) with NaN for pairs the bounds excluded, n_computed).
    """
    rp, ra, argp_deg, a_au, e = io
    m = rp.size
    el_io = np.ascontiguousarray(np.column_stack([a_au, e, np.zeros(m), np.zeros(m), np.deg2rad(argp_deg)]))
    el_ast = np.ascontiguousarray(np.column_stack([ast_el_deg[:, :2], np.deg2rad(ast_el_deg[:, 2:5])]))
    pairs, inv = np.unique(np.column_stack([rp, ra]), axis=0, return_inverse=True)
    inv = inv.ravel()
    D = np.full((m, el_ast.shape[0]), np.nan)
    n_computed = 0
    for idx in np.array_split(np.arange(el_ast.shape[0]), max(1, min(n_chunks, el_ast.shape[0]))):
        el_k = np.ascontiguousarray(el_ast[idx])
        if use_bound:
            lb = annulus_lower_bound(el_k, np.ascontiguousarray(pairs[:, 0]), np.ascontiguousarray(pairs[:, 1]),
                                     N_BOUND_GRID)
            need = np.ascontiguousarray((lb <= threshold_au).T[inv])
            if orbit_bound:
                need &= orbit_lower_bound(el_io, el_k, need, threshold_au, N_BOUND_GRID) <= threshold_au
        else:
            need = np.ones((m, idx.size), dtype=np.bool_)
        D[:, idx] = moid_where(el_io, el_k, need, n_grid)
        n_computed += int(need.sum())
        if progress is not None:
            progress(idx.size)
    return D, n_computed


def top_pairs(rp, ra, below: np.ndarray, n_top: int):
    """Rank the (rp, ra) pairs by their most populated orbit (asteroids below the threshold, best argp).

    The study keeps the pairs whose orbits count more than 3000 asteroids (its Fig. 6 is per orbit); the
    per-orbit maximum is that count. The union over all argp (asteroids below the threshold from at least
    one orbit of the pair) is returned too: it grows with the width of the annulus rather than with how
    many asteroids one spacecraft orbit can meet, so it is reported, not ranked on.
    below: (m, n) bool. Returns (rank per IO row: 1 = most populated, n_union per IO row).
    """
    key = np.column_stack([rp, ra])
    pairs, inv = np.unique(key, axis=0, return_inverse=True)
    inv = inv.ravel()
    per_orbit = below.sum(axis=1)
    union = np.array([below[inv == k].any(axis=0).sum() for k in range(len(pairs))])
    best = np.array([per_orbit[inv == k].max() for k in range(len(pairs))])
    order = np.lexsort((pairs[:, 1], pairs[:, 0], -union, -best))  # ties: larger union, smaller rp, then ra
    rank = np.empty(len(pairs), dtype=np.int64)
    rank[order] = np.arange(1, len(pairs) + 1)
    return rank[inv], union[inv]
