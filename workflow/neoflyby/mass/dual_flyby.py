"""Asteroid mass from the mutual deflection of a spacecraft pair (study 03 §5.3.2, Eqs. 13–16).

Geometry (the study's simplification, with one change): the node of the
flyby is put on the x axis of a heliocentric ecliptic frame; at the flyby
time T0 = 0 the asteroid is at the node and the two spacecraft are at
+flyby_km and -flyby_km from it (the asteroid passes between them) with
equal velocities. The study gives them velocities in the ecliptic and
perpendicular to x, of the magnitude that reproduces the tour's relative
speed; that is impossible whenever the asteroid's radial and out-of-plane
speeds already exceed the tour's relative speed (it happens on real tours),
so the spacecraft here fly the tour's own Lambert arrival velocity and sit
along the direction perpendicular to the relative velocity that is closest
to the x axis (the study's construction is kept for a scalar speed). The states are
propagated back to -T_c1 (true mass) and forward from there to +T_c2; the
inter-satellite range |x1 - x2| is sampled every ``cadence_s`` and Gaussian
noise of the LIDAR's single-measurement sigma is added.

Fit (Eq. 15): least squares over test masses z, first on a logarithmic grid,
then on a finer linear grid around the coarse minimum. The model ranges R_sc(t_i, z)
of every test mass come from one interpolant of the separation in the asteroid's GM
(:class:`ModelRanges`: a handful of propagations per flyby instead of one per test
mass, exact to the integrator's noise and checked against the truth propagation).
Model side, two modes (``model_side``):

- ``eq16`` (the study's, default): Eq. 16, R_bar_i(z) = R_sc(t_i, z) +
  N_s(sigma_ISR) - every evaluation of the cost at a test mass draws fresh
  ISR noise on the simulated measurements, so the cost itself is noisy in z
  and the noise variance in the residuals doubles;
- ``noise_free``: the model is the noise-free prediction R_sc(t_i, z) (the
  least-squares estimator; what a real orbit-determination fit does).

Sensitivity: identical initial-condition errors on both spacecraft at -T_c1
(sigma per component in position and velocity); the true closest-approach
distance is the periapsis of each spacecraft's two-body hyperbola about the
asteroid, read 100 s before T0 (:data:`PERIAPSIS_EVAL_S`: a constant of the
asteroid-spacecraft motion; the Sun's tide over those 100 s moves it by well
under a millimetre), averaged over the pair.

Units: km, km/s, s; masses kg; G in km^3 kg^-1 s^-2.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..constants import GM_SUN
from ..dynamics import dop853, models

G_KM3_KG_S2 = 6.67430e-20
RTOL = 1e-13
# Chebyshev-Lobatto nodes of the model ranges' interpolant in GM (ModelRanges; measured there)
N_NODES = 5
# the interpolant's check against the truth propagation of each flyby (km): 1e-4 mm, a ten-thousandth of the
# ISR noise; past it the fits propagate every test mass instead (estimate)
INTERPOLANT_TOL_KM = 1e-10


def _ctx(gm_ast: float):
    return models.make_ctx(params=np.array([GM_SUN, gm_ast]))


def _atol() -> np.ndarray:
    a = np.empty(18)
    a[0:3] = 1e-10     # spacecraft 2 relative to the asteroid: 0.1 micrometre
    a[3:6] = 1e-14
    a[6:9] = 1e-12     # separation: nm
    a[9:12] = 1e-16
    a[12:15] = 1e-6
    a[15:18] = 1e-12
    return a


def state_at_flyby(r_node_km, v_ast_kms, v_sc, flyby_km: float) -> np.ndarray:
    """The 18-state at T0 in the node-on-x frame (see module docstring).

    v_sc: the flyby relative speed (km/s, the study's construction: spacecraft velocity along y) or the
    spacecraft's heliocentric velocity vector (3,) in the input frame (the tour's Lambert arrival velocity).
    With a vector, the pair sits at +-flyby_km along the direction perpendicular to the relative velocity
    that is closest to the x axis, so both pass the asteroid at flyby_km on a straight line.
    """
    r = np.asarray(r_node_km, dtype=float)
    v = np.asarray(v_ast_kms, dtype=float)
    lam = np.arctan2(r[1], r[0])
    c, s = np.cos(-lam), np.sin(-lam)
    Rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    xa = np.array([np.hypot(r[0], r[1]), 0.0, r[2]])
    va = Rz @ v
    if np.ndim(v_sc) == 0:
        perp2 = float(v_sc) ** 2 - va[0] ** 2 - va[2] ** 2
        if perp2 < 0:
            raise ValueError(f"relative speed {float(v_sc):.3f} km/s is below the asteroid's out-of-track speed "
                             f"{np.sqrt(va[0] ** 2 + va[2] ** 2):.3f} km/s: no spacecraft speed along y gives it")
        w2 = np.array([0.0, va[1] + np.sqrt(perp2), 0.0]) - va
        n = np.array([1.0, 0.0, 0.0])
    else:
        w2 = Rz @ np.asarray(v_sc, dtype=float) - va
        u = w2 / np.linalg.norm(w2)
        n = np.array([1.0, 0.0, 0.0]) - u[0] * u
        if np.linalg.norm(n) < 1e-6:
            n = np.cross([0.0, 0.0, 1.0], u)
        n = n / np.linalg.norm(n)
    return np.concatenate([-flyby_km * n, w2, 2 * flyby_km * n, np.zeros(3), xa, va])


# Step limits around the flyby (|t| from T0, s): the flyby lasts about a second, and an
# adaptive step longer than that can jump over it without its error estimate noticing.
_ZONES = ((10.0, 0.01), (100.0, 0.2), (3000.0, 5.0))
_HMAX_FAR = 3600.0


def _breaks(t0_s: float, t1_s: float) -> list[tuple[float, float, float]]:
    """Segments (a, b, hmax) from t0 to t1 (either direction) with the zone step limits."""
    cuts = sorted({t0_s, t1_s, *[sgn * z for z, _ in _ZONES for sgn in (-1.0, 1.0)
                                 if min(t0_s, t1_s) < sgn * z < max(t0_s, t1_s)]})
    if t1_s < t0_s:
        cuts = cuts[::-1]
    segs = []
    for a, b in zip(cuts[:-1], cuts[1:]):
        mid = 0.5 * abs(a + b)
        h = _HMAX_FAR
        for z, hz in _ZONES[::-1]:
            if mid < z:
                h = hz
        segs.append((a, b, h))
    return segs


def _run(y0, t0_s: float, times: np.ndarray, gm_ast: float) -> np.ndarray:
    ctx = _ctx(gm_ast)
    atol = _atol()
    y = np.ascontiguousarray(y0, dtype=float)
    t_end = float(times[-1])
    out = np.empty((times.size, 18))
    k = 0
    for a, b, h in _breaks(t0_s, t_end):
        sgn = 1.0 if b > a else -1.0
        sel = [i for i in range(k, times.size) if sgn * (times[i] - a) > 0 and sgn * (times[i] - b) <= 0]
        g = np.ascontiguousarray(np.append(times[sel], b) if not sel or times[sel[-1]] != b else times[sel])
        Y, _, status = dop853.propagate_grid(models.DUAL_FLYBY, ctx, a, y, g, RTOL, atol, h, 50_000_000)
        if status != 0:
            raise RuntimeError(f"dual-flyby propagation failed (status {status})")
        out[sel] = Y[: len(sel)]
        k += len(sel)
        y = np.ascontiguousarray(Y[-1])
    return out


def propagate(y0, t0_s: float, t1_s: float, gm_ast: float) -> np.ndarray:
    """18-state at t1 from t0 (s from T0)."""
    return _run(y0, t0_s, np.array([t1_s], dtype=float), gm_ast)[-1]


def ranges_km(y0, t0_s: float, t_grid_s, gm_ast: float) -> np.ndarray:
    """Inter-satellite range (km) at the increasing times t_grid_s (> t0_s)."""
    return np.linalg.norm(separations_km(y0, t0_s, t_grid_s, gm_ast), axis=1)


def separations_km(y0, t0_s: float, t_grid_s, gm_ast: float) -> np.ndarray:
    """Separation vector x1 - x2 (km, (n, 3), node-on-x frame) at the increasing times t_grid_s (> t0_s)."""
    return _run(y0, t0_s, np.asarray(t_grid_s, dtype=float), gm_ast)[:, 6:9]


@dataclass(frozen=True)
class Flyby:
    """One dual flyby's geometry (03 section 5.3): the asteroid's heliocentric position at the node
    ``r_node_km`` (3,) and velocity ``v_ast_kms`` (3,) (km, km/s, ecliptic J2000), the spacecraft's relative
    speed (km/s) or heliocentric velocity (3,) ``v_sc`` (:func:`state_at_flyby`), the pair's flyby distance
    ``flyby_km`` (km) and the asteroid's mass ``mass_kg`` (kg)."""

    r_node_km: np.ndarray
    v_ast_kms: np.ndarray
    v_sc: object
    flyby_km: float
    mass_kg: float


