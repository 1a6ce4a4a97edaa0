"""Cramér-Rao bound of the dual-flyby mass estimate, independent of the mass stage (issue 33; study 03 section
5.3.2, Eqs. 13-16).

The information the range measurements carry about the asteroid's GM does not depend on how an estimator uses
them, so this bound holds for both model sides of the pipeline (Eq. 16's noisy model and the noise-free one)
and for any unbiased estimator. It shares no code with ``neoflyby.mass``: its own dynamics and its own
sensitivities (scipy's DOP853 on the variational equations), and a closed form to check them.

Model (study 03 Eq. 14; frame: heliocentric ecliptic J2000 axes, km, km/s, seconds of TDB from the flyby epoch
T0): the Sun (``GM_SUN``) and the asteroid (point mass, GM) act on the two spacecraft, the Sun alone on the
asteroid. The spacecraft states are integrated relative to the asteroid, ``s_k = x_k - x_a``, with the Sun as a
tidal term, so the millimetre signal is never a difference of 1-AU positions. At T0 the asteroid is at
``r_ast``/``v_ast`` and the spacecraft at ``x_a +- b n`` with the common velocity ``v_ast + w`` (``n`` a unit
vector normal to the relative velocity ``w``; study 03: "at t = T0 both spacecraft are along the x axis ... at
the desired distance of 1 km"). The states are propagated back to -T_c1 with the true mass, and the
measurement ``R_i = |s_1(t_i) - s_2(t_i)| + w_i``, ``w_i ~ N(0, sigma^2)`` i.i.d., is taken at the instants t_i
from -T_c1 to +T_c2 (M: "at each timestep ... normally distributed noise terms ... were added").

Parameters and tiers (``crb``): ``gm`` alone (the pipeline's estimator: initial states at -T_c1 known exactly);
``gm+relative``: also the pair's relative state at -T_c1 (to be learnt from the same ranges, no prior);
``gm+common``: also the pair's common offset from the asteroid at -T_c1 with a Gaussian prior (study 03: the
same initial-condition error on both spacecraft, 5 km and 10 cm/s per component), a Bayesian bound. The
sensitivities ``J = dR/d(theta)`` come from the variational equations integrated with the nominal states from
-T_c1 (initial sensitivities 0 for GM, identity for the states); the Fisher matrix is ``J^T J / sigma^2`` (plus
the prior's inverse) and the bound on the relative mass error is ``sqrt((F^-1)_gm,gm) / GM`` (G is exact, so
sigma_M / M = sigma_GM / GM), computed as the Schur complement of the nuisance block with its pseudo-inverse
(a range cannot see a rotation of the pair, so that block is singular without a prior). To first order in GM / (b v^2) (< 1e-9 here) ``J`` does not depend on GM, so the
bound falls exactly as 1/M.

Check (``straight_line_dr_dgm``): without the Sun and to first order in GM, a straight-line pass gives the
range sensitivity in closed form; far after the flyby it tends to -4 t / (b v).
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy.integrate import solve_ivp

from .. import artifacts
from ..io import read_meta

GM_SUN = 1.32712440041e11   # km^3/s^2 (DE421's value to 11 digits: the bound needs no more)
G_KM = 6.67430e-20          # km^3 kg^-1 s^-2 (CODATA 2018)


@dataclasses.dataclass(frozen=True)
class Flyby:
    """One dual-flyby geometry at T0 (heliocentric ecliptic axes; km, km/s).

    ``r_ast``, ``v_ast``: the asteroid's state; ``w``: the spacecraft's velocity relative to the asteroid (both
    spacecraft have it); ``n``: unit vector normal to ``w``, spacecraft 1 at ``+b n``, spacecraft 2 at ``-b n``;
    ``b_km``: the flyby distance of each (km); ``before_s``, ``after_s``: T_c1 and T_c2 (s)."""

    r_ast: np.ndarray
    v_ast: np.ndarray
    w: np.ndarray
    n: np.ndarray
    b_km: float
    before_s: float = 86400.0
    after_s: float = 5 * 86400.0

    @staticmethod
    def study(v_rel_kms: float, b_km: float = 1.0, r_au: float = 1.0, before_s: float = 86400.0,
              after_s: float = 5 * 86400.0) -> "Flyby":
        """The study's construction (03 section 5.3.2): node on +x at ``r_au``, the asteroid on a circular orbit
        (velocity along +y), the spacecraft on the x axis at +-b with a relative velocity along +y."""
        r = r_au * 1.495978707e8
        vc = np.sqrt(GM_SUN / r)
        return Flyby(np.array([r, 0.0, 0.0]), np.array([0.0, vc, 0.0]), np.array([0.0, v_rel_kms, 0.0]),
                     np.array([1.0, 0.0, 0.0]), float(b_km), before_s, after_s)


def _grav_grad(r: np.ndarray, mu: float) -> np.ndarray:
    """d(-mu r/|r|^3)/dr (3x3; 1/s^2)."""
    d = np.linalg.norm(r)
    return -mu * (np.eye(3) / d**3 - 3.0 * np.outer(r, r) / d**5)


def _acc(x: np.ndarray, mu: float) -> np.ndarray:
    return -mu * x / np.linalg.norm(x) ** 3


def _nominal_rhs(gm: float, gm_sun: float):
    def f(t, y):
        s1, s2, xa = y[0:6], y[6:12], y[12:18]
        a_sun = _acc(xa[:3], gm_sun)
        out = np.empty(18)
        for k, s in ((0, s1), (6, s2)):
            out[k:k + 3] = s[3:]
            out[k + 3:k + 6] = _acc(xa[:3] + s[:3], gm_sun) - a_sun + _acc(s[:3], gm)
        out[12:15] = xa[3:]
        out[15:18] = a_sun
        return out
    return f


def _full_rhs(gm: float, gm_sun: float):
    """Nominal states (18) + dS_k/dGM (2 x 6) + Phi_k = ds_k/ds_k(-T_c1) (2 x 36)."""
    nom = _nominal_rhs(gm, gm_sun)

    def f(t, y):
        out = np.empty_like(y)
        out[:18] = nom(t, y[:18])
        xa = y[12:15]
        for k in range(2):
            s = y[6 * k: 6 * k + 3]
            A = _grav_grad(xa + s, gm_sun) + _grav_grad(s, gm)
            S = y[18 + 6 * k: 24 + 6 * k]
            out[18 + 6 * k: 21 + 6 * k] = S[3:]
            out[21 + 6 * k: 24 + 6 * k] = A @ S[:3] - s / np.linalg.norm(s) ** 3
            P = y[30 + 36 * k: 66 + 36 * k].reshape(6, 6)
            dP = np.empty((6, 6))
            dP[:3] = P[3:]
            dP[3:] = A @ P[:3]
            out[30 + 36 * k: 66 + 36 * k] = dP.ravel()
        return out
    return f


def _segments(fb: Flyby) -> list[tuple[float, float]]:
    """Integration segments with a boundary at T0 and at +-50 b/v, the pass's own two flown with
    :func:`_max_step` (a step must not jump the ~b/v-long pulse: a propagation of the states alone, whose error
    control hardly sees the asteroid, otherwise does)."""
    tc = 50.0 * fb.b_km / np.linalg.norm(fb.w)
    return [(-fb.before_s, -tc), (-tc, 0.0), (0.0, tc), (tc, fb.after_s)]


def _max_step(fb: Flyby, a: float, b: float) -> float:
    """b/(20 v) inside the pass's segments, unbounded elsewhere (s)."""
    tc = 50.0 * fb.b_km / np.linalg.norm(fb.w)
    return fb.b_km / (20.0 * np.linalg.norm(fb.w)) if max(abs(a), abs(b)) <= tc * (1 + 1e-12) else np.inf


