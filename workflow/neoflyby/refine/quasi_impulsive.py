"""Intermediate (multiple-impulse) and quasi-impulsive models (01 section 4.2 and Appendix 2).

Intermediate model: each reference impulse dV is split into ceil(|dV| / cap)
impulses of at most ``cap_ms`` (1.5 m/s: 20 minutes of 5 mN on 4 kg),
``spacing_s`` apart (40 minutes: 20 on, 20 off); the first manoeuvre's
impulses start at its reference time, the second's are centred on it (half
before, half after). Directions and sizes come from the linear
minimum-energy multiple-impulse solution of Appendix 2 (Eqs. 10-16), with
the final *position* as the constraint (a flyby needs no final velocity):

    lambda = (sum_i Phi_i Phi_i^T / k_i)^-1 (-dr_f),   dv_i += Phi_i^T lambda / k_i,

Phi_i = d r(t_f) / d v(t_i), iterated on the nonlinear trajectory until the
miss is below ``tol``. The same encounter point and epoch as the reference
trajectory are targeted (so in the ephemeris model the TOF is the same).
Impulses above the cap get their weights k_i multiplied by
(|dv_i| / cap)^2 and the problem is re-solved; if the cap still cannot be
met an extra impulse is appended to the group (at most ``max_extra``).
When the 40-minute spacing does not converge from the reference impulses,
the continuation of section 4.2 is used: spacings of 5, 10, 20 and 40
minutes, each solution the initial guess of the next.

Approach (a) of the study - a corrector on each impulse shadowing the
reference - is :func:`shadowing`; the stage runs both and keeps the
cheaper converged one.

Quasi-impulsive model: a thrust arc of ``arc_s`` (20 minutes) starts at each
intermediate impulse's epoch, constant thrust vector, direction fixed in the
propagation frame, found by an augmented-STM differential corrector (Eq. 8
with the chain rule of Eq. 5) towards the same encounter point. Unknowns
per arc: elevation, azimuth and the thrust magnitude, bounded by
``thrust_max_n`` (5 mN) - the initial magnitude gives the impulse's dV by
the rocket equation. (Choice: with magnitudes fixed the Jacobian has rank
2, because rotating nearly parallel arcs cannot change the final position
along the thrust direction to first order; the study fixes only the bound.)
Minimum-norm Newton steps, magnitudes clipped to the bound. Mass follows the mass-flow equation (Isp).

Units: the model's (non-dimensional synodic for the CR3BP, km, km/s, s for
the n-body model): impulse caps, spacings and arc durations are passed in
model units; ``time_unit_s`` converts model time to seconds.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..dynamics import dop853, models
from ..flyby_problem import ImpulsiveDesign
from ..impulsive import corrector as dc


@dataclass
class Impulses:
    t: np.ndarray        # (n,) model time
    dv: np.ndarray       # (n, 3) model velocity units
    group: np.ndarray    # (n,) 1 or 2: which reference manoeuvre


@dataclass(frozen=True)
class Flight:
    """The flight of one refinement problem, model units: right-hand side ``model`` (``models.CR3BP`` /
    ``models.NBODY``; for the thrust arcs the thrusting context ``ctx`` of :mod:`neoflyby.dynamics.thrust`),
    departure time ``t0`` and state ``s0`` (before any impulse), encounter epoch ``tf`` and point ``P`` (the
    asteroid at the reference encounter), integration tolerances."""

    model: int
    ctx: tuple
    t0: float
    s0: np.ndarray
    tf: float
    P: np.ndarray
    rtol: float = 1e-12
    atol: np.ndarray | None = None

    @property
    def cr3bp(self) -> bool:
        return self.model == models.CR3BP


@dataclass(frozen=True)
class Split:
    """The intermediate model's settings (model units): impulse ``cap`` (velocity), ``spacing`` (time), miss
    ``tol`` (length); ``max_extra`` impulses appended at most; the ``continuation`` spacings (s; section 4.2)
    with ``time_unit_s`` seconds per model time; the shadowing corrector's Gauss-Newton and Newton iterations."""

    cap: float
    spacing: float
    tol: float
    max_extra: int = 4
    continuation: tuple = (300.0, 600.0, 1200.0)
    time_unit_s: float = 1.0
    gn_iter: int = 8
    max_iter: int = 30


def _stm_model(model):
    return models.CR3BP_STM if model == models.CR3BP else models.NBODY_STM


