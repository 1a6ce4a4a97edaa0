"""Target ephemerides around Earth encounters, and their interpolation.

Sampling: for each encounter, a uniform grid of ``step_hours`` over
``+/- half_window_days`` around the close-approach epoch, plus a fine grid
near the encounter where the geocentric geometry changes faster than the
coarse grid resolves. With tau = d_ca / v_rel (s), the fine grid has
spacing clip(0.1 tau, 60 s, step) over +/- clip(30 tau, 0, half window).
(Choice: cubic Hermite error scales like h^4 |r''''| and near an encounter
|r''''| ~ (GM_E / d^2) / tau^2; h = 0.1 tau keeps it far below 1 km for
every 2019-2030 target, which a test checks against direct propagation.)

States come from the same n-body propagator as the close approaches
(heliocentric ECLIPJ2000, km, km/s, TDB).

Sampling uses :func:`neoflyby.dynamics.nbody.sample_orbit`; the tables are
interpolated with :class:`neoflyby.interpolation.HermiteEphemeris`.
"""

from __future__ import annotations

import numpy as np



def encounter_grid(ca_et_s: float, dist_km: float, v_rel_kms: float, half_window_days: float,
                   step_hours: float) -> np.ndarray:
    """Sorted sample epochs (s past J2000 TDB) around one encounter."""
    step = step_hours * 3600.0
    half = half_window_days * 86400.0
    n = int(np.floor(half / step))
    coarse = ca_et_s + step * np.arange(-n, n + 1)
    tau = dist_km / max(v_rel_kms, 1e-3)
    fine_step = float(np.clip(0.1 * tau, 60.0, step))
    pieces = [coarse, [ca_et_s - half, ca_et_s + half]]
    if fine_step < step:
        fine_half = float(np.clip(30.0 * tau, 0.0, half))
        m = int(np.floor(fine_half / fine_step))
        pieces.append(ca_et_s + fine_step * np.arange(-m, m + 1))
    t = np.unique(np.concatenate(pieces))
    return t
