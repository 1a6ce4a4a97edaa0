"""Orbit covariances of the orbit services in the pipeline's Cartesian state, by analytic Jacobians.

The services publish the covariance of their own element set at their solution epoch:

* JPL SBDB (``cov=mat``): cometary elements ``(e, q, tp, node, peri, i)`` — q in au, tp a TDB Julian date
  (days), angles in degrees;
* ESA NEOCC (``.ke0``/``.ke1``, OEF2.0 ``KEP``): Keplerian ``(a, e, i, node, peri, M)`` — au, degrees;
* NEODyS (``.eq0``/``.eq1``, OEF2.0 ``EQU``): equinoctial ``(a, h, k, p, q, lambda)`` with h = e sin(varpi),
  k = e cos(varpi), p = tan(i/2) sin(node), q = tan(i/2) cos(node), lambda the mean longitude (deg),
  varpi = node + peri;
* OEF2.0 ``CAR``: Cartesian (au, au/day).

All in the heliocentric ecliptic of J2000 (SBDB "ecliptic J2000", OEF ``ECLM J2000``), which is the
pipeline's ECLIPJ2000. :func:`to_cartesian` returns the state x = (r km, v km/s) and the Jacobian
J = dx/d(elements) in the service's units, so P_cart = J P_el J^T (linear mapping, study 02 Eq. 5).
Every Jacobian is written out analytically (chain rule through the Keplerian set; the tests compare
each with central differences). The equinoctial chain through (e, varpi, i, node) is singular at
e = 0 and i = 0, which no catalogued NEA reaches; the Keplerian one is regular for 0 < e < 1.

Non-gravitational parameters a service adds to its covariance (SBDB ``A1``/``A2``/``A3``, ``RHO``,
``AMRAT``; OEF ``LSP`` dimensions beyond 6) are marginalised: the 6x6 block of the orbital elements is
the covariance of the elements with the other parameters free (the marginal of a Gaussian), which is
what a ballistic propagation of the state can carry.

Units: mu in km^3/s^2; epochs TDB Julian dates; outputs km, km/s, km^2, km^2/s, km^2/s^2.
"""

from __future__ import annotations

import numpy as np

from .constants import AU_KM, DAY_S
from .elements import solve_kepler

DEG = np.pi / 180.0
KINDS = ("cometary", "keplerian", "equinoctial", "cartesian")


def _rotation(i, node, peri):
    """R (3x3, perifocal -> ecliptic) and its partials w.r.t. i, node, peri (radians)."""
    ci, si, cO, sO, cw, sw = np.cos(i), np.sin(i), np.cos(node), np.sin(node), np.cos(peri), np.sin(peri)

    def R_of(ci, si, cO, sO, cw, sw):
        return np.array([[cO * cw - sO * sw * ci, -cO * sw - sO * cw * ci, sO * si],
                         [sO * cw + cO * sw * ci, -sO * sw + cO * cw * ci, -cO * si],
                         [sw * si, cw * si, ci]])

    R = R_of(ci, si, cO, sO, cw, sw)
    # d/di: ci -> -si, si -> ci (on terms linear in ci, si)
    dRi = np.array([[sO * sw * si, sO * cw * si, sO * ci],
                    [-cO * sw * si, -cO * cw * si, -cO * ci],
                    [sw * ci, cw * ci, -si]])
    dRO = np.array([[-sO * cw - cO * sw * ci, sO * sw - cO * cw * ci, cO * si],
                    [cO * cw - sO * sw * ci, -cO * sw - sO * cw * ci, sO * si],
                    [0.0, 0.0, 0.0]])
    dRw = np.array([[-cO * sw - sO * cw * ci, -cO * cw + sO * sw * ci, 0.0],
                    [-sO * sw + cO * cw * ci, -sO * cw - cO * sw * ci, 0.0],
                    [cw * si, -sw * si, 0.0]])
    return R, dRi, dRO, dRw


