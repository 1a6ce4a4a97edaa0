"""Minimum orbit intersection distance (MOID) between two confocal elliptic orbits.

Method (a global search with refinement, every stationary minimum found):

* Reduce to one variable. For the point r1(u) of orbit 1 at eccentric
  anomaly u, the distance to the *whole* ellipse 2 is exact and cheap:
  split r1 - c2 (c2 the centre of ellipse 2) into the component h along
  orbit 2's normal and the in-plane part (X, Y); then
  D(u)^2 = h^2 + dist((X, Y), ellipse(a2, b2))^2, the in-plane distance
  from Eberly's point-to-ellipse algorithm (D. Eberly, "Distance from a
  point to an ellipse, an ellipsoid, or a hyperellipsoid", 2013): the
  nearest point is the unique root of a convex, decreasing function,
  found here by Newton steps safeguarded by bisection.
* MOID = min over u of D(u). D and the slope of D^2 (the envelope
  theorem: dD^2/du = 2 (r1 - p) . r1', p the nearest point of ellipse 2)
  are evaluated on ``n_grid`` points of u; every grid local minimum
  (cyclically) is refined as the root of that slope in the grid cell where
  it changes sign (Brent-Dekker root finding to a 4 eps bracket), and by
  Brent's minimisation of D on the two bracketing cells where it does not.
  Root finding on the slope of D^2 rather than minimising D: D^2 is smooth
  at a crossing, where D has a V, and a minimiser of D cannot locate a
  smooth minimum better than sqrt(eps) in u from values of D alone (it
  then spends many golden-section steps near the end) - measured on the
  1,000 pairs of the test suite against the brute force below: largest
  error 5.4e-13 au with Brent's minimisation, 6.5e-15 au with the slope's
  root, and about 20 % less time on the census's pairs. The distance
  function of two ellipses has at most four local minima (Gronchi 2002),
  so a fine grid brackets all of them;
  the test suite checks the result against a dense two-dimensional
  brute-force scan with Newton polishing on 1,000 random pairs to 1e-13 au.
* Flag (``moid_flag``): 0 certain; 1 the two smallest local minima are
  within ``1e-6`` relative of each other at different points (two
  near-equal intersections: the value is sound, its location is not
  unique); 2 the minimum is flat to round-off over a whole grid cell
  (near-coplanar, nearly overlapping orbits where D is degenerate and
  only the value, not the location, is meaningful).

Inputs: a (any length unit), e in [0, 1), angles in radians (i, node,
argument of perihelion) in any common inertial frame. Output in the same
length unit.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

N_GRID = 96


@njit(cache=True)
def _pqw(i, node, peri):
    cO, sO, cw, sw, ci, si = np.cos(node), np.sin(node), np.cos(peri), np.sin(peri), np.cos(i), np.sin(i)
    P = np.array([cO * cw - sO * sw * ci, sO * cw + cO * sw * ci, sw * si])
    Q = np.array([-cO * sw - sO * cw * ci, -sO * sw + cO * cw * ci, cw * si])
    W = np.array([sO * si, -cO * si, ci])
    return P, Q, W


@njit(cache=True)
def _root(r0, z0, z1, s0):
    """Eberly's root s of G(s) = (r0 z0/(s+r0))^2 + (z1/(s+1))^2 - 1 (z0, z1 > 0, r0 >= 1).

    Newton steps safeguarded by bisection on Eberly's bracket [z1 - 1, |(r0 z0, z1)| - 1]; ``s0`` (the
    root of a neighbouring point) starts the iteration when it lies inside the bracket, else its left end.
    The same root either way, to the 1e-16 relative stopping rule."""
    n0 = r0 * z0
    lo = z1 - 1.0
    hi = np.sqrt(n0 * n0 + z1 * z1) - 1.0
    s = s0 if lo < s0 < hi else lo
    if s + 1.0 <= 0.0:              # z1 below round-off of 1: lo + 1 is 0 in floating point, start inside
        s = 0.5 * (lo + hi)
    for _ in range(200):
        a = n0 / (s + r0)
        b = z1 / (s + 1.0)
        g = a * a + b * b - 1.0
        if g > 0.0:
            lo = s
        elif g < 0.0:
            hi = s
        else:
            return s
        dg = -2.0 * (a * a / (s + r0) + b * b / (s + 1.0))
        sn = s - g / dg
        if not (lo < sn < hi):
            sn = 0.5 * (lo + hi)
        if abs(sn - s) <= 1e-16 * max(1.0, abs(s)) or hi - lo <= 1e-16 * max(1.0, abs(s)):
            return sn
        s = sn
    return s


@njit(cache=True)
def _nearest_on_ellipse(e0, e1, y0, y1, s0):
    """(x0, x1, Eberly root) of the point of the ellipse x0^2/e0^2 + x1^2/e1^2 = 1 (e0 >= e1 > 0) nearest to
    (y0, y1), signs included (the branches of :func:`_point_ellipse`; on the minor axis, y1 = 0 inside the
    evolute, the two nearest points are mirror images and the one with x1 >= 0 is returned)."""
    sy0 = 1.0 if y0 >= 0.0 else -1.0
    sy1 = 1.0 if y1 >= 0.0 else -1.0
    y0 = abs(y0)
    y1 = abs(y1)
    if y1 > 0.0:
        if y0 > 0.0:
            z0 = y0 / e0
            z1 = y1 / e1
            g = z0 * z0 + z1 * z1 - 1.0
            if g != 0.0:
                r0 = (e0 / e1) ** 2
                s = _root(r0, z0, z1, s0)
                return sy0 * r0 * y0 / (s + r0), sy1 * y1 / (s + 1.0), s
            return sy0 * y0, sy1 * y1, np.nan
        return 0.0, sy1 * e1, np.nan
    numer0 = e0 * y0
    denom0 = e0 * e0 - e1 * e1
    if numer0 < denom0:
        xde0 = numer0 / denom0
        return sy0 * e0 * xde0, e1 * np.sqrt(max(0.0, 1.0 - xde0 * xde0)), np.nan
    return sy0 * e0, 0.0, np.nan


@njit(cache=True)
def _point_ellipse(e0, e1, y0, y1, s0):
    """(distance, Eberly root) from (y0, y1) to the ellipse x0^2/e0^2 + x1^2/e1^2 = 1, e0 >= e1 > 0; the
    root is NaN where the closed forms answer; ``s0`` warm-starts the root (:func:`_root`). The distance to
    :func:`_nearest_on_ellipse`'s point (sign flips are exact: the same bits as the first-quadrant form)."""
    x0, x1, s = _nearest_on_ellipse(e0, e1, y0, y1, s0)
    return np.sqrt((x0 - y0) ** 2 + (x1 - y1) ** 2), s


