"""DE421 Chebyshev evaluation against SPICE itself, and the ecliptic rotation."""
import numpy as np
import spiceypy as sp

from neoflyby.ephem import de421
from neoflyby.frames import ECL_FROM_EQ, ecl_to_eq, eq_to_ecl


def setup_module():
    sp.furnsh(str(de421.kernel_path()))


def teardown_module():
    sp.kclear()


def test_tables_match_spice_states(rng):
    ets = rng.uniform(-3.0e9, 1.6e9, 40)
    for code in (1, 2, 3, 4, 5, 6, 7, 8, 9, 301, 399, 499):
        for et in ets[:10]:
            ref, _ = sp.spkgeo(code, et, "ECLIPJ2000", 10)
            mine = de421.helio_ecl_state(code, et)
            # Chebyshev sums of km-scale positions: round-off only
            assert np.abs(np.array(ref[:3]) - mine[:3]).max() < 1e-6
            assert np.abs(np.array(ref[3:]) - mine[3:]).max() < 1e-12


def test_ecliptic_rotation_matches_spice():
    assert np.abs(np.array(sp.pxform("J2000", "ECLIPJ2000", 0.0)) - ECL_FROM_EQ).max() < 1e-15
    v = np.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0])
    assert np.allclose(ecl_to_eq(eq_to_ecl(v)), v)


def test_outside_coverage_raises():
    import pytest

    with pytest.raises(ValueError, match="outside DE421 coverage"):
        de421.helio_ecl_state(399, 5e9)