def initial_states(fb: Flyby, gm: float, gm_sun: float = GM_SUN, rtol: float = 1e-12) -> np.ndarray:
    """The 18-vector [s1, s2, x_a] at -T_c1, propagated back from T0 with the true GM (km, km/s)."""
    y = np.concatenate([np.r_[fb.b_km * fb.n, fb.w], np.r_[-fb.b_km * fb.n, fb.w], np.r_[fb.r_ast, fb.v_ast]])
    f = _nominal_rhs(gm, gm_sun)
    for a, b in reversed([seg for seg in _segments(fb) if seg[1] <= 0.0]):   # T0 -> -50 b/v -> -T_c1
        r = solve_ivp(f, (b, a), y, method="DOP853", rtol=rtol, atol=1e-12, max_step=_max_step(fb, a, b))
        if not r.success:
            raise RuntimeError(f"backward propagation failed: {r.message}")
        y = r.y[:, -1]
    return y


def sensitivities(fb: Flyby, gm: float, times_s: np.ndarray, gm_sun: float = GM_SUN,
                  rtol: float = 1e-11) -> dict:
    """Range and its partials at ``times_s`` (s from T0, within [-T_c1, T_c2], ascending): ``range_km`` (N),
    ``dr_dgm`` (N; km per km^3/s^2), ``dr_ds1``, ``dr_ds2`` (N x 6: per km and km/s of each spacecraft's state
    relative to the asteroid at -T_c1)."""
    t = np.asarray(times_s, dtype=float)
    if t.ndim != 1 or len(t) == 0 or np.any(np.diff(t) <= 0):
        raise ValueError("times_s: a non-empty ascending 1-D array")
    if t[0] < -fb.before_s - 1e-9 or t[-1] > fb.after_s + 1e-9:
        raise ValueError(f"times_s: outside [-{fb.before_s:g}, {fb.after_s:g}] s")
    y0 = np.concatenate([initial_states(fb, gm, gm_sun), np.zeros(12), np.eye(6).ravel(), np.eye(6).ravel()])
    f = _full_rhs(gm, gm_sun)
    atol = np.full(len(y0), 1e-12)
    states = np.empty((len(t), len(y0)))
    y = y0
    for a, b in _segments(fb):
        r = solve_ivp(f, (a, b), y, method="DOP853", rtol=rtol, atol=atol, dense_output=True,
                      max_step=_max_step(fb, a, b))
        if not r.success:
            raise RuntimeError(f"forward propagation failed: {r.message}")
        sel = (t >= a) & ((t < b) if b < fb.after_s else (t <= b))
        if sel.any():
            states[sel] = r.sol(t[sel]).T     # DOP853's 7th-order dense output
        y = r.y[:, -1]
    d = states[:, 0:3] - states[:, 6:9]
    rng = np.linalg.norm(d, axis=1)
    u = d / rng[:, None]
    dgm = np.einsum("ij,ij->i", u, states[:, 18:21] - states[:, 24:27])
    P1 = states[:, 30:66].reshape(-1, 6, 6)[:, :3, :]
    P2 = states[:, 66:102].reshape(-1, 6, 6)[:, :3, :]
    return {"range_km": rng, "dr_dgm": dgm, "dr_ds1": np.einsum("ij,ijk->ik", u, P1),
            "dr_ds2": -np.einsum("ij,ijk->ik", u, P2)}


