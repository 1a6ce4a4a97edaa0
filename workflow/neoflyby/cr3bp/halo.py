"""Halo orbits about Sun-EMB L1/L2: Richardson guess, symmetric corrector, continuation.

All states are non-dimensional synodic (see :mod:`neoflyby.dynamics.cr3bp`).

1. Initial guess: Richardson's third-order analytic halo solution (Richardson
   1980, Celest. Mech. 22, 241), coefficients in the notation of Koon, Lo,
   Marsden & Ross, *Dynamical Systems, the Three-Body Problem and Space
   Mission Design*, sec. 6.4. Its coordinates are centred on the libration
   point, scaled by gamma (the point's distance from the EMB), with the axes
   of the synodic frame; class I (``m = 1``) and class II (``m = 3``).
2. Symmetric differential corrector: start on the x-z plane,
   (x0, 0, z0, 0, vy0, 0); propagate to the next y = 0 crossing and drive vx
   and vz there to zero by Newton steps on (x0, vy0) with z0 fixed, the
   crossing-time variation included (Howell 1984).
3. Continuation in amplitude: z0 is the family parameter. The configured
   size fixes three extents but a halo family has one parameter, so z0 is
   chosen to minimise the sum of squared *relative* errors of the three
   extents (x, y, z ranges of the orbit); each extent's error is reported.
   Natural-parameter continuation from the Richardson guess at the
   configured z amplitude (at most RICHARDSON_MAX_AZ = 0.3 gamma; above it the
   guess is made there and the family continued, its z0 scaled), then a
   bounded scalar minimisation over z0. An orbit that is not a halo about the
   point (farther than 2 gamma from it, or across the EMB's x) is refused.
4. Monodromy matrix from the full-period STM; its eigenvalues; the stability
   index nu = (|lambda_max| + 1/|lambda_max|) / 2.

Family naming: "northern" when the orbit's largest |z| excursion is at
positive z (the class that reaches further above the ecliptic), "southern"
its mirror image (z -> -z).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..dynamics import cr3bp


def richardson_coefficients(mu: float, lpoint: str) -> dict:
    xL, g = cr3bp.collinear_point(lpoint, mu)
    s = 1.0 if lpoint == "L1" else -1.0

    def c(n):
        return (s**n * mu + (-1) ** n * (1 - mu) * g ** (n + 1) / (1 - s * g) ** (n + 1)) / g**3

    c2, c3, c4 = c(2), c(3), c(4)
    lam = np.sqrt(0.5 * (2 - c2 + np.sqrt((c2 - 2) ** 2 + 4 * (c2 - 1) * (1 + 2 * c2))))
    k = 2 * lam / (lam**2 + 1 - c2)
    delta = lam**2 - c2
    d1 = 3 * lam**2 / k * (k * (6 * lam**2 - 1) - 2 * lam)
    d2 = 8 * lam**2 / k * (k * (11 * lam**2 - 1) - 2 * lam)
    a21 = 3 * c3 * (k**2 - 2) / (4 * (1 + 2 * c2))
    a22 = 3 * c3 / (4 * (1 + 2 * c2))
    a23 = -3 * c3 * lam / (4 * k * d1) * (3 * k**3 * lam - 6 * k * (k - lam) + 4)
    a24 = -3 * c3 * lam / (4 * k * d1) * (2 + 3 * k * lam)
    b21 = -3 * c3 * lam / (2 * d1) * (3 * k * lam - 4)
    b22 = 3 * c3 * lam / d1
    d21 = -c3 / (2 * lam**2)
    a31 = (-9 * lam / (4 * d2) * (4 * c3 * (k * a23 - b21) + k * c4 * (4 + k**2))
           + (9 * lam**2 + 1 - c2) / (2 * d2) * (3 * c3 * (2 * a23 - k * b21) + c4 * (2 + 3 * k**2)))
    a32 = -1 / d2 * (9 * lam / 4 * (4 * c3 * (k * a24 - b22) + k * c4)
                     + 1.5 * (9 * lam**2 + 1 - c2) * (c3 * (k * b22 + d21 - 2 * a24) - c4))
    b31 = 3 / (8 * d2) * (8 * lam * (3 * c3 * (k * b21 - 2 * a23) - c4 * (2 + 3 * k**2))
                          + (9 * lam**2 + 1 + 2 * c2) * (4 * c3 * (k * a23 - b21) + k * c4 * (4 + k**2)))
    b32 = 1 / d2 * (9 * lam * (c3 * (k * b22 + d21 - 2 * a24) - c4)
                    + 3 / 8 * (9 * lam**2 + 1 + 2 * c2) * (4 * c3 * (k * a24 - b22) + k * c4))
    d31 = 3 / (64 * lam**2) * (4 * c3 * a24 + c4)
    d32 = 3 / (64 * lam**2) * (4 * c3 * (a23 - d21) + c4 * (4 + k**2))
    den = 2 * lam * (lam * (1 + k**2) - 2 * k)
    s1 = (1.5 * c3 * (2 * a21 * (k**2 - 2) - a23 * (k**2 + 2) - 2 * k * b21)
          - 3 / 8 * c4 * (3 * k**4 - 8 * k**2 + 8)) / den
    s2 = (1.5 * c3 * (2 * a22 * (k**2 - 2) + a24 * (k**2 + 2) + 2 * k * b22 + 5 * d21)
          + 3 / 8 * c4 * (12 - k**2)) / den
    l1 = -1.5 * c3 * (2 * a21 + a23 + 5 * d21) - 3 / 8 * c4 * (12 - k**2) + 2 * lam**2 * s1
    l2 = 1.5 * c3 * (a24 - 2 * a22) + 9 / 8 * c4 + 2 * lam**2 * s2
    return dict(xL=xL, gamma=g, c2=c2, c3=c3, c4=c4, lam=lam, k=k, delta=delta, a21=a21, a22=a22, a23=a23,
                a24=a24, a31=a31, a32=a32, b21=b21, b22=b22, b31=b31, b32=b32, d21=d21, d31=d31, d32=d32,
                s1=s1, s2=s2, l1=l1, l2=l2)


def richardson_guess(mu: float, lpoint: str, az_nd: float, klass: int = 1):
    """Synodic state at tau1 = 0 (on the x-z plane) and period guess, for z amplitude az_nd.

    az_nd is the Richardson amplitude A_z in synodic length units.
    """
    C = richardson_coefficients(mu, lpoint)
    g = C["gamma"]
    Az = az_nd / g
    Ax2 = -(C["l2"] * Az**2 + C["delta"]) / C["l1"]
    if Ax2 <= 0:
        raise ValueError(f"z amplitude {az_nd} is below the halo bifurcation")
    Ax = np.sqrt(Ax2)
    nu = 1 + C["s1"] * Ax**2 + C["s2"] * Az**2
    dm = 2 - klass
    t1 = 0.0
    x = (C["a21"] * Ax**2 + C["a22"] * Az**2 - Ax * np.cos(t1) + (C["a23"] * Ax**2 - C["a24"] * Az**2) * np.cos(2 * t1)
         + (C["a31"] * Ax**3 - C["a32"] * Ax * Az**2) * np.cos(3 * t1))
    z = dm * Az * np.cos(t1) + dm * C["d21"] * Ax * Az * (np.cos(2 * t1) - 3) + dm * (C["d32"] * Az * Ax**2 - C["d31"] * Az**3) * np.cos(3 * t1)
    w = C["lam"] * nu
    vy = w * (C["k"] * Ax * np.cos(t1) + 2 * (C["b21"] * Ax**2 - C["b22"] * Az**2) * np.cos(2 * t1)
              + 3 * (C["b31"] * Ax**3 - C["b32"] * Ax * Az**2) * np.cos(3 * t1))
    state = np.array([C["xL"] + g * x, 0.0, g * z, 0.0, g * vy, 0.0])
    return state, 2 * np.pi / w


def correct(state0, mu, tol=1e-12, max_iter=50):
    """Symmetric corrector at fixed z0. Returns (state0, half_period, iterations)."""
    s = np.array(state0, dtype=float)
    s[[1, 3, 5]] = 0.0
    for it in range(1, max_iter + 1):
        t, sf, Phi = cr3bp.next_crossing(s, mu, t_min=0.5, t_max=6.0, stm=True)
        vx, vz = sf[3], sf[5]
        if max(abs(vx), abs(vz)) < tol:
            return s, t, it
        acc = np.empty(6)
        cr3bp.rhs(0.0, sf, acc, np.array([mu]))
        vy = sf[4]
        A = np.array([[Phi[3, 0], Phi[3, 4]], [Phi[5, 0], Phi[5, 4]]])
        A -= np.outer([acc[3], acc[5]], [Phi[1, 0], Phi[1, 4]]) / vy
        dx, dvy = np.linalg.solve(A, [-vx, -vz])
        s[0] += dx
        s[4] += dvy
    raise RuntimeError(f"halo corrector did not converge in {max_iter} iterations (|vx|={abs(vx):.2e}, |vz|={abs(vz):.2e})")


@dataclass
class Halo:
    lpoint: str
    family: str
    mu: float
    state0: np.ndarray
    period: float
    corrector_iterations: int
    extents_nd: np.ndarray = field(default=None)
    jacobi: float = np.nan
    monodromy: np.ndarray = field(default=None)
    eigenvalues: np.ndarray = field(default=None)
    stability_index: float = np.nan
    closure_err: float = np.nan
    jacobi_drift: float = np.nan
    samples: np.ndarray = field(default=None)
    sample_times: np.ndarray = field(default=None)


def analyse(lpoint, state0, half_period, mu, iterations, n_samples=2001) -> Halo:
    """Full-period propagation: extents, Jacobi drift, closure, monodromy, stability."""
    T = 2 * half_period
    t = np.linspace(0.0, T, n_samples)
    Y = cr3bp.sample(state0, t, mu, stm=True)
    X = Y[:, :6]
    M = Y[-1, 6:].reshape(6, 6)
    ext = X[:, :3].max(axis=0) - X[:, :3].min(axis=0)
    C = cr3bp.jacobi_constant(X, mu)
    ev = np.linalg.eigvals(M)
    lam = np.max(np.abs(ev))
    fam = "northern" if X[:, 2].max() > -X[:, 2].min() else "southern"
    return Halo(lpoint=lpoint, family=fam, mu=mu, state0=np.asarray(state0, float), period=T,
                corrector_iterations=iterations, extents_nd=ext, jacobi=float(C[0]), monodromy=M, eigenvalues=ev,
                stability_index=0.5 * (lam + 1 / lam), closure_err=float(np.max(np.abs(X[-1] - X[0]))),
                jacobi_drift=float(np.max(np.abs(C - C[0]))), samples=X, sample_times=t)


def halo_for_extents(lpoint: str, mu: float, length_unit_km: float, extents_km, family: str = "northern",
                     weights=(1.0, 1.0, 1.0)):
    """Corrected halo whose extents best match ``extents_km`` = (x, y, z) ranges, in km.

    See the module docstring for the matching criterion; ``weights`` weigh the
    three squared relative errors, so (0, 0, 1) matches the z range alone
    (then x and y may be NaN). Returns :class:`Halo`.
    """
    w = np.asarray(weights, dtype=float)
    from scipy.optimize import minimize_scalar

    target = np.asarray(extents_km, dtype=float) / length_unit_km
    if family not in ("northern", "southern"):
        raise ValueError(f"family must be 'northern' or 'southern', not {family!r}")
    # Richardson's amplitude is about half the z range; the class does not matter
    # here because the requested family is taken by mirroring at the end. Above RICHARDSON_MAX_AZ (in units
    # of gamma) the third-order guess is too far off for the corrector, which can then converge on an orbit
    # that is no halo at all (a z range of 1.6 million km about L2 gave a one-year heliocentric orbit): the
    # guess is made at that amplitude and the family continued from it (``solve`` below), its z0 scaled.
    _, gamma = cr3bp.collinear_point(lpoint, mu)
    az = 0.5 * target[2]
    az_guess = min(az, RICHARDSON_MAX_AZ * gamma)
    guess, _ = richardson_guess(mu, lpoint, az_guess, 1)
    s, th, it = correct(guess, mu)
    z_scale = az / az_guess
    cache = {}

    def solve(z0):
        key = round(float(z0), 14)
        if key not in cache:
            nonlocal s
            # natural-parameter continuation: steps of at most 5 % in z0 from the last converged orbit
            n_steps = max(1, int(np.ceil(abs(z0 - s[2]) / (0.05 * abs(s[2])))))
            for z in np.linspace(s[2], z0, n_steps + 1)[1:]:
                trial = s.copy()
                trial[2] = z
                try:
                    s_c, th_c, it_c = correct(trial, mu)
                except RuntimeError as e:
                    raise ValueError(f"{lpoint} halo family: the continuation to the z range asked for "
                                     f"({target[2] * length_unit_km:.0f} km) stopped at z0 = "
                                     f"{s[2] * length_unit_km:.0f} km ({e}): the family, continued in z0, does "
                                     f"not reach the extents {list(extents_km)} km (a fold in z0 or its "
                                     f"end); choose smaller extents (halo.extents_km in the config)") from e
                s = s_c
            t = np.linspace(0.0, 2 * th_c, 801)
            X = cr3bp.sample(s_c, t, mu)
            ext = X[:, :3].max(axis=0) - X[:, :3].min(axis=0)
            cache[key] = (s_c, th_c, it_c, ext)
        return cache[key]

    def cost(z0):
        ext = solve(z0)[3]
        rel = np.where(w > 0, ext / np.where(w > 0, target, 1.0) - 1.0, 0.0)
        return float(np.sum(w * rel**2))

    z_start = s[2] * z_scale
    lo, hi = sorted((0.6 * z_start, 1.4 * z_start))
    res = minimize_scalar(cost, bounds=(lo, hi), method="bounded", options={"xatol": 1e-9})
    s_best, th_best, it_best, _ = solve(res.x)
    h = analyse(lpoint, s_best, th_best, mu, it_best)
    check_about_the_point(h, lpoint, mu, length_unit_km, extents_km)
    return h if h.family == family else mirror(h)


RICHARDSON_MAX_AZ = 0.3     # largest z amplitude (units of gamma) at which the third-order guess is used directly
MAX_REACH_GAMMA = 2.0       # a halo of the family stays within this many gamma of its libration point


def check_about_the_point(h: Halo, lpoint: str, mu: float, length_unit_km: float, extents_km) -> None:
    """Refuse a corrected orbit that is not a halo about ``lpoint``: one that goes farther than
    ``MAX_REACH_GAMMA`` times the point's distance from the smaller primary (gamma) from the point, or
    crosses the plane x = 1 - mu through that primary (the EMB) to the other point's side. The symmetric
    corrector only asks for a periodic orbit symmetric about the x-z plane, which a heliocentric orbit also
    is. Raises ValueError naming the extents asked for (km)."""
    xL, g = cr3bp.collinear_point(lpoint, mu)
    X = h.samples[:, :3]
    reach = float(np.max(np.linalg.norm(X - np.array([xL, 0.0, 0.0]), axis=1)))
    side = np.sign(xL - (1.0 - mu))
    crosses = bool(np.any(np.sign(X[:, 0] - (1.0 - mu)) != side))
    if reach > MAX_REACH_GAMMA * g or crosses:
        raise ValueError(
            f"{lpoint}: the orbit corrected for the extents {list(extents_km)} km is not a halo about {lpoint}: "
            f"it goes {reach * length_unit_km:.4g} km from the point (a halo stays within {MAX_REACH_GAMMA:g} "
            f"gamma = {MAX_REACH_GAMMA * g * length_unit_km:.4g} km)"
            + (" and crosses to the other side of the Earth-Moon barycentre" if crosses else "")
            + f", period {h.period:.4g} (non-dimensional); choose smaller extents (halo.extents_km in the config)")


def mirror(h: Halo) -> Halo:
    """The southern (northern) twin of a halo: z -> -z, vz -> -vz."""
    s = h.state0.copy()
    s[2] = -s[2]
    s[5] = -s[5]
    return analyse(h.lpoint, s, h.period / 2, h.mu, h.corrector_iterations)