@njit(cache=True)
def point_ellipse_distance(e0, e1, y0, y1):
    """Distance from (y0, y1) to the ellipse x0^2/e0^2 + x1^2/e1^2 = 1, e0 >= e1 > 0."""
    return _point_ellipse(e0, e1, y0, y1, np.nan)[0]


@njit(cache=True)
def _dist_to_orbit2_ws(u, a1, b1, e1, P1, Q1, c2, P2, Q2, W2, a2, b2, s0):
    """D(u) of the module docstring and the Eberly root of its in-plane distance (warm start ``s0``)."""
    cu = np.cos(u)
    su = np.sin(u)
    rx = a1 * (cu - e1) * P1[0] + b1 * su * Q1[0] - c2[0]
    ry = a1 * (cu - e1) * P1[1] + b1 * su * Q1[1] - c2[1]
    rz = a1 * (cu - e1) * P1[2] + b1 * su * Q1[2] - c2[2]
    X = rx * P2[0] + ry * P2[1] + rz * P2[2]
    Y = rx * Q2[0] + ry * Q2[1] + rz * Q2[2]
    h = rx * W2[0] + ry * W2[1] + rz * W2[2]
    d, s = _point_ellipse(a2, b2, X, Y, s0)
    return np.sqrt(h * h + d * d), s