def fly_impulses(fl: Flight, imp: Impulses, tf: float | None = None, want_stm: bool = True):
    """Propagate ``fl`` with the impulses ``imp`` to ``tf`` (model time; default the encounter ``fl.tf``);
    returns (final state, list of Phi_r/v(tf, t_i) (3x3))."""
    model, ctx, t0, s0, rtol, atol = fl.model, fl.ctx, fl.t0, fl.s0, fl.rtol, fl.atol
    tf = fl.tf if tf is None else tf
    order = np.argsort(imp.t)
    ts_ = imp.t[order]
    dvs = imp.dv[order]
    mstm = _stm_model(model)
    s = np.array(s0, dtype=float)
    t = t0
    Phis = []  # Phi(t_{k+1}, t_k) segment matrices
    seg_starts = []
    for k in range(ts_.size):
        if ts_[k] > t:
            y = np.concatenate([s, np.eye(6).ravel()])
            y1, _, st = dop853.propagate(mstm, ctx, t, y, ts_[k], rtol, atol, abs(ts_[k] - t) + 1e-30, 5_000_000)
            if st != 0:
                raise RuntimeError("propagation failed")
            s = y1[:6].copy()
            Phis.append(y1[6:].reshape(6, 6))
            seg_starts.append(k)
            t = ts_[k]
        s[3:] += dvs[k]
    y = np.concatenate([s, np.eye(6).ravel()])
    y1, _, st = dop853.propagate(mstm, ctx, t, y, tf, rtol, atol, abs(tf - t) + 1e-30, 5_000_000)
    if st != 0:
        raise RuntimeError("propagation failed")
    sf = y1[:6].copy()
    # Phi(tf, t_k) for each impulse: product of the segments after it
    Phi_after = y1[6:].reshape(6, 6)
    out = [None] * ts_.size
    seg = len(Phis) - 1
    acc = Phi_after
    for k in range(ts_.size - 1, -1, -1):
        out[k] = acc[:3, 3:6].copy()
        # moving back past impulse k to the previous impulse epoch multiplies by that segment
        if seg >= 0 and seg_starts[seg] == k:
            acc = acc @ Phis[seg]
            seg -= 1
    res = [None] * ts_.size
    for j, k in enumerate(order):
        res[k] = out[j]
    return sf, res


def split_reference(t0, t2, dv1, dv2, cap, spacing):
    """Impulse times/sizes of the intermediate model from the reference impulses (model units)."""
    ts_, dvs, grp = [], [], []
    for g, (tr, dv) in enumerate(((t0, dv1), (t2, dv2)), start=1):
        mag = np.linalg.norm(dv)
        if mag <= 0:
            continue
        n = int(np.ceil(mag / cap - 1e-9))
        offs = np.arange(n) * spacing if g == 1 else (np.arange(n) - (n - 1) / 2.0) * spacing
        for o in offs:
            ts_.append(tr + o)
            dvs.append(dv / n)
            grp.append(g)
    return Impulses(np.array(ts_), np.array(dvs).reshape(-1, 3), np.array(grp))


def min_energy(fl: Flight, imp: Impulses, cap: float, tol: float, max_iter: int = 30):
    """Appendix 2 iteration with cap re-weighting. Returns (ok, Impulses, miss, iterations).

    Each iteration solves the minimum of sum k_i |v_i|^2 over the *total*
    impulses subject to the linearised flyby constraint
    sum_i Phi_i v_i = sum_i Phi_i v_i,current - dr_f, i.e. Eqs. 14-16 with
    the current trajectory as the nominal one; the weights then redistribute
    the whole dV away from impulses above the cap.
    """
    k = np.ones(imp.t.size)
    dv = imp.dv.copy()
    miss = np.inf
    for it in range(max_iter):
        sf, Phis = fly_impulses(fl, Impulses(imp.t, dv, imp.group))
        dr = sf[:3] - fl.P
        miss = float(np.linalg.norm(dr))
        mags = np.linalg.norm(dv, axis=1)
        over = mags > cap * (1 + 1e-6)
        if miss < tol and not over.any():
            return True, Impulses(imp.t, dv, imp.group), miss, it
        if over.any():
            k[over] *= (mags[over] / cap) ** 2
        M = sum(Phi @ Phi.T / ki for Phi, ki in zip(Phis, k))
        b = sum(Phi @ v for Phi, v in zip(Phis, dv)) - dr
        try:
            lam = np.linalg.solve(M, b)
        except np.linalg.LinAlgError:
            return False, Impulses(imp.t, dv, imp.group), miss, it
        dv = np.array([Phi.T @ lam / ki for Phi, ki in zip(Phis, k)])
        if not np.all(np.isfinite(dv)):
            return False, Impulses(imp.t, dv, imp.group), miss, it
    return False, Impulses(imp.t, dv, imp.group), miss, max_iter


