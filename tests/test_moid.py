"""MOID against an independent dense two-dimensional brute-force scan with Newton polishing."""
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from neoflyby.moid import moid, moid_many, point_ellipse_distance


def _pqw(i, node, peri):
    cO, sO, cw, sw, ci, si = np.cos(node), np.sin(node), np.cos(peri), np.sin(peri), np.cos(i), np.sin(i)
    P = np.array([cO * cw - sO * sw * ci, sO * cw + cO * sw * ci, sw * si])
    Q = np.array([-cO * sw - sO * cw * ci, -sO * sw + cO * cw * ci, cw * si])
    return P, Q


def _curve(el):
    a, e, i, node, peri = el
    P, Q = _pqw(i, node, peri)
    b = a * np.sqrt(1 - e * e)

    def r(u):
        return np.outer(a * (np.cos(u) - e), P) + np.outer(b * np.sin(u), Q)

    def dr(u):
        return np.outer(-a * np.sin(u), P) + np.outer(b * np.cos(u), Q)

    def ddr(u):
        return np.outer(-a * np.cos(u), P) + np.outer(-b * np.sin(u), Q)

    return r, dr, ddr


def brute_force_moid(el1, el2, n=480):
    """Dense (u1, u2) grid, then 2-D Newton on |r1 - r2|^2 from the 12 lowest grid local minima."""
    r1, d1, dd1 = _curve(el1)
    r2, d2, dd2 = _curve(el2)
    u = np.linspace(0, 2 * np.pi, n, endpoint=False)
    R1, R2 = r1(u), r2(u)
    D2 = np.sum((R1[:, None, :] - R2[None, :, :]) ** 2, axis=2)
    loc = np.ones_like(D2, dtype=bool)
    for s0 in (-1, 0, 1):
        for s1 in (-1, 0, 1):
            if s0 or s1:
                loc &= D2 <= np.roll(np.roll(D2, s0, 0), s1, 1)
    cand = np.argwhere(loc)
    cand = cand[np.argsort(D2[loc])][:12]
    best = np.inf
    for i, j in cand:
        x = np.array([u[i], u[j]])
        for _ in range(60):
            a, b = x
            dv = r1(a)[0] - r2(b)[0]
            g = np.array([2 * dv @ d1(a)[0], -2 * dv @ d2(b)[0]])
            H = np.array([[2 * (d1(a)[0] @ d1(a)[0] + dv @ dd1(a)[0]), -2 * d1(a)[0] @ d2(b)[0]],
                          [-2 * d1(a)[0] @ d2(b)[0], 2 * (d2(b)[0] @ d2(b)[0] - dv @ dd2(b)[0])]])
            try:
                step = np.linalg.solve(H, g)
            except np.linalg.LinAlgError:
                break
            if not np.all(np.isfinite(step)) or np.linalg.norm(step) > 0.2:
                step = 0.2 * g / (np.linalg.norm(g) + 1e-300)
            x = x - step
            if np.linalg.norm(step) < 1e-15:
                break
        best = min(best, np.linalg.norm(r1(x[0])[0] - r2(x[1])[0]), np.sqrt(D2[i, j]))
    return best


def _random_pairs(rng, n):
    pairs = []
    for k in range(n):
        kind = k % 5
        a1, a2 = rng.uniform(0.6, 3.0, 2)
        e1, e2 = rng.uniform(0.0, 0.9, 2)
        i1, i2 = rng.uniform(0, np.radians(40), 2)
        if kind == 1:  # near-circular
            e1, e2 = rng.uniform(0, 1e-4, 2)
        if kind == 2:  # near-coplanar
            i1, i2 = rng.uniform(0, 1e-5, 2)
        if kind == 3:  # Earth-like against NEA-like
            a1, e1, i1 = 1.0, 0.0167, 0.0
        el1 = np.array([a1, e1, i1, rng.uniform(0, 2 * np.pi), rng.uniform(0, 2 * np.pi)])
        el2 = np.array([a2, e2, i2, rng.uniform(0, 2 * np.pi), rng.uniform(0, 2 * np.pi)])
        if kind == 4:  # crossing: orbit 2's perihelion placed on orbit 1
            r1, _, _ = _curve(el1)
            p = r1(np.array([rng.uniform(0, 2 * np.pi)]))[0]
            Pv = p / np.linalg.norm(p)
            w = rng.normal(size=3)
            w -= (w @ Pv) * Pv
            W = w / np.linalg.norm(w)
            if W[2] < 0:
                W = -W
            inc = np.arccos(np.clip(W[2], -1, 1))
            node = np.arctan2(W[0], -W[1])
            nvec = np.array([np.cos(node), np.sin(node), 0.0])
            peri = np.arctan2(Pv @ np.cross(W, nvec), Pv @ nvec)
            el2 = np.array([np.linalg.norm(p) / (1 - e2), e2, inc, node, peri])
        pairs.append((el1, el2))
    return pairs


