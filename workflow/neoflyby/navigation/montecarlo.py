"""Monte Carlo of autonomous navigation and guidance, vectorised across runs (02 sections 3-4).

Linear formulation on the precomputed STMs of the reference trajectories
(02 Eq. 7 - the on-board algorithms' own model, used here for the truth as
well; the linearisation error for the study's error sizes is measured by a
test against full numerical propagation). State: 12 deviations from the
nominal [spacecraft r, v; asteroid r, v] (km, km/s), ECLIPJ2000.

Per run: truth x_t, estimate x_e, covariance P (12x12). Errors (02 section
3): initial state radial N(0, sigma) along a uniform random direction (30 km
and 30 cm/s 3-sigma), so P0 = (sigma/sqrt3)^2 I; asteroid truth drawn from its
(post-campaign) covariance at the encounter; manoeuvres executed with a
magnitude error (1 % 3-sigma) and two cumulative perpendicular angular
errors (pointing accuracy, thruster direction), the estimator adding Gates'
process noise Q_man (Eqs. 2-3, 9); observation noise per the schedule.

Estimation: the least-squares estimator with a priori (02 section 4.1) in
sequential form. Between two decision epochs the observations of a block
enter through their information mapped to the block's end,
J = sum_k A_k^T A_k with A_k = W_k Phi(t_k, t_end) (W whitened rows), and
the block is equivalent to r <= 12 whitened pseudo-measurements
y = L^T x_t + w, L L^T = J, w ~ N(0, I) (the same information and the same
error distribution as the block's observations, for the linear model). The
Kalman update with them (gain K = P L (I + L^T P L)^-1, Joseph form for the
covariance) is the batch least-squares solution with a priori, without
ever inverting P (a priori covariances span 20 orders of magnitude).

Guidance: B-plane targeting of the nominal encounter (B = C_k x at epoch k,
C_k = M [Phi_sc(tf, t_k)_r, -Phi_ast(tf, t_k)_r]); a TCM at k is the
minimum-norm dv = -pinv(M Phi_sc(tf, t_k)_rv) B_est. Strategies:

* ``two_tcm`` - the real-time heuristic of 02 section 4.2.1: at each TCM1
  candidate (every 5 days before the predicted detection) the latest
  feasible TCM2 L(i) is computed from the current estimate and covariance
  (steps 1-4: dv1, predicted flyby covariance with Q_man and the asteroid
  a priori, dv2 to correct the 3-sigma semi-major axis at each TCM2
  candidate, latest one within the remaining budget) and L(i+1) from the
  estimate propagated and the covariance predicted with the known
  observation schedule; TCM1 is executed when L(i+1) < L(i) (or at the last
  candidate). Ties (TCM1 now and at the next candidate allow the same latest
  TCM2 - the discrete TCM2 grid makes plateaus common) are resolved for the
  earlier, cheaper TCM1. Extension where the study is silent: while no TCM2
  fits the budget at either candidate (L = -1, common for asteroids seen only
  a day before the flyby), TCM1 waits as long as waiting lowers the smallest
  total dV (dv1 + the cheapest dv2) and fires when it no longer does. TCM2 (every 12 h after detection, observations up to 15 min
  before) is executed when the dv predicted for the next candidate exceeds
  the remaining budget, or at the last candidate.
* ``one_tcm`` - the TCM2 logic alone; ``no_tcm``; ``no_relnav`` - one TCM at
  the end of the deep-space phase, no asteroid observations;
* ``tcm1_threshold`` - TCM1 when the predicted flyby 3-sigma semi-major axis
  first falls below ``tcm1_threshold_km`` (timeout: last candidate), then
  the TCM2 logic; ``tcm1_prescheduled`` - TCM1 at the candidate closest to
  ``tcm1_prescheduled_days`` before detection, then the TCM2 logic
  (02 section 4.2.2's conventional alternatives).
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from . import bplane
from .reference import Reference
from .schedule import DEG, Schedule

STRATEGIES = ["two_tcm", "one_tcm", "no_tcm", "no_relnav", "tcm1_threshold", "tcm1_prescheduled"]


@dataclass
class Outcome:
    B: np.ndarray              # (N, 2) true B-plane deviation at the flyby (km)
    tcm1_dv: np.ndarray        # (N,) km/s (0 where not executed)
    tcm2_dv: np.ndarray
    tcm1_t: np.ndarray         # (N,) seconds before the flyby (nan where not executed)
    tcm2_t: np.ndarray
    rel_err_tcm2: np.ndarray   # (N, 2) B-plane estimation error at TCM2 (km; nan where none)
    budget_kms: float          # dV left for TCMs
    err_final: np.ndarray | None = None   # (N, 12) estimate - truth at the flyby epoch
    P_final: np.ndarray | None = None     # (12, 12) mean estimator covariance at the flyby epoch


def differing_fields(a: Outcome, b: Outcome) -> list[str]:
    """Names of the Outcome fields that are not bit-identical between ``a`` and ``b`` (NaN equals NaN; every
    field of the dataclass, so a field added later is compared too)."""
    out = []
    for f in fields(Outcome):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if x is None or y is None:
            same = x is None and y is None
        else:
            x, y = np.asarray(x), np.asarray(y)
            same = x.shape == y.shape and np.array_equal(x, y, equal_nan=bool(np.issubdtype(x.dtype, np.floating)))
        if not same:
            out.append(f.name)
    return out


class Model:
    """The shared linear machinery of one case (reference + schedule + error settings)."""

    def __init__(self, ref: Reference, sched: Schedule, p: dict, P_ast_tf: np.ndarray):
        self.ref, self.s, self.p = ref, sched, p
        n = ref.times_s.size
        self.n = n
        self.kf = n - 1
        inv_sc = np.linalg.inv(ref.phi_sc)
        inv_ast = np.linalg.inv(ref.phi_ast)
        self._inv = (inv_sc, inv_ast)
        v_rel = ref.sc[-1, 3:] - ref.ast[-1, 3:]
        self.M = bplane.projector(v_rel)
        # C_k and control gains G_k for every grid epoch
        phi_f_sc = np.einsum("ij,kjl->kil", ref.phi_sc[-1], inv_sc)       # Phi_sc(tf, t_k)
        phi_f_ast = np.einsum("ij,kjl->kil", ref.phi_ast[-1], inv_ast)    # Phi_ast(tf, t_k)
        self.C = np.concatenate([self.M @ phi_f_sc[:, :3, :], -(self.M @ phi_f_ast[:, :3, :])], axis=2)  # (n,2,12)
        self.G = self.M @ phi_f_sc[:, :3, 3:]                               # (n, 2, 3)
        self.Gpinv = np.linalg.pinv(self.G)                                 # (n, 3, 2)
        self.P_ast_tf = P_ast_tf
        self.sg_man = np.sqrt((p["pointing_accuracy_deg"] / 3 * DEG) ** 2 / 2 + (p["thruster_direction_deg"] / 3 * DEG) ** 2 / 2)
        self.s_mag = p["dv_magnitude_pct"] / 3.0 / 100.0
        self._blocks: dict = {}

    # -- propagation helpers -------------------------------------------------------------------------------------
    def phi12(self, k2: int, k1: int) -> np.ndarray:
        F = np.zeros((12, 12))
        F[:6, :6] = self.ref.phi_sc[k2] @ self._inv[0][k1]
        F[6:, 6:] = self.ref.phi_ast[k2] @ self._inv[1][k1]
        return F

    def block(self, k_from: int, k_to: int, cutoff_idx: int, kinds_excluded=()):
        """Information (J, L) at epoch k_to of the observations with k_from < k <= cutoff_idx (cached)."""
        key = (k_from, k_to, cutoff_idx, tuple(kinds_excluded))
        if key in self._blocks:
            return self._blocks[key]
        s = self.s
        m = (s.obs_idx > k_from) & (s.obs_idx <= cutoff_idx)
        if kinds_excluded:
            m &= ~np.isin(s.kind, list(kinds_excluded))
        J = np.zeros((12, 12))
        for k in np.nonzero(m)[0]:
            A = s.W[k] @ self.phi12(int(s.obs_idx[k]), k_to)
            J += A.T @ A
        J = 0.5 * (J + J.T)
        w, U = np.linalg.eigh(J)
        keep = w > max(w.max(), 0.0) * 1e-14 if w.size and w.max() > 0 else np.zeros(12, bool)
        L = U[:, keep] * np.sqrt(w[keep])
        self._blocks[key] = (J, L, int(m.sum()))
        return self._blocks[key]

    def tcm_dv(self, k: int, x):
        """Minimum-norm B-plane targeting dV (N, 3) at grid epoch k from the estimated deviations x (N, 12)."""
        return -np.einsum("ij,nj->ni", self.Gpinv[k], np.einsum("ij,nj->ni", self.C[k], x))

    def q_man(self, dv):
        """Gates process noise (N, 12, 12) of manoeuvres dv (N, 3) km/s (velocity block only)."""
        mag2 = np.einsum("ij,ij->i", dv, dv)
        u = dv / np.maximum(np.sqrt(mag2), 1e-300)[:, None]
        uu = np.einsum("ni,nj->nij", u, u)
        Q = np.zeros((dv.shape[0], 12, 12))
        Q[:, 3:6, 3:6] = mag2[:, None, None] * (self.s_mag**2 * uu + self.sg_man**2 * (np.eye(3) - uu))
        return Q

    def executed(self, dv, rng):
        """Executed manoeuvres: magnitude error and two perpendicular angular errors (Fig. 2)."""
        N = dv.shape[0]
        mag = np.linalg.norm(dv, axis=1)
        u = dv / np.maximum(mag, 1e-300)[:, None]
        out = dv * (1.0 + self.s_mag * rng.standard_normal(N))[:, None]
        g1 = self.p["pointing_accuracy_deg"] / 3 * DEG
        g2 = self.p["thruster_direction_deg"] / 3 * DEG
        for g in (g1, g2):
            r = rng.standard_normal((N, 3))
            r -= u * np.einsum("ij,ij->i", r, u)[:, None]
            r /= np.maximum(np.linalg.norm(r, axis=1), 1e-300)[:, None]
            out += (mag * g * rng.standard_normal(N))[:, None] * r
        return out


def cov_update(P, L):
    """Covariance update with whitened information rows L^T (12 x r): Joseph form, so P stays symmetric positive
    semi-definite to round-off even when one block carries metre-level ranging and the a priori is 1e5 km.
    Returns (P+, K) with K = P L (I + L^T P L)^-1 (N, 12, r)."""
    PL = P @ L                                                  # (N, 12, r)
    S = np.eye(L.shape[1]) + np.einsum("ir,nij->nrj", L, PL)    # I + L^T P L  (>= I)
    S = 0.5 * (S + np.transpose(S, (0, 2, 1)))
    K = np.transpose(np.linalg.solve(S, np.transpose(PL, (0, 2, 1))), (0, 2, 1))
    IKL = np.eye(12) - np.einsum("nir,jr->nij", K, L)
    P = IKL @ P @ np.transpose(IKL, (0, 2, 1)) + K @ np.transpose(K, (0, 2, 1))
    return 0.5 * (P + np.transpose(P, (0, 2, 1))), K


def _update(P, x_e, x_t, J, L, rng):
    """Batch least-squares update of every run with one block of information (see the module docstring)."""
    if L.shape[1] == 0:
        return P, x_e
    N = x_t.shape[0]
    P_new, K = cov_update(P, L)
    # whitened pseudo-measurements y = L^T x_t + w carry exactly the block's information J = L L^T
    y = x_t @ L + rng.standard_normal((N, L.shape[1]))
    x_e = x_e + np.einsum("nir,nr->ni", np.broadcast_to(K, (N,) + K.shape[1:]), y - x_e @ L)
    return P_new, x_e


def simulate(model: Model, strategy: str, runs: int, seed: int, budget_kms: float,
             share_covariance: bool = True) -> Outcome:
    """Run ``runs`` Monte Carlo samples of one strategy; deterministic in ``seed``.

    The estimator covariance of a run depends on the run only through its own manoeuvres (their Gates process
    noise, Eq. 9); the a priori, the nominal manoeuvres and the observation schedule are common to all runs. So
    until the first run executes a TCM, every run carries the same covariance, and it is held once, as a
    (1, 12, 12) array, instead of ``runs`` equal copies (the updates are per matrix, so the result is
    bit-identical; ``share_covariance=False`` keeps the copies, the reference ``tests/test_navigation.py``
    compares with). From the first executed TCM on, the covariances are per run. The two-TCM heuristic's TCM1
    decision (predicted latest TCM2 now and at the next candidate) is evaluated for the runs that have not yet
    executed TCM1 only; the others' values were computed and discarded before.

    The phases: the initial truth and a priori (:meth:`_Campaign.start`), the event plan (:class:`_Plan`: the
    nominal dv2, the TCM candidates of the strategy, the flyby), then at each event the filter's advance and
    the event's manoeuvre (:meth:`_Campaign.nominal_dv2`, :meth:`_Campaign.tcm1`, :meth:`_Campaign.no_relnav`,
    :meth:`_Campaign.tcm2`); the random draws are taken in that order, so a seed gives one result."""
    if strategy not in STRATEGIES:
        raise ValueError(f"unknown strategy '{strategy}' (expected one of {STRATEGIES})")
    plan = _Plan.of(model, strategy)
    c = _Campaign(model, plan, np.random.default_rng(seed), runs, budget_kms, share_covariance)
    for k in plan.events:
        is_tcm2 = k in plan.tcm2
        c.advance(k, max(k - plan.lag if is_tcm2 else k, c.cut_prev))
        if k == plan.k2_nom:
            c.nominal_dv2()
        if k in plan.tcm1:
            c.tcm1(k)
        if k in plan.no_relnav_burn:
            c.no_relnav(k)
        if is_tcm2:
            c.tcm2(k)
    return c.outcome()


@dataclass
class _Plan:
    """The events of one strategy on the case's grid (indices of ``Reference.times_s``): TCM1 and TCM2
    candidates, the no-relnav manoeuvre, the nominal dv2's nearest epoch, the flyby; the navigation cut-off
    ``lag`` (grid steps) before a TCM2; observation kinds excluded (no relative navigation: the asteroid's)."""

    strategy: str
    tcm1: list
    tcm2: list
    no_relnav_burn: list
    k2_nom: int | None
    events: list
    lag: int
    excluded: tuple
    step_s: float

    @classmethod
    def of(cls, model: Model, strategy: str) -> "_Plan":
        ref, s, p = model.ref, model.s, model.p
        step = ref.times_s[1] - ref.times_s[0]
        # the second nominal manoeuvre's execution error enters at the nearest grid epoch (<= 15 min away)
        k2_nom = int(np.argmin(np.abs(ref.times_s - ref.t2))) if ref.t2 is not None else None
        use_tcm1 = strategy in ("two_tcm", "tcm1_threshold", "tcm1_prescheduled")
        use_tcm2 = strategy in ("two_tcm", "one_tcm", "tcm1_threshold", "tcm1_prescheduled")
        tcm1_c = list(s.tcm1_idx) if use_tcm1 else []
        tcm2_c = list(s.tcm2_idx) if use_tcm2 else []
        nor = [s.end1_idx] if strategy == "no_relnav" and s.end1_idx > 0 else []
        events = sorted(set(tcm1_c + tcm2_c + nor + ([k2_nom] if k2_nom is not None else []) + [model.kf]))
        lag = int(round(p["nav_cutoff_before_tcm_min"] * 60 / step))
        return cls(strategy, tcm1_c, tcm2_c, nor, k2_nom, events, lag,
                   () if strategy != "no_relnav" else ("asteroid",), step)


class _Campaign:
    """The state of every run of one strategy (deviations from the reference: 12 = spacecraft 6 + asteroid 6,
    km and km/s; ``x_t`` truth, ``x_e`` estimate, ``P`` covariance, shared (1, 12, 12) until a run's own
    manoeuvre) and its phases."""

    def __init__(self, model: Model, plan: _Plan, rng, runs: int, budget_kms: float, share_covariance: bool):
        self.model, self.plan, self.rng, self.N, self.budget_kms = model, plan, rng, runs, budget_kms
        self.start(share_covariance)
        N = runs
        self.done1, self.done2 = np.zeros(N, bool), np.zeros(N, bool)
        self.tcm1_dv, self.tcm2_dv = np.zeros((N, 3)), np.zeros((N, 3))
        self.t1, self.t2 = np.full(N, np.nan), np.full(N, np.nan)
        self.rel_err = np.full((N, 2), np.nan)
        self.k_prev, self.cut_prev = 0, 0
        self.budget = np.full(N, budget_kms)

    def start(self, share_covariance: bool) -> None:
        """Initial truth (after the nominal first manoeuvre's execution error) and a priori."""
        model, rng, N, p = self.model, self.rng, self.N, self.model.p
        ref = model.ref
        sr, sv = p["initial_pos_3sigma_km"] / 3.0, p["initial_vel_3sigma_kms"] / 3.0
        dirs = rng.standard_normal((N, 2, 3))
        dirs /= np.linalg.norm(dirs, axis=2, keepdims=True)
        x_t = np.zeros((N, 12))
        x_t[:, :3] = dirs[:, 0] * (sr * rng.standard_normal(N))[:, None]
        x_t[:, 3:6] = dirs[:, 1] * (sv * rng.standard_normal(N))[:, None]
        # square root by eigen-decomposition: the covariance spans ~20 orders of magnitude (km^2 to km^2/s^2),
        # where Cholesky can fail on round-off-level negative eigenvalues
        w_a, V_a = np.linalg.eigh(0.5 * (model.P_ast_tf + model.P_ast_tf.T))
        Lf = V_a * np.sqrt(np.clip(w_a, 0.0, None))
        x_ast_tf = rng.standard_normal((N, 6)) @ Lf.T
        phi_0f = ref.phi_ast[0]                       # Phi_ast(t0, tf)
        x_t[:, 6:] = x_ast_tf @ phi_0f.T
        P0 = np.zeros((12, 12))
        P0[:3, :3] = np.eye(3) * sr**2 / 3.0
        P0[3:6, 3:6] = np.eye(3) * sv**2 / 3.0
        Pa0 = phi_0f @ model.P_ast_tf @ phi_0f.T
        P0[6:, 6:] = 0.5 * (Pa0 + Pa0.T)
        dv1_nom = np.tile(ref.dv1, (N, 1))
        x_t[:, 3:6] += model.executed(dv1_nom, rng) - dv1_nom
        n_cov = 1 if share_covariance else N           # covariances held: one shared, or one per run
        self.P = np.broadcast_to(P0, (n_cov, 12, 12)).copy() + model.q_man(dv1_nom[:n_cov])
        self.x_t, self.x_e = x_t, np.zeros((N, 12))

    # -- the filter ----------------------------------------------------------------------------------------------
    def advance(self, k_to: int, cutoff: int) -> None:
        """Propagate truth, estimate and covariance to grid epoch ``k_to`` and take in the observations up to
        ``cutoff``."""
        F = self.model.phi12(k_to, self.k_prev)
        self.x_t = self.x_t @ F.T
        self.x_e = self.x_e @ F.T
        self.P = F @ self.P @ F.T
        J, L, _ = self.model.block(self.cut_prev, k_to, cutoff, self.plan.excluded)
        self.P, self.x_e = _update(self.P, self.x_e, self.x_t, J, L, self.rng)
        self.k_prev, self.cut_prev = k_to, cutoff

    def burn(self, mask, dv) -> None:
        """Execute the manoeuvres ``dv`` (N, 3) km/s of the runs in ``mask``."""
        if not mask.any():
            return
        if self.P.shape[0] != self.N:              # the first run's own manoeuvre: covariances become per run
            self.P = np.broadcast_to(self.P, (self.N, 12, 12)).copy()
        ex = self.model.executed(dv[mask], self.rng)
        self.x_t[mask, 3:6] += ex
        self.x_e[mask, 3:6] += dv[mask]
        self.P[mask] = self.P[mask] + self.model.q_man(dv[mask])
        self.budget[mask] -= np.linalg.norm(dv[mask], axis=1)

    def latest_tcm2(self, k, P_k, x_k, budget_k):
        """Steps 1-4 at candidate epoch k for the runs of x_k (n, 12) with covariances P_k (n or 1, 12, 12) and
        dV left budget_k (n,): (|dv1| km/s, latest feasible TCM2 index or -1, smallest total dV)."""
        model = self.model
        n = x_k.shape[0]
        dv1 = model.tcm_dv(k, x_k)
        Pq = P_k + model.q_man(dv1)
        CB = np.einsum("ij,njk,lk->nil", model.C[k], Pq, model.C[k])          # (N, 2, 2)
        w, V = np.linalg.eigh(CB)
        a3 = 3.0 * np.sqrt(np.clip(w[:, 1], 0, None))
        emaj = V[:, :, 1]
        c2 = [j for j in model.s.tcm2_idx if j > k]
        if not c2:
            return np.linalg.norm(dv1, axis=1), np.full(n, -1), np.linalg.norm(dv1, axis=1)
        gains = np.linalg.norm(np.einsum("jab,nb->nja", model.Gpinv[c2], emaj), axis=2)  # (N, J)
        total = np.linalg.norm(dv1, axis=1)[:, None] + a3[:, None] * gains
        feas = total <= budget_k[:, None]
        idx = np.where(feas.any(axis=1), len(c2) - 1 - np.argmax(feas[:, ::-1], axis=1), -1)
        return np.linalg.norm(dv1, axis=1), idx, total.min(axis=1)

    # -- the events ----------------------------------------------------------------------------------------------
    def nominal_dv2(self) -> None:
        """The second nominal manoeuvre's execution error (every run)."""
        dv2n = np.tile(self.model.ref.dv2, (self.N, 1))
        self.x_t[:, 3:6] += self.model.executed(dv2n, self.rng) - dv2n
        self.P = self.P + self.model.q_man(dv2n[:self.P.shape[0]])

    def _two_tcm_fires(self, k: int, i: int, todo) -> np.ndarray:
        """The two-TCM heuristic's TCM1 decision at candidate ``i`` (epoch ``k``) for the runs still waiting:
        waiting no longer lets TCM2 be later; while no TCM2 fits the budget at all, waiting no longer lowers the
        smallest total dV."""
        model, tcm1_c = self.model, self.plan.tcm1
        w = np.nonzero(todo)[0]
        P_w = self.P if self.P.shape[0] == 1 else self.P[w]
        _, L_now, tot_now = self.latest_tcm2(k, P_w, self.x_e[w], self.budget[w])
        kn = tcm1_c[i + 1]
        F = model.phi12(kn, k)
        J, L, _ = model.block(k, kn, kn, self.plan.excluded)
        Pp = F @ P_w @ F.T
        if L.shape[1]:
            Pp, _ = cov_update(Pp, L)
        _, L_next, tot_next = self.latest_tcm2(kn, Pp, self.x_e[w] @ F.T, self.budget[w])
        fire = np.zeros(self.N, bool)
        fire[w] = (((L_now >= 0) & (L_next <= L_now)) | ((L_now < 0) & (L_next < 0) & (tot_next >= tot_now)))
        return fire

    def tcm1(self, k: int) -> None:
        """A TCM1 candidate epoch: the strategy's decision, then the burns of the runs that fire."""
        todo = ~self.done1
        if not todo.any():
            return
        model, p, plan, tcm1_c = self.model, self.model.p, self.plan, self.plan.tcm1
        i = tcm1_c.index(k)
        last = i == len(tcm1_c) - 1
        if plan.strategy == "two_tcm":
            fire = todo if last else self._two_tcm_fires(k, i, todo)
        elif plan.strategy == "tcm1_threshold":
            dv = model.tcm_dv(k, self.x_e)
            CB = np.einsum("ij,njk,lk->nil", model.C[k], self.P + model.q_man(dv), model.C[k])
            a3 = 3.0 * np.sqrt(np.clip(np.linalg.eigvalsh(CB)[:, 1], 0, None))
            fire = todo & ((a3 < p["tcm1_threshold_km"]) | last)
        else:  # prescheduled
            target = model.s.det_idx - int(round(p["tcm1_prescheduled_days"] * 86400 / plan.step_s))
            best = int(np.argmin([abs(c - target) for c in tcm1_c]))
            fire = todo & (i == best)
        dv = model.tcm_dv(k, self.x_e)
        self.tcm1_dv[fire] = dv[fire]
        self.t1[fire] = model.ref.tf - model.ref.times_s[k]
        self.burn(fire, dv)
        self.done1 |= fire

    def no_relnav(self, k: int) -> None:
        """The no-relative-navigation strategy's one manoeuvre (every run, at the end of the first phase)."""
        dv = self.model.tcm_dv(k, self.x_e)
        self.tcm2_dv[:] = dv
        self.t2[:] = self.model.ref.tf - self.model.ref.times_s[k]
        self.burn(np.ones(self.N, bool), dv)
        self.done2[:] = True

    def tcm2(self, k: int) -> None:
        """A TCM2 candidate epoch: fire at the last candidate, or where the next one would exceed the budget."""
        todo = ~self.done2
        if not todo.any():
            return
        model, tcm2_c = self.model, self.plan.tcm2
        j = tcm2_c.index(k)
        B_est = np.einsum("ij,nj->ni", model.C[k], self.x_e)
        dv = -np.einsum("ij,nj->ni", model.Gpinv[k], B_est)
        if j == len(tcm2_c) - 1:
            fire = todo
        else:
            kn = tcm2_c[j + 1]
            dvn = np.linalg.norm(np.einsum("ij,nj->ni", model.Gpinv[kn], B_est), axis=1)
            fire = todo & (dvn > self.budget)
        self.rel_err[fire] = (np.einsum("ij,nj->ni", model.C[k], self.x_e - self.x_t))[fire]
        self.tcm2_dv[fire] = dv[fire]
        self.t2[fire] = model.ref.tf - model.ref.times_s[k]
        self.burn(fire, dv)
        self.done2 |= fire

    def outcome(self) -> Outcome:
        """At the flyby epoch (the last event): the truth's B-plane deviation and the runs' records."""
        N, P = self.N, self.P
        B = np.einsum("ij,nj->ni", self.model.C[self.model.kf], self.x_t)
        return Outcome(B, np.linalg.norm(self.tcm1_dv, axis=1), np.linalg.norm(self.tcm2_dv, axis=1), self.t1,
                       self.t2, self.rel_err, self.budget_kms, self.x_e - self.x_t,
                       (P if P.shape[0] == N else np.broadcast_to(P, (N, 12, 12)).copy()).mean(axis=0))


SUMMARY_COLS = ("runs", "bplane_sma_3sigma_km", "bplane_smi_3sigma_km", "bplane_angle_deg", "miss_p997_km",
                "tcm1_dv_median_ms", "tcm2_dv_median_ms", "tcm_total_dv_p997_ms", "tcm1_days_before_median",
                "tcm2_hours_before_median", "over_budget_share", "rel_err_tcm2_3sigma_km")


def summarize(out: Outcome) -> dict:
    """The contract statistics of one (case, strategy): the keys of :data:`SUMMARY_COLS`."""
    cov = np.cov(out.B.T)
    a, b, ang = bplane.ellipse_3sigma(cov)
    total = out.tcm1_dv + out.tcm2_dv
    rel = out.rel_err_tcm2[np.isfinite(out.rel_err_tcm2[:, 0])]
    rel3 = bplane.ellipse_3sigma(np.cov(rel.T))[0] if rel.shape[0] > 2 else np.nan
    ex1 = out.tcm1_dv > 0
    ex2 = out.tcm2_dv > 0
    return {"runs": int(out.B.shape[0]), "bplane_sma_3sigma_km": a, "bplane_smi_3sigma_km": b,
            "bplane_angle_deg": float(np.degrees(ang)), "miss_p997_km": bplane.miss_percentile(out.B, 99.7),
            "tcm1_dv_median_ms": float(np.median(out.tcm1_dv[ex1]) * 1e3) if ex1.any() else 0.0,
            "tcm2_dv_median_ms": float(np.median(out.tcm2_dv[ex2]) * 1e3) if ex2.any() else 0.0,
            "tcm_total_dv_p997_ms": float(np.percentile(total, 99.7) * 1e3),
            "tcm1_days_before_median": float(np.nanmedian(out.tcm1_t) / 86400) if ex1.any() else np.nan,
            "tcm2_hours_before_median": float(np.nanmedian(out.tcm2_t) / 3600) if ex2.any() else np.nan,
            "over_budget_share": float(np.mean(total > out.budget_kms * (1 + 1e-9))),
            "rel_err_tcm2_3sigma_km": float(rel3)}