def _reference(fl: Flight, ref: ImpulsiveDesign):
    """(t2, dv1, dv2) of the reference design (t2 = t0 for one impulse)."""
    return (fl.t0 if ref.t2 is None else ref.t2), np.asarray(ref.dv1, dtype=float), np.asarray(ref.dv2, dtype=float)


def intermediate(fl: Flight, ref: ImpulsiveDesign, st: Split):
    """Intermediate-model solution of the reference design ``ref`` (:class:`neoflyby.flyby_problem.Impulses`,
    model units). Returns (ok, Impulses, miss, info)."""
    info = {"continuation": False, "extra_impulses": 0}
    t0, (t2, dv1, dv2) = fl.t0, _reference(fl, ref)
    cap, spacing, tol, max_extra = st.cap, st.spacing, st.tol, st.max_extra

    def attempt(sp, guess=None):
        imp = split_reference(t0, t2, dv1, dv2, cap, sp) if guess is None else guess
        for extra in range(max_extra + 1):
            ok, sol, miss, it = min_energy(fl, imp, cap, tol)
            if ok:
                return ok, sol, miss, extra
            # append one impulse after the last of the group holding the largest impulse
            mags = np.linalg.norm(sol.dv, axis=1)
            g = sol.group[np.argmax(mags)]
            tl = sol.t[sol.group == g].max() + sp
            imp = Impulses(np.append(sol.t, tl), np.vstack([sol.dv, sol.dv[np.argmax(mags)] * 0.5]),
                           np.append(sol.group, g))
        return False, sol, miss, max_extra

    ok, sol, miss, extra = attempt(spacing)
    if not ok and st.continuation:
        info["continuation"] = True
        guess = None
        for sp in tuple(s / st.time_unit_s for s in st.continuation) + (spacing,):
            if guess is not None:
                # stretch the previous solution's timing to the new spacing, keep the impulses
                tt = guess.t.copy()
                for g, tr in ((1, t0), (2, t2)):
                    m = guess.group == g
                    n = int(m.sum())
                    if n:
                        offs = np.arange(n) * sp if g == 1 else (np.arange(n) - (n - 1) / 2.0) * sp
                        tt[m] = tr + offs
                guess = Impulses(tt, guess.dv, guess.group)
            ok, sol, miss, extra = attempt(sp, guess)
            if not ok:
                break
            guess = sol
    info["extra_impulses"] = int(extra) if ok else 0
    return ok, sol, miss, info