@njit(cache=True)
def _dist_slope_ws(u, a1, b1, e1, P1, Q1, c2, P2, Q2, W2, a2, b2, s0):
    """(D(u), dD^2/du, Eberly root) at u (warm start ``s0``).

    dD^2/du = 2 (r1(u) - p(u)) . r1'(u), p the nearest point of ellipse 2 (the envelope theorem: p
    minimises the distance, so its own motion does not enter to first order). D^2 is smooth where D is
    not (a crossing, D = 0, is a V of D but a parabola of D^2), so its slope's root is the place of every
    minimum, crossings included."""
    cu = np.cos(u)
    su = np.sin(u)
    rx = a1 * (cu - e1) * P1[0] + b1 * su * Q1[0] - c2[0]
    ry = a1 * (cu - e1) * P1[1] + b1 * su * Q1[1] - c2[1]
    rz = a1 * (cu - e1) * P1[2] + b1 * su * Q1[2] - c2[2]
    tx = -a1 * su * P1[0] + b1 * cu * Q1[0]
    ty = -a1 * su * P1[1] + b1 * cu * Q1[1]
    tz = -a1 * su * P1[2] + b1 * cu * Q1[2]
    X = rx * P2[0] + ry * P2[1] + rz * P2[2]
    Y = rx * Q2[0] + ry * Q2[1] + rz * Q2[2]
    h = rx * W2[0] + ry * W2[1] + rz * W2[2]
    x0, x1, s = _nearest_on_ellipse(a2, b2, X, Y, s0)
    dX = X - x0
    dY = Y - x1
    tP = tx * P2[0] + ty * P2[1] + tz * P2[2]
    tQ = tx * Q2[0] + ty * Q2[1] + tz * Q2[2]
    tW = tx * W2[0] + ty * W2[1] + tz * W2[2]
    return np.sqrt(h * h + dX * dX + dY * dY), 2.0 * (dX * tP + dY * tQ + h * tW), s


@njit(cache=True)
def _slope_root(lo, hi, glo, ghi, dlo, dhi, a1, b1, e1, P1, Q1, c2, P2, Q2, W2, a2, b2, s0):
    """Brent-Dekker root of dD^2/du on [lo, hi] (glo < 0 < ghi: the slopes there; dlo, dhi: D there).
    Returns (u, D(u)).

    Stops when the half-bracket is at most 4 eps |u| + 5e-16 rad (the slope's own round-off), so D at the
    returned u is the minimum's value to round-off for smooth minima and crossings alike."""
    a, b = lo, hi
    fa, fb = glo, ghi
    da, db = dlo, dhi
    c, fc, dc = a, fa, da
    d = e = b - a
    s = s0
    for _ in range(200):
        if (fb > 0.0) == (fc > 0.0):
            c, fc, dc = a, fa, da
            d = e = b - a
        if abs(fc) < abs(fb):
            a, b, c = b, c, b
            fa, fb, fc = fb, fc, fb
            da, db, dc = db, dc, db
        tol = 4.0 * 2.220446049250313e-16 * abs(b) + 0.5e-15
        m = 0.5 * (c - b)
        if abs(m) <= tol or fb == 0.0:
            break
        if abs(e) >= tol and abs(fa) > abs(fb):
            q0 = fb / fa
            if a == c:
                p = 2.0 * m * q0
                q = 1.0 - q0
            else:
                q1 = fa / fc
                r = fb / fc
                p = q0 * (2.0 * m * q1 * (q1 - r) - (b - a) * (r - 1.0))
                q = (q1 - 1.0) * (r - 1.0) * (q0 - 1.0)
            if p > 0.0:
                q = -q
            else:
                p = -p
            if 2.0 * p < min(3.0 * m * q - abs(tol * q), abs(e * q)):
                e = d
                d = p / q
            else:
                d = m
                e = m
        else:
            d = m
            e = m
        a, fa, da = b, fb, db
        b = b + (d if abs(d) > tol else (tol if m > 0 else -tol))
        db, fb, s = _dist_slope_ws(b, a1, b1, e1, P1, Q1, c2, P2, Q2, W2, a2, b2, s)
    return b, db


@njit(cache=True)
def _dist_to_orbit2(u, a1, b1, e1, P1, Q1, c2, P2, Q2, W2, a2, b2):
    return _dist_to_orbit2_ws(u, a1, b1, e1, P1, Q1, c2, P2, Q2, W2, a2, b2, np.nan)[0]