def keplerian_state_jacobian(a_km, e, i_deg, node_deg, peri_deg, M_deg, mu):
    """State (6,) km, km/s and d(state)/d(a km, e, i deg, node deg, peri deg, M deg) (6, 6)."""
    i, node, peri, M = i_deg * DEG, node_deg * DEG, peri_deg * DEG, M_deg * DEG
    E = float(solve_kepler(M, e))
    cE, sE = np.cos(E), np.sin(E)
    eta = np.sqrt(1.0 - e * e)
    D = 1.0 - e * cE
    dE_dM = 1.0 / D
    dE_de = sE / D
    n = np.sqrt(mu / a_km**3)
    # perifocal position and velocity
    rp = np.array([a_km * (cE - e), a_km * eta * sE, 0.0])
    f = n * a_km / D                                   # sqrt(mu/a) / D
    vp = f * np.array([-sE, eta * cE, 0.0])
    # partials of rp, vp w.r.t. a, e, E
    drp_da = rp / a_km
    drp_dE = np.array([-a_km * sE, a_km * eta * cE, 0.0])
    drp_de_E = np.array([-a_km, -a_km * e / eta * sE, 0.0])
    df_dE = -f * e * sE / D
    df_de_E = f * cE / D
    dvp_da = -0.5 * vp / a_km                          # f ~ a^-1/2
    dvp_dE = df_dE * np.array([-sE, eta * cE, 0.0]) + f * np.array([-cE, -eta * sE, 0.0])
    dvp_de_E = df_de_E * np.array([-sE, eta * cE, 0.0]) + f * np.array([0.0, -e / eta * cE, 0.0])
    R, dRi, dRO, dRw = _rotation(i, node, peri)
    r, v = R @ rp, R @ vp
    J = np.zeros((6, 6))
    J[:3, 0], J[3:, 0] = R @ drp_da, R @ dvp_da
    J[:3, 1] = R @ (drp_de_E + drp_dE * dE_de)
    J[3:, 1] = R @ (dvp_de_E + dvp_dE * dE_de)
    J[:3, 2], J[3:, 2] = dRi @ rp * DEG, dRi @ vp * DEG
    J[:3, 3], J[3:, 3] = dRO @ rp * DEG, dRO @ vp * DEG
    J[:3, 4], J[3:, 4] = dRw @ rp * DEG, dRw @ vp * DEG
    J[:3, 5] = R @ (drp_dE * dE_dM) * DEG
    J[3:, 5] = R @ (dvp_dE * dE_dM) * DEG
    return np.concatenate([r, v]), J


def cometary_to_keplerian(el, epoch_tdb_jd: float, mu):
    """(e, q au, tp TDB JD, node, peri, i deg) -> (a km, e, i, node, peri, M deg) at the epoch, and the
    Jacobian d(keplerian)/d(cometary) (6, 6)."""
    e, q, tp, node, peri, inc = (float(x) for x in el)
    if not (0.0 <= e < 1.0 and q > 0.0):
        raise ValueError(f"cometary elements e = {e:.6g}, q = {q:.6g} au: not an ellipse")
    a_au = q / (1.0 - e)
    a = a_au * AU_KM
    n = np.sqrt(mu / a**3)                             # rad/s
    dt = (epoch_tdb_jd - tp) * DAY_S
    M = n * dt / DEG
    da_de = q / (1.0 - e) ** 2 * AU_KM
    da_dq = AU_KM / (1.0 - e)
    dn_da = -1.5 * n / a
    J = np.zeros((6, 6))
    J[0, 0], J[0, 1] = da_de, da_dq                     # a
    J[1, 0] = 1.0                                       # e
    J[2, 5] = 1.0                                       # i
    J[3, 3] = 1.0                                       # node
    J[4, 4] = 1.0                                       # peri
    J[5, 0] = dn_da * da_de * dt / DEG                  # M
    J[5, 1] = dn_da * da_dq * dt / DEG
    J[5, 2] = -n * DAY_S / DEG
    return np.array([a, e, inc, node, peri, M]), J