def crb(sens: dict, gm: float, sigma_km: float, tier: str = "gm", prior_pos_km: float = 5.0,
        prior_vel_kms: float = 1e-4) -> float:
    """Lower bound on the relative error sigma_GM / GM (= sigma_M / M) of any unbiased estimate from the ranges of
    ``sens`` (:func:`sensitivities`) with i.i.d. Gaussian noise ``sigma_km``. ``tier``: ``gm`` (states known),
    ``gm+relative`` (the pair's relative state at -T_c1 unknown, no prior), ``gm+common`` (their common offset
    from the asteroid unknown with the Gaussian prior ``prior_pos_km`` / ``prior_vel_kms`` per component)."""
    if sigma_km <= 0 or gm <= 0:
        raise ValueError("sigma_km and gm must be positive")
    j_gm = sens["dr_dgm"][:, None]
    if tier == "gm":
        J, prior = j_gm, None
    elif tier == "gm+relative":      # s1 = c + delta/2, s2 = c - delta/2 with c known
        J, prior = np.hstack([j_gm, 0.5 * (sens["dr_ds1"] - sens["dr_ds2"])]), None
    elif tier == "gm+common":        # s1 = c + delta/2, s2 = c - delta/2 with delta known, c ~ prior
        J = np.hstack([j_gm, sens["dr_ds1"] + sens["dr_ds2"]])
        prior = np.diag(np.r_[0.0, np.full(3, prior_pos_km ** -2), np.full(3, prior_vel_kms ** -2)])
    else:
        raise ValueError(f"tier {tier!r}: expected gm, gm+relative or gm+common")
    # scale the columns so the Fisher matrix is well conditioned (GM partials ~1e5, velocity partials ~1e5 s)
    scale = np.linalg.norm(J, axis=0)
    scale[scale == 0] = 1.0
    Js = J / scale
    F = Js.T @ Js / sigma_km ** 2
    if prior is not None:
        F = F + prior / np.outer(scale, scale)
    # the GM information left after the nuisance parameters (Schur complement); directions of the nuisance that
    # the ranges cannot see at all (a range is blind to a rotation of the pair) are dropped by the pseudo-inverse
    info = F[0, 0] - (F[0, 1:] @ np.linalg.pinv(F[1:, 1:], rcond=1e-12, hermitian=True) @ F[1:, 0]
                      if F.shape[0] > 1 else 0.0)
    if not info > 0:
        raise ValueError(f"tier {tier!r}: GM is not identifiable from these ranges")
    return float(1.0 / np.sqrt(info) / scale[0] / gm)