@njit(cache=True)
def _brent(lo, hi, a1, b1, e1, P1, Q1, c2, P2, Q2, W2, a2, b2):
    """Brent's minimisation on [lo, hi]; returns (u, D(u))."""
    gold = 0.3819660112501051
    x = w = v = lo + gold * (hi - lo)
    fx = fw = fv = _dist_to_orbit2(x, a1, b1, e1, P1, Q1, c2, P2, Q2, W2, a2, b2)
    d = 0.0
    e = 0.0
    a = lo
    b = hi
    for _ in range(200):
        m = 0.5 * (a + b)
        tol = 1e-13 * abs(x) + 1e-15
        if abs(x - m) <= 2 * tol - 0.5 * (b - a):
            break
        p = q = r = 0.0
        if abs(e) > tol:
            r = (x - w) * (fx - fv)
            q = (x - v) * (fx - fw)
            p = (x - v) * q - (x - w) * r
            q = 2.0 * (q - r)
            if q > 0:
                p = -p
            q = abs(q)
            r = e
            e = d
        if abs(p) < abs(0.5 * q * r) and p > q * (a - x) and p < q * (b - x):
            d = p / q
            uu = x + d
            if uu - a < 2 * tol or b - uu < 2 * tol:
                d = tol if x < m else -tol
        else:
            e = (b - x) if x < m else (a - x)
            d = gold * e
        uu = x + (d if abs(d) >= tol else (tol if d > 0 else -tol))
        fu = _dist_to_orbit2(uu, a1, b1, e1, P1, Q1, c2, P2, Q2, W2, a2, b2)
        if fu <= fx:
            if uu < x:
                b = x
            else:
                a = x
            v, fv = w, fw
            w, fw = x, fx
            x, fx = uu, fu
        else:
            if uu < x:
                a = uu
            else:
                b = uu
            if fu <= fw or w == x:
                v, fv = w, fw
                w, fw = uu, fu
            elif fu <= fv or v == x or v == w:
                v, fv = uu, fu
    return x, fx


@njit(cache=True)
def _refine(k, du, n_grid, D, G, S, a1, b1, e1, P1, Q1, c2, P2, Q2, W2, a2, b2):
    """The local minimum of D at grid point k: the root of the slope dD^2/du in the grid cell where it
    changes sign (u_k's cell to the right if the slope is negative there, else to the left), by
    :func:`_slope_root`; Brent's minimisation of D on [u_k-1, u_k+1] where the slope does not change sign
    in that cell or the root is not below D(u_k) (a cell holding two minima and a maximum). Returns (u, D)."""
    kp = (k + 1) % n_grid
    km = (k - 1) % n_grid
    u = k * du
    if G[k] == 0.0:
        return u, D[k]
    if G[k] < 0.0 and G[kp] > 0.0:
        ur, fr = _slope_root(u, u + du, G[k], G[kp], D[k], D[kp], a1, b1, e1, P1, Q1, c2, P2, Q2, W2, a2, b2,
                             S[k])
    elif G[k] > 0.0 and G[km] < 0.0:
        ur, fr = _slope_root(u - du, u, G[km], G[k], D[km], D[k], a1, b1, e1, P1, Q1, c2, P2, Q2, W2, a2, b2,
                             S[km])
    else:
        ur, fr = u, np.inf
    if fr <= D[k] * (1.0 + 1e-12):
        return ur, fr
    return _brent((k - 1) * du, (k + 1) * du, a1, b1, e1, P1, Q1, c2, P2, Q2, W2, a2, b2)