def shadowing(fl: Flight, ref: ImpulsiveDesign, st: Split):
    """Approach (a) of section 4.2: a differential corrector on each impulse, in time order.

    Interpretation (the study gives one sentence): every impulse but the
    last keeps the size of the reference split (|dV_group| / n <= cap) and
    has its direction (elevation, azimuth) corrected - Gauss-Newton, least
    squares, since two angles cannot null a 3-D miss - so that the
    trajectory, with the later impulses at their current values, passes
    through the group's *shadow point*: for the first manoeuvre of a
    two-impulse reference, the reference trajectory's position at the first
    impulse of the second group; otherwise the asteroid encounter point.
    The last impulse is free in size and direction (3x3 Newton on the
    final position, the same encounter point and epoch as the reference);
    if it needs more than ``cap`` it is held at the cap and an extra
    impulse is appended ``spacing`` later, at most ``max_extra`` times.
    Returns (ok, Impulses, miss, info).
    """
    t0, tf, P, (t2, dv1, dv2) = fl.t0, fl.tf, fl.P, _reference(fl, ref)
    cap, spacing, tol, max_extra, gn_iter, max_iter = st.cap, st.spacing, st.tol, st.max_extra, st.gn_iter, st.max_iter
    imp = split_reference(t0, t2, dv1, dv2, cap, spacing)
    order = np.argsort(imp.t)
    t_all, dv, grp = imp.t[order].copy(), imp.dv[order].copy(), imp.group[order].copy()
    two = bool((grp == 2).any()) and bool((grp == 1).any())
    shadow_t = t_all[grp == 2].min() if two else tf
    if two:
        shadow_r, _ = fly_impulses(fl, Impulses(np.array([t0]), np.array([dv1]), np.array([1])), shadow_t, False)
        shadow_r = shadow_r[:3]
    info = {"extra_impulses": 0}

    def miss_to(k_target_t, target):
        m = t_all <= k_target_t if k_target_t < tf else np.ones(t_all.size, bool)
        cur = Impulses(t_all[m], dv[m], grp[m])
        sf, Phis = fly_impulses(fl, cur, k_target_t)
        return sf[:3] - target, Phis, np.nonzero(m)[0]

    k = 0
    while k < t_all.size:
        last = k == t_all.size - 1
        if not last:
            use_shadow = two and t_all[k] < shadow_t
            tt, target = (shadow_t, shadow_r) if use_shadow else (tf, P)
            mag = np.linalg.norm(dv[k])
            e, th = dc.angles_of(dv[k])
            for _ in range(gn_iter):
                F, Phis, idx = miss_to(tt, target)
                Phi = Phis[int(np.nonzero(idx == k)[0][0])]
                de, dth = dc.dv_partials(mag, e, th)
                J = np.column_stack([Phi @ de, Phi @ dth])
                step = -np.linalg.lstsq(J, F, rcond=None)[0]
                big = np.max(np.abs(step))
                if big > 0.3:
                    step *= 0.3 / big
                e, th = e + step[0], th + step[1]
                dv[k] = dc.dv_vector(mag, e, th)
                if big < 1e-10:
                    break
            k += 1
            continue
        miss = np.inf
        for _ in range(max_iter):
            F, Phis, idx = miss_to(tf, P)
            miss = float(np.linalg.norm(F))
            if miss < tol:
                break
            try:
                step = -np.linalg.solve(Phis[int(np.nonzero(idx == k)[0][0])], F)
            except np.linalg.LinAlgError:
                break
            sc = min(1.0, 0.5 * cap / max(np.linalg.norm(step), 1e-300))
            dv[k] = dv[k] + sc * step
        mag = np.linalg.norm(dv[k])
        if miss < tol and mag <= cap * (1 + 1e-9):
            return True, Impulses(t_all, dv, grp), miss, info
        if info["extra_impulses"] >= max_extra or not np.isfinite(mag):
            return False, Impulses(t_all, dv, grp), miss, info
        # hold this impulse at the cap, carry the excess on an extra impulse one spacing later
        excess = dv[k] * (1.0 - cap / mag) if mag > cap else dv[k] * 0.1
        dv[k] = dv[k] * min(1.0, cap / mag)
        t_all = np.append(t_all, t_all[k] + spacing)
        dv = np.vstack([dv, excess])
        grp = np.append(grp, grp[k])
        info["extra_impulses"] += 1
        k += 1
    return False, Impulses(t_all, dv, grp), np.inf, info


def quasi_impulsive(fl: Flight, imp: Impulses, mass0_kg: float, thrust_max_n: float, arc_model: float, tol: float,
                    max_iter: int = 30):
    """20-minute constant-thrust arcs at the impulse epochs; directions by the augmented-STM corrector.

    ``fl``: the flight with the thrusting context (:mod:`neoflyby.dynamics.thrust`) as ``ctx``; arc_model: arc
    duration in model time units. Returns (ok, arcs dict, miss, iterations). Raises ValueError when an impulse
    epoch is outside [t0, tf): its arc would have a negative duration.
    """
    ctx_thrust, t0, tf = fl.ctx, fl.t0, fl.tf
    order = np.argsort(imp.t)
    ts_ = imp.t[order]
    dvs = imp.dv[order]
    n = ts_.size
    if n and not (ts_[0] >= t0 and ts_[-1] < tf):
        raise ValueError(f"quasi_impulsive: impulse epochs {ts_[0]:.9g}..{ts_[-1]:.9g} (model time) are not inside "
                         f"[t0 {t0:.9g}, tf {tf:.9g}) of the flight to the encounter")
    # initial thrust magnitudes from the rocket equation, directions from the impulses
    c_mdot = ctx_thrust[6][-1]  # kg per model time per N
    c_acc = ctx_thrust[6][-2]
    mags = np.empty(n)
    ang = np.empty((n, 2))
    m = mass0_kg
    for i in range(n):
        dv_model = np.linalg.norm(dvs[i])
        # dv = (c_acc/c_mdot) ln(m0 / (m0 - c_mdot T tau))  -> solve for T
        ve = c_acc / c_mdot
        T = (1.0 - np.exp(-dv_model / ve)) * m / (c_mdot * arc_model)
        mags[i] = min(T, thrust_max_n)
        m -= c_mdot * mags[i] * arc_model
        ang[i] = dc.angles_of(dvs[i])
    miss = np.inf
    for it in range(max_iter):
        F, J, mf, st = arcs_residual(fl, ts_, mags, ang, mass0_kg, arc_model)
        miss = float(np.linalg.norm(F))
        if st != 0 or not np.isfinite(miss) or mf <= 0:
            return False, {}, miss, it
        if miss < tol:
            T_all = np.array([dc.dv_vector(mags[i], ang[i, 0], ang[i, 1]) for i in range(n)])
            dur = np.array([min(arc_model, (ts_[i + 1] if i + 1 < n else tf) - ts_[i]) for i in range(n)])
            return True, {"t_start": ts_, "duration": dur, "thrust_n": T_all, "mass_final_kg": float(mf)}, miss, it
        # magnitudes scaled by the bound so all unknowns are O(1)
        Js = J.copy()
        Js[:, 2::3] *= thrust_max_n
        U, S, Vt = np.linalg.svd(Js, full_matrices=False)
        if S[-1] < 1e-14 * S[0]:
            return False, {}, miss, it
        dz = -(Vt.T @ ((U.T @ F) / S))
        big = np.max(np.abs(dz))
        if big > 0.2:
            dz *= 0.2 / big
        dz = dz.reshape(n, 3)
        ang = ang + dz[:, :2]
        mags = np.clip(mags + dz[:, 2] * thrust_max_n, 0.0, thrust_max_n)
    return False, {}, miss, max_iter


