"""Apparent magnitudes: asteroids by the IAU H-G system, planets by phase-curve fits.

Asteroids (Bowell et al. 1989, the "standard photometric model" of 02
section 3.4): V = H + 5 log10(r Delta) - 2.5 log10((1 - G) Phi1 + G Phi2),
Phi_i = exp(-A_i tan(alpha/2)^B_i), A = (3.33, 1.87), B = (0.63, 1.22);
r, Delta in au, alpha the phase angle.

Planets: V = V(1, 0) + 5 log10(r Delta) + c1 alpha + c2 alpha^2 (alpha in
degrees), the low-order fits of the Astronomical Almanac's planetary
magnitudes (Mallama & Hilton 2018 give higher-order terms and ring/
geometry corrections; for the visibility threshold of a star tracker,
V_lim 7-15, the difference is a few tenths of a magnitude at most, and only
Uranus and Neptune are ever near the threshold). Choice recorded here.
"""

from __future__ import annotations

import numpy as np

# NAIF barycentre codes of DE421 -> (V(1,0), c1 per deg, c2 per deg^2)
PLANETS = {
    1: (-0.61, 0.038, 0.0),                       # Mercury (mean linear slope; mostly inside the solar exclusion)
    2: (-4.47, 0.0103, 5.7e-5),                  # Venus
    4: (-1.52, 0.016, 0.0),                       # Mars
    5: (-9.40, 0.005, 0.0),                       # Jupiter
    6: (-8.88, 0.044, 0.0),                       # Saturn (globe, no rings)
    7: (-7.19, 0.002, 0.0),                       # Uranus
    8: (-6.87, 0.0, 0.0),                         # Neptune
}
NAMES = {1: "mercury", 2: "venus", 4: "mars", 5: "jupiter", 6: "saturn", 7: "uranus", 8: "neptune"}


def phase_angle(obj_helio, obs_helio):
    """Sun-object-observer angle (rad) for heliocentric position arrays (..., 3)."""
    to_sun = -np.asarray(obj_helio)
    to_obs = np.asarray(obs_helio) - np.asarray(obj_helio)
    c = np.sum(to_sun * to_obs, axis=-1) / (np.linalg.norm(to_sun, axis=-1) * np.linalg.norm(to_obs, axis=-1))
    return np.arccos(np.clip(c, -1.0, 1.0))


def hg_magnitude(H, G, r_au, delta_au, alpha_rad):
    """IAU H-G apparent magnitude."""
    t = np.tan(0.5 * np.asarray(alpha_rad))
    phi1 = np.exp(-3.33 * t**0.63)
    phi2 = np.exp(-1.87 * t**1.22)
    return H + 5.0 * np.log10(r_au * delta_au) - 2.5 * np.log10((1 - G) * phi1 + G * phi2)


def planet_magnitude(code: int, r_au, delta_au, alpha_rad):
    v1, c1, c2 = PLANETS[code]
    a = np.degrees(alpha_rad)
    return v1 + 5.0 * np.log10(r_au * delta_au) + c1 * a + c2 * a * a


def elongation(obj_helio, obs_helio):
    """Sun-observer-object angle (rad)."""
    to_sun = -np.asarray(obs_helio)
    to_obj = np.asarray(obj_helio) - np.asarray(obs_helio)
    c = np.sum(to_sun * to_obj, axis=-1) / (np.linalg.norm(to_sun, axis=-1) * np.linalg.norm(to_obj, axis=-1))
    return np.arccos(np.clip(c, -1.0, 1.0))
