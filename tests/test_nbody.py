"""n-body propagator: DE421 planets as test particles, STM vs finite differences, Kepler limit."""
import numpy as np

from neoflyby import elements
from neoflyby.constants import GM_KM3_S2, GM_SUN
from neoflyby.dynamics import nbody
from neoflyby.ephem import de421

YEAR_S = 365.25 * 86400.0


def test_mars_as_test_particle_stays_within_2_km_of_de421():
    ctx = nbody.make_context(bodies=("mercury", "venus", "emb", "jupiter", "saturn", "uranus", "neptune"),
                             gr=True, mu_central=GM_KM3_S2[10] + GM_KM3_S2[4])
    t0, t1 = 0.0, 2 * YEAR_S
    s1 = nbody.propagate_state(ctx, t0, de421.helio_ecl_state(4, t0), t1)
    err = np.linalg.norm(s1[:3] - de421.helio_ecl_state(4, t1)[:3])
    assert err < 2.0, err


def test_gr_term_matters_for_mars():
    """Without the 1PN term the same test fails by tens of km: the term is really in the model."""
    ctx = nbody.make_context(bodies=("mercury", "venus", "emb", "jupiter", "saturn", "uranus", "neptune"),
                             gr=False, mu_central=GM_KM3_S2[10] + GM_KM3_S2[4])
    s1 = nbody.propagate_state(ctx, 0.0, de421.helio_ecl_state(4, 0.0), 2 * YEAR_S)
    assert np.linalg.norm(s1[:3] - de421.helio_ecl_state(4, 2 * YEAR_S)[:3]) > 20.0


def test_venus_as_test_particle():
    ctx = nbody.make_context(bodies=("mercury", "emb", "mars", "jupiter", "saturn", "uranus", "neptune"),
                             gr=True, mu_central=GM_KM3_S2[10] + GM_KM3_S2[2])
    s1 = nbody.propagate_state(ctx, 1e8, de421.helio_ecl_state(2, 1e8), 1e8 + YEAR_S)
    assert np.linalg.norm(s1[:3] - de421.helio_ecl_state(2, 1e8 + YEAR_S)[:3]) < 2.0


def test_two_body_limit_matches_kepler():
    ctx = nbody.make_context(bodies=(), gr=False)
    s0 = elements.kepler_to_cartesian(1.3 * 1.495978707e8, 0.4, 12.0, 40.0, 70.0, 10.0, GM_SUN)[0]
    el = elements.cartesian_to_kepler(s0, GM_SUN)
    dt = 500 * 86400.0
    n = np.sqrt(GM_SUN / el["a_km"][0] ** 3)
    ref = elements.kepler_to_cartesian(el["a_km"], el["e"], el["i_deg"], el["node_deg"], el["peri_deg"],
                                       el["M_deg"] + np.degrees(n * dt), GM_SUN)[0]
    # 500 days at the default rtol 1e-12: metre level; tighter rtol converges to the analytic orbit
    assert np.linalg.norm(nbody.propagate_state(ctx, 0.0, s0, dt)[:3] - ref[:3]) < 1e-2
    assert np.linalg.norm(nbody.propagate_state(ctx, 0.0, s0, dt, rtol=1e-14)[:3] - ref[:3]) < 1e-3


def _fd_stm(ctx, t0, s0, t1, dr, dv):
    Phi = np.empty((6, 6))
    for k in range(6):
        d = np.zeros(6)
        d[k] = dr if k < 3 else dv
        Phi[:, k] = (nbody.propagate_state(ctx, t0, s0 + d, t1, rtol=1e-13)
                     - nbody.propagate_state(ctx, t0, s0 - d, t1, rtol=1e-13)) / (2 * d[k])
    return Phi


def _rel_err(A, B):
    # column-wise relative error, position/velocity rows scaled separately
    return max(np.linalg.norm(A[:, k] - B[:, k]) / np.linalg.norm(B[:, k]) for k in range(6))


def test_stm_matches_central_differences_heliocentric(ctx, catalog):
    from conftest import state_of

    et0, s0, _ = state_of(catalog, "2011 GA")
    t1 = et0 + 200 * 86400.0
    _, Phi = nbody.propagate_state(ctx, et0, s0, t1, rtol=1e-13, stm=True)
    assert _rel_err(Phi, _fd_stm(ctx, et0, s0, t1, 100.0, 1e-4)) < 1e-6


def test_stm_matches_central_differences_through_earth_encounter(ctx, catalog):
    """Apophis through its 2029 encounter, where Earth's gradient dominates the STM.

    Fixed steps: the finite differences then see the same discrete map as the
    variational equations, so the 1e-6 comparison is not limited by the
    adaptive controller's step-selection noise.
    """
    from conftest import state_of
    from neoflyby import timescales as ts
    from neoflyby.dynamics import dop853, models

    et0, s0, _ = state_of(catalog, "Apophis")
    t_a = float(ts.jd_to_et(ts.utc_to_tdb_jd("2029-04-10")))
    t_b = float(ts.jd_to_et(ts.utc_to_tdb_jd("2029-04-16")))
    sa = nbody.propagate_state(ctx, et0, s0, t_a)
    n = 2000
    y = dop853.propagate_fixed(models.NBODY_STM, ctx, t_a, np.concatenate([sa, np.eye(6).ravel()]), t_b, n)
    Phi = y[6:].reshape(6, 6)
    assert np.abs(Phi).max() > 10.0  # the encounter really stretches the flow
    F = np.empty((6, 6))
    for k in range(6):
        d = np.zeros(6)
        d[k] = 1.0 if k < 3 else 1e-6
        F[:, k] = (dop853.propagate_fixed(models.NBODY, ctx, t_a, sa + d, t_b, n)
                   - dop853.propagate_fixed(models.NBODY, ctx, t_a, sa - d, t_b, n)) / (2 * d[k])
    assert _rel_err(Phi, F) < 1e-6
    # and the adaptive propagator's STM agrees with the fixed-step one
    _, Phi_adaptive = nbody.propagate_state(ctx, t_a, sa, t_b, rtol=1e-13, stm=True)
    assert _rel_err(Phi_adaptive, Phi) < 1e-6


def test_stm_includes_gr_partials():
    ctx = nbody.make_context(bodies=(), gr=True)
    s0 = elements.kepler_to_cartesian(0.4 * 1.495978707e8, 0.2, 7.0, 48.0, 29.0, 0.0, GM_SUN)[0]
    t1 = 300 * 86400.0
    _, Phi = nbody.propagate_state(ctx, 0.0, s0, t1, rtol=1e-13, stm=True)
    assert _rel_err(Phi, _fd_stm(ctx, 0.0, s0, t1, 100.0, 1e-4)) < 1e-6


def test_unknown_body_is_rejected():
    import pytest

    with pytest.raises(ValueError, match="unknown perturbing body 'vulcan'"):
        nbody.make_context(bodies=("vulcan",))