def arcs_residual(fl: Flight, ts_, mags, ang, mass0_kg: float, arc_model: float):
    """Final-position residual of the arc sequence and its Jacobian (3 x 3n): per arc d/d elevation,
    d/d azimuth (rad) and d/d thrust magnitude (N); ``fl.ctx`` the thrusting context."""
    cr3bp_model, ctx_thrust, t0, s0, tf, P, rtol = fl.cr3bp, fl.ctx, fl.t0, fl.s0, fl.tf, fl.P, fl.rtol
    n = ts_.size
    stm_id = models.CR3BP_THRUST_STM if cr3bp_model else models.NBODY_THRUST_STM
    atol = _atol(cr3bp_model, 110)
    y = np.concatenate([np.asarray(s0, float), [mass0_kg], np.zeros(3), np.eye(10).ravel()])
    t = t0
    segs = []
    status = 0

    def run(y, t, t1):
        y1, _, st = dop853.propagate(stm_id, ctx_thrust, t, y, t1, rtol, atol, abs(t1 - t) + 1e-30, 5_000_000)
        return y1, st

    for i in range(n):
        if ts_[i] > t:
            y[7:10] = 0.0
            y1, st = run(y, t, ts_[i])
            status = max(status, st)
            segs.append(("coast", -1, y1[10:].reshape(10, 10).copy()))
            y = y1.copy()
            y[10:] = np.eye(10).ravel()
            t = ts_[i]
        y[7:10] = dc.dv_vector(mags[i], ang[i, 0], ang[i, 1])
        t_end = min(ts_[i] + arc_model, ts_[i + 1] if i + 1 < n else tf)
        y1, st = run(y, t, t_end)
        status = max(status, st)
        segs.append(("arc", i, y1[10:].reshape(10, 10).copy()))
        y = y1.copy()
        y[10:] = np.eye(10).ravel()
        t = t_end
    y[7:10] = 0.0
    y1, st = run(y, t, tf)
    status = max(status, st)
    segs.append(("coast", -1, y1[10:].reshape(10, 10).copy()))
    F = y1[:3] - P
    J = np.zeros((3, 3 * n))
    acc = np.eye(10)
    for kind, i, Phi in reversed(segs):
        if kind == "arc":
            G = (acc @ Phi)[:3, 7:10]
            de, dt = dc.dv_partials(mags[i], ang[i, 0], ang[i, 1])
            J[:, 3 * i] = G @ de
            J[:, 3 * i + 1] = G @ dt
            J[:, 3 * i + 2] = G @ dc.dv_vector(1.0, ang[i, 0], ang[i, 1])  # d/d|T_i| (N)
        acc = acc @ Phi
        acc[:, 7:10] = 0.0  # the thrust is re-set at the start of this segment
    return F, J, y1[6], status


def _atol(cr3bp_model, n):
    a = np.full(n, 1e-14 if cr3bp_model else 1e-9)
    if not cr3bp_model:
        a[:3] = 1e-6
    return a