@dataclass(frozen=True)
class Window:
    before_s: float = 86400.0        # T_c1
    after_s: float = 5 * 86400.0     # T_c2
    cadence_s: float = 60.0

    def grid(self) -> np.ndarray:
        n = int(np.floor((self.before_s + self.after_s) / self.cadence_s))
        return -self.before_s + self.cadence_s * np.arange(1, n + 1)


@dataclass(frozen=True)
class FitGrid:
    """Coarse logarithmic grid, then ``n_refine`` finer linear grids of ``n_fine`` points, each spanning
    the neighbours of the previous minimum (the study's grid-then-finer-grid, repeated until the grid
    step is well below the noise-limited error)."""

    log10_min: float = 4.0
    log10_max: float = 16.0
    n_coarse: int = 25
    n_fine: int = 11
    n_refine: int = 4
    n_nodes: int = N_NODES    # the model ranges' interpolant (ModelRanges); 0 propagates every test mass


MODEL_SIDES = ("eq16", "noise_free")


def cost(y0, t0, t_grid, measured, mass_kg: float, model_sigma_km: float = 0.0, rng=None,
         model=None) -> float:
    """Eq. 15 at test mass ``mass_kg``; with ``model_sigma_km`` > 0 the model side carries Eq. 16's fresh noise.

    ``model``: a :class:`ModelRanges` of the same (y0, t0, t_grid) to take R_sc(t, z) from (a cache);
    ``None`` propagates."""
    r = model(mass_kg) if model is not None else ranges_km(y0, t0, t_grid, G_KM3_KG_S2 * mass_kg)
    if model_sigma_km > 0.0:
        r = r + rng.normal(0.0, model_sigma_km, r.size)
    return float(np.sum((measured - r) ** 2))


