"""Pruning: each candidate's geometry re-derived independently, and minima vs a dense brute-force scan."""
import numpy as np
import pytest

from neoflyby import timescales as ts
from neoflyby.prune import stage as prune
from neoflyby.ingest import stage as ingest
from neoflyby.interpolation import HermiteEphemeris
from neoflyby.ingest.mpc import select_asteroids
from neoflyby.constants import AU_KM
from neoflyby.cr3bp import stage
from neoflyby.dynamics import cr3bp

MU, L = 3.0404234e-6, 149597870.7
WIN = tuple(ts.utc_to_tdb_jd(["2019-01-01", "2030-12-31"]))


@pytest.fixture(scope="module")
def pruned(catalog, ctx):
    cat = select_asteroids(catalog, ["2017 XC62", "2011 GA"])
    ca, _ = ingest.close_approaches(cat, ctx, *WIN, 0.1, 1e-12)
    targets, _ = ingest.select_targets(ca, 22.5, 0.154)
    eph = ingest.ephemerides(targets, cat, ctx, 120.0, 6.0, 1e-12)
    H, _, _ = stage.compute_halos(["L2"], "northern", (500000, 1500000, 800000), MU, L, 501)
    dep = stage.compute_departures(H, "northern", 9, L)
    man = stage.compute_manifolds(dep, MU, [80.0], 150.0, 0.25, L)
    cand, pairs = prune.prune(targets, eph, man, stage.units(L)["T_days"], 0.02, WIN)
    return cand, pairs, eph, dep


def test_known_candidate_survives(pruned):
    cand, pairs, _, _ = pruned
    assert "2017 XC62" in set(cand["designation"])
    assert (cand["min_dist_au"] <= 0.02).all()
    assert len(pairs) == 9 * pairs.drop_duplicates(["designation", "ca_tdb_jd"]).shape[0]


def test_candidate_geometry_is_traceable(pruned):
    cand, pairs, eph, dep = pruned
    u = stage.units(L)
    for _, c in pairs.iterrows():
        e = eph[(eph.designation == c.designation) & (eph.ca_tdb_jd == c.ca_tdb_jd)].sort_values("tdb_jd")
        he = HermiteEphemeris(ts.jd_to_et(e.tdb_jd.to_numpy()), e[ingest.STATE_COLS].to_numpy())
        syn, dkm = prune.to_synodic(np.array([c.closest_tdb_jd]), he(ts.jd_to_et(np.array([c.closest_tdb_jd]))))
        assert np.allclose(syn[0, :3], [c.ast_x, c.ast_y, c.ast_z], atol=1e-10)
        # manifold point by independent propagation from the departure state plus the impulse
        d = dep[dep.departure_index == c.departure_index].iloc[0]
        s = d[stage.ND].to_numpy(dtype=float)
        vdir = d[[f"unstable_dir_{k}" for k in ("vx", "vy", "vz")]].to_numpy(dtype=float)
        s[3:] += 0.080 / u["V_kms"] * vdir / np.linalg.norm(vdir)
        m = cr3bp.propagate(s, c.tau_days / u["T_days"], MU) if c.tau_days > 0 else s
        assert np.linalg.norm(m[:3] - [c.man_x, c.man_y, c.man_z]) * L < 50.0  # km: Hermite in tau
        dist = np.linalg.norm(syn[0, :3] - m[:3]) * dkm[0] / AU_KM
        assert abs(dist - c.min_dist_au) < 1e-6


def test_minimum_distance_against_brute_force(pruned):
    _, pairs, eph, dep = pruned
    u = stage.units(L)
    for _, c in pairs.sort_values("min_dist_au").head(4).iterrows():
        e = eph[(eph.designation == c.designation) & (eph.ca_tdb_jd == c.ca_tdb_jd)].sort_values("tdb_jd")
        he = HermiteEphemeris(ts.jd_to_et(e.tdb_jd.to_numpy()), e[ingest.STATE_COLS].to_numpy())
        tj = np.arange(e.tdb_jd.iloc[0], e.tdb_jd.iloc[-1], 1 / 24)
        syn, dkm = prune.to_synodic(tj, he(ts.jd_to_et(tj)))
        d = dep[dep.departure_index == c.departure_index].iloc[0]
        s = d[stage.ND].to_numpy(dtype=float)
        vdir = d[[f"unstable_dir_{k}" for k in ("vx", "vy", "vz")]].to_numpy(dtype=float)
        s[3:] += 0.080 / u["V_kms"] * vdir / np.linalg.norm(vdir)
        tau = np.arange(0, 150.0, 0.05)
        M = cr3bp.sample(s, tau / u["T_days"], MU)[:, :3]
        D = np.min(np.linalg.norm(syn[:, None, :3] - M[None], axis=2) * dkm[:, None], axis=1) / AU_KM
        brute = D.min()
        assert c.min_dist_au <= brute + 1e-7          # never worse than the scan
        assert brute - c.min_dist_au < 2e-4           # and the scan's grid explains the rest


def test_closest_pair_is_numpys_distance_matrix_minimum_bit_for_bit():
    """The compiled closest pair against numpy's full distance matrix and argmin: same pair (the first in
    row-major order on ties, here many: points on an integer lattice) and the same distance, bit for bit."""
    from neoflyby.prune.closest import closest_pair

    rng = np.random.default_rng(7)
    for k in range(400):
        n, m = (int(v) for v in rng.integers(1, 120, 2))
        if k % 2:
            P = rng.integers(-3, 4, size=(n, 3)).astype(float)
            Q = rng.integers(-3, 4, size=(m, 3)).astype(float) + 0.5 * (k % 4 == 1)
        else:
            P = rng.normal(size=(n, 3)) * 10.0 ** rng.integers(-6, 3)
            Q = P[rng.integers(0, n, m)] + rng.normal(size=(m, 3)) * 1e-9
        D = np.linalg.norm(P[:, None, :] - Q[None, :, :], axis=2)
        a, b = np.unravel_index(np.argmin(D), D.shape)
        i, j, d = closest_pair(P, Q)
        assert (i, j) == (a, b) and d == D[a, b]
