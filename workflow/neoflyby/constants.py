"""Physical constants and DE421 gravitational parameters.

All GM values are in km^3/s^2: the DE4xx-series header constants (planetary
values as published with DE405; the Sun is k^2 exactly), converted from
au^3/day^2 with the DE421 astronomical unit (149597870.699626 km) and 86400 s/day.  The SPK file
shipped by ``skyfield-data`` carries positions only, so the constants live
here, once. Their residual mismatch with the DE421 integration is bounded
by the Mars test-particle check in the test suite (< 2 km over 2 years).

NAIF integer codes are used as keys: 1..9 planet-system barycentres,
10 Sun, 199/299/399/499 planet centres, 301 Moon, 3 Earth-Moon barycentre.
"""

from __future__ import annotations

AU_KM = 149597870.7  # IAU 2012 astronomical unit, used for *reporting* distances
AU_DE421_KM = 149597870.699626  # the au DE421 was integrated with
DAY_S = 86400.0
C_KMS = 299792.458
J2000_JD = 2451545.0

_GM_AU3_D2 = {  # DE421 header, au^3/day^2
    1: 0.4912547451450812e-10,
    2: 0.7243452486162703e-09,
    3: 0.8997011346712499e-09,  # Earth + Moon
    4: 0.9549535105779258e-10,
    5: 0.2825345909524226e-06,
    6: 0.8459715185680659e-07,
    7: 0.1292024916781969e-07,
    8: 0.1524358900784276e-07,
    9: 0.2188699765425970e-11,
    10: 0.2959122082855911e-03,
}
EMRAT = 81.300569074190619  # DE421 Earth/Moon mass ratio

_CONV = AU_DE421_KM**3 / DAY_S**2

GM_KM3_S2: dict[int, float] = {k: v * _CONV for k, v in _GM_AU3_D2.items()}
GM_KM3_S2[399] = GM_KM3_S2[3] * EMRAT / (1.0 + EMRAT)
GM_KM3_S2[301] = GM_KM3_S2[3] / (1.0 + EMRAT)
# Planet centres of single-body systems share the system GM.
GM_KM3_S2[199] = GM_KM3_S2[1]
GM_KM3_S2[299] = GM_KM3_S2[2]

GM_SUN = GM_KM3_S2[10]      # km^3/s^2, DE421
GM_EMB = GM_KM3_S2[3]       # Earth-Moon barycentre (Earth + Moon)
GM_EARTH = GM_KM3_S2[399]

# column names of a heliocentric ECLIPJ2000 state (km, km/s) in every artifact that stores one
STATE_COLS = ["x_km", "y_km", "z_km", "vx_kms", "vy_kms", "vz_kms"]

BODY_NAMES = {
    1: "mercury", 2: "venus", 3: "emb", 4: "mars", 5: "jupiter", 6: "saturn",
    7: "uranus", 8: "neptune", 9: "pluto", 10: "sun", 301: "moon", 399: "earth",
}
BODY_CODES = {v: k for k, v in BODY_NAMES.items()}


def sun_emb_mu() -> float:
    """Mass parameter mu = GM_EMB / (GM_Sun + GM_EMB) of the Sun-EMB CR3BP."""
    return GM_EMB / (GM_SUN + GM_EMB)