class ModelRanges:
    """R_sc(t_i, z): the noise-free model ranges (km) of one flyby (initial 18-state y0 at t0 s, sample times
    t_grid_s) at a test mass z (kg) in [0, mass_max_kg].

    The model side of Eq. 15/16 depends on the test mass only, not on the noise realisation, so one flyby's
    fits (every noise run, both model sides) share one ModelRanges. Two ways to give R_sc(t, z):

    - ``n_nodes`` >= 3 (the default, :data:`N_NODES`): the *separation vector* x1 - x2 is interpolated in
      the asteroid's GM by a Chebyshev polynomial through ``n_nodes`` propagations at the Chebyshev-Lobatto
      nodes of [0, G mass_max_kg] (the first at GM = 0), and R_sc is the norm of the interpolated vector.
      Why this is exact to the integrator's own noise: at the fit's masses the pair's deflection is a small
      perturbation of a straight pass, mu = GM / (b v^2) <= 3e-5 at 1e16 kg, b = 1 km, v = 5 km/s, so the
      separation is a power series in GM whose terms fall by about mu each. The range is not interpolated
      directly: |d0 + GM s(t)| has complex singularities within |d0| / |s| of the real GM axis once the
      deflection (up to ~100 km at 1e16 kg) dwarfs the 2-km baseline, and a polynomial in GM then converges
      slowly (measured: 3e6 mm errors at 1 km with 5 or 6 nodes). Measured on the 2019 reference tour's
      five flybys at 1 and 9 km, 15 test masses from 1e4 to 1e16 kg, 60-s samples over 6 days
      (``tests/benchmarks/mass_interpolant.py``): interpolant minus propagation at most 5.3e-6 mm with 5
      nodes (7e-3 mm with 3), against ISR sigmas of 0.75-1 mm; the propagation's own noise floor (the
      deviation at the smallest masses, where the polynomial's error is nil) is 4e-8 to 2e-7 mm. The fit makes
      n_nodes propagations per flyby instead of one per distinct test mass (up to 242 per flyby of the 2019
      tour with the default grid), and
      :meth:`deviation_km` lets the caller check it against a propagation it has anyway (the truth).
    - ``n_nodes`` = 0: each distinct z is propagated (and cached): the reference the interpolant is tested
      against, and what to use for masses where mu is not small.

    ``n_propagations`` counts the propagations made. Units km, kg, s; frame the node-on-x frame of
    :func:`state_at_flyby`."""

    def __init__(self, y0, t0_s: float, t_grid_s, mass_max_kg: float, n_nodes: int | None = None):
        n_nodes = N_NODES if n_nodes is None else int(n_nodes)
        if n_nodes != 0 and n_nodes < 3:
            raise ValueError(f"n_nodes must be 0 (propagate every test mass) or >= 3, got {n_nodes}")
        if not (np.isfinite(mass_max_kg) and mass_max_kg > 0):
            raise ValueError(f"mass_max_kg must be a finite positive mass, got {mass_max_kg!r}")
        self.y0, self.t0, self.t = y0, float(t0_s), np.asarray(t_grid_s, dtype=float)
        self.mass_max = float(mass_max_kg)
        self.n_nodes = n_nodes
        self._cache: dict[float, np.ndarray] = {}
        self.n_calls = 0
        self._coef = None
        self.unperturbed_km = None
        if n_nodes:
            x = -np.cos(np.pi * np.arange(n_nodes) / (n_nodes - 1))        # -1 (GM = 0) ... +1 (mass_max)
            x[0], x[-1] = -1.0, 1.0
            gm = G_KM3_KG_S2 * self.mass_max * 0.5 * (x + 1.0)
            gm[0] = 0.0
            s0 = separations_km(self.y0, self.t0, self.t, 0.0)
            deltas = [np.zeros(s0.size)] + [(separations_km(self.y0, self.t0, self.t, g) - s0).ravel()
                                           for g in gm[1:]]
            self._s0 = s0
            self._coef = np.polynomial.chebyshev.chebfit(x, np.array(deltas), n_nodes - 1)
            self.unperturbed_km = np.linalg.norm(s0, axis=1)
            self.unperturbed_km.setflags(write=False)

    @property
    def n_propagations(self) -> int:
        return self.n_nodes if self.n_nodes else len(self._cache)

    def __call__(self, mass_kg: float) -> np.ndarray:
        self.n_calls += 1
        z = float(mass_kg)
        if not (0.0 <= z <= self.mass_max * (1.0 + 1e-12)):
            raise ValueError(f"test mass {z!r} kg is outside the model's range [0, {self.mass_max:g}] kg")
        if self.n_nodes:
            x = 2.0 * z / self.mass_max - 1.0
            d = np.polynomial.chebyshev.chebval(x, self._coef).reshape(self._s0.shape)
            return np.linalg.norm(self._s0 + d, axis=1)
        r = self._cache.get(z)
        if r is None:
            r = ranges_km(self.y0, self.t0, self.t, G_KM3_KG_S2 * z)
            r.setflags(write=False)
            self._cache[z] = r
        return r

    def deviation_km(self, mass_kg: float, ranges: np.ndarray) -> float:
        """Largest |R_sc(t_i, mass_kg) - ranges| (km): the check of the interpolant against a propagation."""
        return float(np.max(np.abs(self(mass_kg) - np.asarray(ranges))))