def straight_line_dr_dgm(b_km: float, v_kms: float, times_s, before_s: float) -> np.ndarray:
    """dR/dGM (km per km^3/s^2) of a symmetric pair (+-b n, common relative velocity v normal to n) passing a point
    mass on straight lines, no Sun, to first order in GM, with the states fixed at -``before_s``: the closed form
    of R = |d|, d = s_1 - s_2, d(s_k)/dGM = -int_{-T}^{t} (t - tau) (rho_k + w tau) / |rho_k + w tau|^3 d tau."""
    t = np.asarray(times_s, dtype=float)
    b, v = float(b_km), float(v_kms)

    def i0(x):
        return x / (b * b * np.sqrt(b * b + v * v * x * x))

    def i1(x):
        return -1.0 / (v * v * np.sqrt(b * b + v * v * x * x))

    T = -float(before_s)
    return -2.0 * b * (t * (i0(t) - i0(T)) - (i1(t) - i1(T)))


def ode45_instants(fb: Flyby, gm: float, rtol: float = 1e-3, atol: float = 1e-6, max_step_s: float | None = None,
                   refine: int = 1, gm_sun: float = GM_SUN) -> np.ndarray:
    """The instants (s from T0) at which a Dormand-Prince 5(4) integration with MATLAB ode45's default settings
    (RelTol 1e-3, AbsTol 1e-6, MaxStep a tenth of the span; ``refine`` output points per step, ode45's default 4)
    of the study's heliocentric Eq. 14 (km, km/s, s; the two spacecraft and the asteroid) from -T_c1 to T_c2
    takes its steps: the sampling-time hypothesis of study 03 section 5.3.2 ("at each timestep in the state
    propagation"). scipy's RK45 is the same pair; its error norm and first step differ from MATLAB's, so the
    step sequence is an emulation, not a copy."""
    y0 = initial_states(fb, gm, gm_sun)
    xa = y0[12:18]
    y = np.concatenate([y0[0:6] + xa, y0[6:12] + xa])   # heliocentric spacecraft states

    def g(t, z):
        out = np.empty(18)
        xa_ = z[12:18]
        for k in (0, 6):
            x = z[k:k + 6]
            out[k:k + 3] = x[3:]
            out[k + 3:k + 6] = _acc(x[:3], gm_sun) + _acc(x[:3] - xa_[:3], gm)
        out[12:15] = xa_[3:]
        out[15:18] = _acc(xa_[:3], gm_sun)
        return out

    span = fb.before_s + fb.after_s
    r = solve_ivp(g, (-fb.before_s, fb.after_s), np.concatenate([y, xa]), method="RK45", rtol=rtol, atol=atol,
                  max_step=max_step_s if max_step_s is not None else 0.1 * span)
    if not r.success:
        raise RuntimeError(f"ode45 emulation failed: {r.message}")
    steps = r.t
    if refine <= 1:
        return steps
    fr = np.arange(1, refine) / refine
    inner = (steps[:-1, None] + fr[None, :] * np.diff(steps)[:, None]).ravel()
    return np.sort(np.concatenate([steps, inner]))