def test_moid_matches_brute_force_on_1000_pairs():
    rng = np.random.default_rng(2024)
    pairs = _random_pairs(rng, 1000)
    el1 = np.array([p[0] for p in pairs])
    el2 = np.array([p[1] for p in pairs])
    got, flags = moid_many(el1, el2, 96)
    ref = np.array([brute_force_moid(a, b) for a, b in pairs])
    err = np.abs(got - ref)
    # the slope-root refinement is at round-off (6.5e-15 au measured; Brent's minimisation of D was 5.4e-13)
    assert err.max() < 1e-13, (err.max(), int(np.argmax(err)))
    # crossing pairs really are crossings
    assert np.all(got[4::5] < 1e-8)


def test_nearest_point_on_ellipse_is_on_it_at_the_distance(rng=np.random.default_rng(6)):
    """The nearest point the slope of D^2 is taken from: on the ellipse, at the point-ellipse distance, and
    no point of a dense sampling of the ellipse is nearer; the axes and the minor-axis case included."""
    from neoflyby.moid import _nearest_on_ellipse

    pts = [tuple(p) for p in rng.normal(size=(300, 2)) * 2] + [(0.7, 0.0), (2.5, 0.0), (0.0, 0.3), (0.0, -3.0),
                                                               (-0.2, 0.0)]
    for e0, e1 in ((1.5, 1.0), (1.0, 1.0), (2.0, 0.3)):
        t = np.linspace(0, 2 * np.pi, 200001)
        for y0, y1 in pts:
            x0, x1, _ = _nearest_on_ellipse(e0, e1, y0, y1, np.nan)
            assert abs((x0 / e0) ** 2 + (x1 / e1) ** 2 - 1.0) < 1e-13
            d = np.hypot(x0 - y0, x1 - y1)
            assert abs(d - point_ellipse_distance(e0, e1, y0, y1)) < 1e-13
            assert d <= np.min(np.hypot(e0 * np.cos(t) - y0, e1 * np.sin(t) - y1)) + 1e-12


def test_point_ellipse_distance_against_sampling(rng=np.random.default_rng(5)):
    for _ in range(200):
        e0 = rng.uniform(0.5, 2.0)
        e1 = e0 * rng.uniform(0.05, 1.0)
        y = rng.normal(size=2) * 2
        t = np.linspace(0, 2 * np.pi, 20001)
        dist = np.hypot(e0 * np.cos(t) - y[0], e1 * np.sin(t) - y[1])
        k = int(np.argmin(dist))
        res = minimize_scalar(lambda u: np.hypot(e0 * np.cos(u) - y[0], e1 * np.sin(u) - y[1]),
                              bounds=(t[k] - 1e-3, t[k] + 1e-3), method="bounded", options={"xatol": 1e-12})
        assert abs(point_ellipse_distance(e0, e1, y[0], y[1]) - min(res.fun, dist[k])) < 1e-10


def test_api_and_identical_orbits():
    d, f = moid([1.0, 0.0167, 0.0, 0.0, 102.9], [1.0, 0.0167, 0.0, 0.0, 102.9])
    assert d < 1e-12 and f == 2
    d, f = moid([1.0, 0.0, 0.0, 0.0, 0.0], [2.0, 0.0, 0.0, 0.0, 0.0])
    assert abs(d - 1.0) < 1e-14


def _sbdb_fixture_orbits():
    """Elements, epoch and Earth MOID of the recorded real SBDB answers (shared/data/fixtures/sbdb_api)."""
    import json

    import pandas as pd

    folder = Path(__file__).resolve().parents[2] / "shared" / "data" / "fixtures" / "sbdb_api"
    rows = []
    for f in sorted(folder.glob("*.json")):
        o = json.loads(f.read_text())["orbit"]
        el = {e["name"]: float(e["value"]) for e in o["elements"]}
        rows.append({"file": f.name, "epoch_tdb_jd": float(o["epoch"]), "a_au": el["a"], "e": el["e"],
                     "i_deg": el["i"], "node_deg": el["om"], "peri_deg": el["w"], "sbdb_moid_au": float(o["moid"])})
    return pd.DataFrame(rows)


def test_earth_moid_matches_sbdb_against_the_geocentre():
    """The pipeline's Earth MOID (prune.earth_moid) equals SBDB's on 13 recorded real answers to 5e-6 au;
    the Earth-Moon barycentre's orbit would be off by more than 1e-4 au for some of them."""
    from neoflyby.prune.stage import earth_moid

    df = _sbdb_fixture_orbits()
    if df.empty:
        pytest.skip("no SBDB fixtures beside the project (../shared/data/fixtures/sbdb_api)")
    geo, _ = earth_moid(df, 96)
    emb, _ = earth_moid(df, 96, code=3)
    err = np.abs(geo - df["sbdb_moid_au"].to_numpy())
    assert err.max() < 5e-6, dict(zip(df["file"], err))
    assert np.abs(emb - df["sbdb_moid_au"].to_numpy()).max() > 1e-4