def fit_mass(y0, t0, t_grid, measured, grid: FitGrid, model_sigma_km: float = 0.0, rng=None,
             model: ModelRanges | None = None) -> float:
    """Grid then finer grid on the test mass (Eq. 15; Eq. 16 when model_sigma_km > 0). Returns kg.

    ``model``: a shared :class:`ModelRanges` of this flyby (same estimates, fewer propagations)."""
    model = model if model is not None else ModelRanges(y0, t0, t_grid, 10.0 ** grid.log10_max, grid.n_nodes)

    def e_of(z):
        return np.array([cost(y0, t0, t_grid, measured, m, model_sigma_km, rng, model) for m in z])

    z = np.logspace(grid.log10_min, grid.log10_max, grid.n_coarse)
    e = e_of(z)
    for _ in range(grid.n_refine):
        k = int(np.argmin(e))
        lo, hi = z[max(k - 1, 0)], z[min(k + 1, z.size - 1)]
        z = np.linspace(lo, hi, grid.n_fine)
        e = e_of(z)
    return float(z[int(np.argmin(e))])


def estimate(fb: Flyby, sigma_isr_mm: float, win: Window, grid: FitGrid, rng, n_runs: int, model_side="eq16",
             info: dict | None = None):
    """n_runs noise realisations of the flyby ``fb`` (:class:`Flyby`). Returns (estimates kg (n_runs,), signal mm).

    The model side comes from one :class:`ModelRanges` of this flyby, interpolated in GM with
    ``grid.n_nodes`` nodes and checked against the truth propagation at ``mass_kg``; when they differ by more
    than :data:`INTERPOLANT_TOL_KM` (or the true mass is outside the grid), every test mass is propagated
    instead. ``info`` (a dict, optional) receives ``model_dev_km`` (that difference; 0 when no interpolant was built),
    ``interpolated`` (bool: the fits used the interpolant) and ``n_propagations`` (of the model side).

    ``model_side``: ``eq16`` (fresh ISR noise on the model at every cost evaluation, the study's Eq. 16)
    or ``noise_free`` (see the module docstring). A tuple of sides (with a tuple of generators, one per
    side, in ``rng``) fits every side of this flyby against one shared :class:`ModelRanges` and returns
    ({side: estimates}, signal mm); each side's estimates are those of a call with that side alone.
    """
    sides = tuple(model_side) if isinstance(model_side, (tuple, list)) else (model_side,)
    rngs = tuple(rng) if isinstance(model_side, (tuple, list)) else (rng,)
    for side in sides:
        if side not in MODEL_SIDES:
            raise ValueError(f"model_side must be one of {MODEL_SIDES}, got {side!r}")
    if len(rngs) != len(sides):
        raise ValueError(f"one generator per model side: {len(sides)} sides, {len(rngs)} generators")
    mass_kg = fb.mass_kg
    yT0 = state_at_flyby(fb.r_node_km, fb.v_ast_kms, fb.v_sc, fb.flyby_km)
    gm = G_KM3_KG_S2 * mass_kg
    y0 = propagate(yT0, 0.0, -win.before_s, gm)
    t = win.grid()
    truth = ranges_km(y0, -win.before_s, t, gm)
    mass_max = 10.0 ** grid.log10_max
    model, dev = None, 0.0                  # dev stays 0 without an interpolant: the truth is its own propagation
    if grid.n_nodes and mass_kg <= mass_max:
        model = ModelRanges(y0, -win.before_s, t, mass_max, grid.n_nodes)
        dev = model.deviation_km(mass_kg, truth)
        unperturbed = model.unperturbed_km
        if not dev <= INTERPOLANT_TOL_KM:
            model = None
    if model is None:
        model = ModelRanges(y0, -win.before_s, t, max(mass_max, float(mass_kg)), 0)
        unperturbed = model(0.0)
    signal_mm = float(np.max(np.abs(truth - unperturbed)) * 1e6)
    sigma_km = sigma_isr_mm * 1e-6
    out = {}
    for side, g in zip(sides, rngs):
        est = np.empty(n_runs)
        for k in range(n_runs):
            meas = truth + g.normal(0.0, sigma_km, truth.size)
            est[k] = fit_mass(y0, -win.before_s, t, meas, grid, sigma_km if side == "eq16" else 0.0, g, model)
        out[side] = est
    if info is not None:
        info.update(model_dev_km=dev, interpolated=bool(model.n_nodes), n_propagations=model.n_propagations)
    if isinstance(model_side, (tuple, list)):
        return out, signal_mm
    return out[sides[0]], signal_mm