STUDY_SPEEDS_KMS = (9.53, 8.91, 7.89, 3.06)   # the reference tour's flyby speeds in study 03's table


def table(speeds=STUDY_SPEEDS_KMS, sigmas_mm=(0.82, 1.13), mass_kg: float = 1e8, b_km: float = 1.0,
          cadence_s: float = 60.0) -> list[dict]:
    """The bound at ``mass_kg`` for each speed, ISR noise, sampling (``cadence``: every ``cadence_s`` from
    -T_c1; ``ode45``: the emulated ode45 steps; ``ode45_refine4``: with its 4 output points per step) and tier,
    with the mass at which the bound is 10 % (``mass_10pct_kg``, by the 1/M law)."""
    rows = []
    gm = G_KM * mass_kg
    for v in speeds:
        fb = Flyby.study(v, b_km)
        grids = {"cadence": -fb.before_s + cadence_s * np.arange(1, int(round((fb.before_s + fb.after_s) / cadence_s)) + 1)}
        for name, ref in (("ode45", 1), ("ode45_refine4", 4)):
            ti = ode45_instants(fb, gm, refine=ref)
            grids[name] = ti[ti > -fb.before_s]     # the initial instant carries no information
        for sampling, ti in grids.items():
            s = sensitivities(fb, gm, ti)
            for sig in sigmas_mm:
                for tier in ("gm", "gm+common", "gm+relative"):
                    c = crb(s, gm, sig * 1e-6, tier)
                    rows.append({"v_rel_kms": v, "flyby_km": b_km, "sampling": sampling, "n_samples": len(ti),
                                 "isr_sigma_mm": sig, "tier": tier, "mass_kg": mass_kg, "crb_rel": c,
                                 "mass_10pct_kg": mass_kg * c / 0.1})
    return rows