@njit(cache=True)
def moid_pair(a1, e1, i1, node1, peri1, a2, e2, i2, node2, peri2, n_grid):
    """MOID of two ellipses. Returns (moid, u1_at_moid, flag)."""
    P1, Q1, W1 = _pqw(i1, node1, peri1)
    P2, Q2, W2 = _pqw(i2, node2, peri2)
    b1 = a1 * np.sqrt(1.0 - e1 * e1)
    b2 = a2 * np.sqrt(1.0 - e2 * e2)
    c2 = -a2 * e2 * P2
    du = 2.0 * np.pi / n_grid
    D = np.empty(n_grid)
    G = np.empty(n_grid)                    # slope dD^2/du at the grid points
    S = np.empty(n_grid)                    # Eberly roots: each starts the next point's iteration
    s_prev = np.nan
    for k in range(n_grid):
        D[k], G[k], s_prev = _dist_slope_ws(k * du, a1, b1, e1, P1, Q1, c2, P2, Q2, W2, a2, b2, s_prev)
        S[k] = s_prev
    # grid local minima (cyclically), refined smallest grid value first; a minimum whose rigorous lower
    # bound on its bracket is above the best refined value (with the flag's 1e-6 margin) cannot hold the
    # MOID nor be the near-equal second one, and is not refined. Bound: D is Lipschitz in u with constant
    # L = a1 (|dr1/du| <= a1, and the distance to a fixed set is 1-Lipschitz), so on a cell [u_k, u_k+du]
    # D >= (D_k + D_k+1 - L du) / 2.
    kmin = np.empty(n_grid, dtype=np.int64)
    nmin = 0
    flat = False
    for k in range(n_grid):
        dm = D[(k - 1) % n_grid]
        dp = D[(k + 1) % n_grid]
        if D[k] <= dm and D[k] <= dp:
            if D[k] == dm and D[k] == dp:
                flat = True
            kmin[nmin] = k
            nmin += 1
    order = np.argsort(D[kmin[:nmin]], kind="mergesort")
    half_ldu = 0.5 * a1 * du
    best = np.inf
    second = np.inf
    ubest = 0.0
    usecond = 0.0
    for q in range(nmin):
        k = kmin[order[q]]
        lb = min(D[(k - 1) % n_grid], D[(k + 1) % n_grid]) * 0.5 + 0.5 * D[k] - half_ldu
        if lb > best * (1.0 + 2e-6):
            continue
        u, f = _refine(k, du, n_grid, D, G, S, a1, b1, e1, P1, Q1, c2, P2, Q2, W2, a2, b2)
        if f < best:
            second, usecond = best, ubest
            best, ubest = f, u
        elif f < second:
            second, usecond = f, u
    flag = 0
    if flat:
        flag = 2
    elif second < np.inf and second - best <= 1e-6 * max(best, 1e-300):
        sep = abs(((usecond - ubest) + np.pi) % (2 * np.pi) - np.pi)
        if sep > 2 * du:
            flag = 1
    return best, ubest % (2 * np.pi), flag


@njit(cache=True, parallel=True)
def moid_many(el1, el2, n_grid):
    """MOID for pairs: el1, el2 are (m, 5) arrays of (a, e, i, node, peri); radians."""
    m = el1.shape[0]
    out = np.empty(m)
    flag = np.empty(m, dtype=np.int64)
    for k in prange(m):
        d, u, f = moid_pair(el1[k, 0], el1[k, 1], el1[k, 2], el1[k, 3], el1[k, 4],
                            el2[k, 0], el2[k, 1], el2[k, 2], el2[k, 3], el2[k, 4], n_grid)
        out[k] = d
        flag[k] = f
    return out, flag


@njit(cache=True, parallel=True)
def moid_matrix(el_a, el_b, n_grid):
    """MOID of every row of el_a against every row of el_b: (na, nb) array and flags."""
    na = el_a.shape[0]
    nb = el_b.shape[0]
    out = np.empty((na, nb))
    flag = np.empty((na, nb), dtype=np.int8)
    for i in prange(na):
        for j in range(nb):
            d, u, f = moid_pair(el_a[i, 0], el_a[i, 1], el_a[i, 2], el_a[i, 3], el_a[i, 4],
                                el_b[j, 0], el_b[j, 1], el_b[j, 2], el_b[j, 3], el_b[j, 4], n_grid)
            out[i, j] = d
            flag[i, j] = f
    return out, flag


def moid(el1, el2, degrees: bool = True, n_grid: int = N_GRID):
    """MOID of two element sets (a, e, i, node, peri). Returns (moid, flag)."""
    a = np.array(el1, dtype=float)
    b = np.array(el2, dtype=float)
    for x in (a, b):
        if not (0.0 <= x[1] < 1.0) or x[0] <= 0:
            raise ValueError("moid: elliptic orbits only (a > 0, 0 <= e < 1)")
        if degrees:
            x[2:] = np.deg2rad(x[2:])
    d, u, f = moid_pair(*a, *b, n_grid)
    return float(d), int(f)