def periapsis_km(rel_r, rel_v, gm_ast: float) -> float:
    """Periapsis distance of the two-body hyperbola (rel state in km, km/s); impact parameter if gm = 0."""
    h = np.linalg.norm(np.cross(rel_r, rel_v))
    v2 = rel_v @ rel_v
    if gm_ast <= 0:
        return float(h / np.sqrt(v2))
    r = np.linalg.norm(rel_r)
    en = 0.5 * v2 - gm_ast / r
    e = np.sqrt(max(1.0 + 2.0 * en * h * h / gm_ast**2, 0.0))
    return float(h * h / gm_ast / (1.0 + e))


# the flyby-distance Monte Carlo reads each spacecraft's hyperbola about the asteroid this long before T0 (s):
# the two-body periapsis is a constant of the asteroid-spacecraft motion, and what else acts over the last
# 100 s — the Sun's tide, 2 GM_sun / r^3 x d ~ 8e-14 s^-2 x 1000 km, for ~0.2 mm — is far below the km-scale
# distances; it spares the two finest step zones of the encounter (test: against the propagation to T0)
PERIAPSIS_EVAL_S = 100.0


def flyby_distances(fb: Flyby, sigma_pos_km: float, sigma_vel_kms: float, win: Window, rng: np.random.Generator,
                    n_runs: int, eval_before_s: float = PERIAPSIS_EVAL_S) -> np.ndarray:
    """True closest-approach distance (km, mean of the pair) of the flyby ``fb`` for n_runs identical IC errors
    (1-sigma km, km/s) at -T_c1: the periapsis of each spacecraft's two-body hyperbola about the asteroid, read
    ``eval_before_s`` before the flyby (:data:`PERIAPSIS_EVAL_S`; 0 propagates to T0)."""
    gm = G_KM3_KG_S2 * fb.mass_kg
    yT0 = state_at_flyby(fb.r_node_km, fb.v_ast_kms, fb.v_sc, fb.flyby_km)
    y0 = propagate(yT0, 0.0, -win.before_s, gm)
    out = np.empty(n_runs)
    for k in range(n_runs):
        y = y0.copy()
        y[0:3] += rng.normal(0.0, sigma_pos_km, 3)      # both spacecraft shifted alike: d unchanged
        y[3:6] += rng.normal(0.0, sigma_vel_kms, 3)
        y1 = propagate(y, -win.before_s, -float(eval_before_s), gm)
        s2 = y1[0:3]
        w2 = y1[3:6]
        s1 = s2 + y1[6:9]
        w1 = w2 + y1[9:12]
        out[k] = 0.5 * (periapsis_km(s1, w1, gm) + periapsis_km(s2, w2, gm))
    return out


def most_likely(x: np.ndarray, n_grid: int) -> float:
    """Most likely value of a sample: the maximum of its Gaussian kernel density estimate (Scott's bandwidth)
    on ``n_grid`` points over the sample's range. (A histogram's fullest bin moves by a bin or two between
    seeds at 1000 runs; the density maximum does not.)"""
    from scipy.stats import gaussian_kde

    g = np.linspace(float(np.min(x)), float(np.max(x)), n_grid)
    return float(g[int(np.argmax(gaussian_kde(x)(g)))])