def against_pipeline(summary, estimates, before_days: float = 1.0, after_days: float = 5.0,
                     cadence_s: float = 60.0):
    """The bound beside the pipeline's Monte Carlo: per row of ``summary`` (``results/mass/summary.parquet``:
    designation, case, model_side, true_mass_kg, flyby_km, v_rel_kms, rel_err_rms) the tier-``gm`` bound for its
    flyby distance and speed in the study's radial geometry (the Sun's tide is a 0.1-% term there, so the
    heliocentric state is immaterial), the ISR noise of its runs (``estimates``' isr_sigma_mm) and the
    pipeline's window and cadence, and the ratio rel_err_rms / bound (>= 1 for an unbiased estimator up to
    the scatter of an RMS over few runs). A pandas DataFrame."""
    import pandas as pd

    sig = estimates.groupby(["designation", "case"])["isr_sigma_mm"].median()
    cache, rows = {}, []
    for r in summary.itertuples(index=False):
        b, v = float(r.flyby_km), float(r.v_rel_kms)
        if (b, v) not in cache:
            fb = Flyby.study(v, b, before_s=before_days * 86400.0, after_s=after_days * 86400.0)
            n = int(round((fb.before_s + fb.after_s) / cadence_s))
            cache[(b, v)] = sensitivities(fb, G_KM * 1e8, -fb.before_s + cadence_s * np.arange(1, n + 1))
        sigma = float(sig.loc[(r.designation, r.case)])
        bound = crb(cache[(b, v)], G_KM * float(r.true_mass_kg), sigma * 1e-6)
        rows.append({"designation": r.designation, "case": r.case, "model_side": r.model_side,
                     "true_mass_kg": float(r.true_mass_kg), "flyby_km": b, "v_rel_kms": v, "isr_sigma_mm": sigma,
                     "rel_err_rms": float(r.rel_err_rms), "crb_rel": bound,
                     "ratio": float(r.rel_err_rms) / bound})
    return pd.DataFrame(rows)


def main(argv=None) -> int:
    import argparse

    ap = argparse.ArgumentParser(description="Cramér-Rao bound of the dual-flyby mass (study 03 section 5.3.2)")
    ap.add_argument("--speeds", type=float, nargs="*", default=list(STUDY_SPEEDS_KMS), help="km/s")
    ap.add_argument("--sigma-mm", type=float, nargs="*", default=[0.82, 1.13], help="ISR noise (mm, 1 sigma)")
    ap.add_argument("--mass-kg", type=float, default=1e8)
    ap.add_argument("--flyby-km", type=float, default=1.0)
    ap.add_argument("--results", default=None, help="a finished run's results/: the bound beside its mass Monte Carlo")
    a = ap.parse_args(argv)
    if a.results:
        import pandas as pd

        from pathlib import Path

        run = Path(a.results).resolve().parent if Path(a.results).name == "results" else Path(a.results)
        f = run / artifacts.path("mass_summary")
        fl = (read_meta(f).get("config") or {}).get("flyby", {})   # the run's own window and cadence
        d = against_pipeline(pd.read_parquet(f), pd.read_parquet(run / artifacts.path("mass_estimates")),
                             fl.get("before_days", 1.0), fl.get("after_days", 5.0), fl.get("cadence_s", 60.0))
        print(f"window -{fl.get('before_days', 1.0):g} d .. +{fl.get('after_days', 5.0):g} d, cadence "
              f"{fl.get('cadence_s', 60.0):g} s, fit grid: {fl.get('fit')}")
        with pd.option_context("display.width", 160, "display.max_rows", 400):
            print(d.to_string(index=False, float_format=lambda x: f"{x:.4g}"))
        return 0
    rows = table(a.speeds, a.sigma_mm, a.mass_kg, a.flyby_km)
    print(f"CRB of sigma_M/M at {a.mass_kg:.3g} kg, flyby {a.flyby_km:g} km, window -1 d .. +5 d "
          "(tiers: gm = states known; gm+common = pair offset, prior 5 km / 10 cm/s; gm+relative = pair's "
          "relative state unknown)")
    print(f"{'v km/s':>7s} {'sampling':>14s} {'N':>5s} {'sigma mm':>8s} {'tier':>12s} {'CRB':>8s} {'M at 10 %':>10s}")
    for r in rows:
        print(f"{r['v_rel_kms']:7.2f} {r['sampling']:>14s} {r['n_samples']:5d} {r['isr_sigma_mm']:8.2f} "
              f"{r['tier']:>12s} {100 * r['crb_rel']:7.2f}% {r['mass_10pct_kg']:10.3g}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