def equinoctial_to_keplerian(el):
    """(a au, h, k, p, q, lambda deg) -> (a km, e, i, node, peri, M deg) and the Jacobian (6, 6)."""
    a_au, h, k, p, q, lam = (float(x) for x in el)
    e = np.hypot(h, k)
    t = np.hypot(p, q)                                  # tan(i/2)
    varpi = np.arctan2(h, k)
    node = np.arctan2(p, q)
    inc = 2.0 * np.arctan(t)
    J = np.zeros((6, 6))
    J[0, 0] = AU_KM
    J[1, 1], J[1, 2] = h / e, k / e
    di_dt = 2.0 / (1.0 + t * t)
    J[2, 3], J[2, 4] = di_dt * p / t / DEG, di_dt * q / t / DEG
    dvarpi = np.array([k / e**2, -h / e**2]) / DEG      # d varpi / d(h, k), deg
    dnode = np.array([q / t**2, -p / t**2]) / DEG       # d node / d(p, q), deg
    J[3, 3:5] = dnode
    J[4, 1:3], J[4, 3:5] = dvarpi, -dnode               # peri = varpi - node
    J[5, 5], J[5, 1:3] = 1.0, -dvarpi                   # M = lambda - varpi
    kep = np.array([a_au * AU_KM, e, inc / DEG, node / DEG % 360.0, (varpi - node) / DEG % 360.0,
                    (lam - varpi / DEG) % 360.0])
    return kep, J


def to_cartesian(kind: str, el, epoch_tdb_jd: float, mu):
    """State (6,) km, km/s at the epoch and d(state)/d(el) (6, 6) for the element set ``kind`` (see the
    module docstring for the order and units of ``el``)."""
    el = np.asarray(el, dtype=float)
    if el.shape != (6,) or not np.all(np.isfinite(el)):
        raise ValueError(f"{kind} elements: expected 6 finite numbers, got {el!r}")
    if kind == "cartesian":
        S = np.diag([AU_KM] * 3 + [AU_KM / DAY_S] * 3)
        return S @ el, S
    if kind == "keplerian":
        kep, Jk = el * np.array([AU_KM, 1, 1, 1, 1, 1]), np.diag([AU_KM, 1, 1, 1, 1, 1.0])
    elif kind == "cometary":
        kep, Jk = cometary_to_keplerian(el, epoch_tdb_jd, mu)
    elif kind == "equinoctial":
        kep, Jk = equinoctial_to_keplerian(el)
    else:
        raise ValueError(f"element set {kind!r}: expected one of {KINDS}")
    if not 0.0 <= kep[1] < 1.0 or kep[0] <= 0:
        raise ValueError(f"{kind} elements give a = {kep[0] / AU_KM:.6g} au, e = {kep[1]:.6g}: not an ellipse")
    x, Jx = keplerian_state_jacobian(*kep, mu)
    return x, Jx @ Jk


def covariance_to_cartesian(kind: str, el, cov, epoch_tdb_jd: float, mu):
    """(state (6,), P (6, 6)) in km, km/s from a service covariance ``cov`` (n x n, n >= 6, element order
    first, then any non-gravitational parameters, which are marginalised). Raises ValueError on a
    covariance that is not square, not finite, or not symmetric positive semi-definite to round-off."""
    C = np.asarray(cov, dtype=float)
    if C.ndim != 2 or C.shape[0] != C.shape[1] or C.shape[0] < 6:
        raise ValueError(f"covariance: expected a square matrix of at least 6x6, got shape {C.shape}")
    if not np.all(np.isfinite(C)):
        raise ValueError("covariance: non-finite entries")
    C6 = C[:6, :6]
    asym = np.max(np.abs(C6 - C6.T)) / max(np.max(np.abs(C6)), 1e-300)
    if asym > 1e-8:
        raise ValueError(f"covariance: not symmetric (relative asymmetry {asym:.2g})")
    C6 = 0.5 * (C6 + C6.T)
    d = np.sqrt(np.clip(np.diag(C6), 1e-300, None))
    if np.linalg.eigvalsh(C6 / np.outer(d, d)).min() < -1e-8:
        raise ValueError("covariance: not positive semi-definite")
    x, J = to_cartesian(kind, el, epoch_tdb_jd, mu)
    P = J @ C6 @ J.T
    return x, 0.5 * (P + P.T)


def upper_triangle_to_full(values, n: int) -> np.ndarray:
    """A symmetric n x n matrix from its upper triangle listed row by row (OEF2.0 ``COV``/``NOR``)."""
    v = np.asarray(values, dtype=float)
    need = n * (n + 1) // 2
    if v.size != need:
        raise ValueError(f"upper triangle of a {n}x{n} matrix needs {need} numbers, got {v.size}")
    M = np.zeros((n, n))
    M[np.triu_indices(n)] = v
    return M + np.triu(M, 1).T
