"""Hermite-Simpson (separated) transcription of a thrusting trajectory into an NLP, shared by both
collocations of the package (the low-thrust flyby, 01 section 5, and the tour, 03 section 4).

On ``n_int`` intervals the states sit at nodes (even columns of ``X``) and
interval midpoints (odd columns); the controls ``U`` (thrust direction x
throttle, |U| <= 1) and the throttle slack ``G`` at the nodes, midpoints
taking the mean of their nodes. Each interval k of length h_k contributes
the separated Hermite-Simpson defects

    x_c - [ (x_a + x_b) / 2 + h_k / 8 (f_a - f_b) ] = 0,
    x_b - x_a - h_k / 6 (f_a + 4 f_c + f_b)          = 0,

and each node the path constraint |U_j|^2 - G_j^2 = 0 (bounds on G keep the
throttle in [0, 1]); the objective maximises the final mass (the state's
last component). Units are the caller's (non-dimensional in both users);
the right-hand side, the parameter vector and the interval lengths are the
caller's too, so one builder serves any dynamics.

NLPs are cached per process by the caller's structural key (the pykep
lesson: one IPOPT instance per structure, everything problem-specific as NLP
parameters or bounds).
"""

from __future__ import annotations

from typing import NamedTuple

_SOLVERS: dict = {}


class Sizes(NamedTuple):
    """The NLP's sizes: state and control dimensions, collocation intervals, parameter-vector entries."""

    n_state: int
    n_ctrl: int
    n_int: int
    n_param: int


def hermite_simpson_solver(key: tuple, name: str, sizes: Sizes, rhs, interval, max_iter: int, tol: float,
                           extra_opts: dict | None = None):
    """The cached IPOPT solver of the transcription of ``sizes`` (:class:`Sizes`), and its sizes.

    ``rhs(x, u, g, j, p)``: state derivative at collocation point j (CasADi expressions; ``p`` the parameter
    vector of ``n_param`` entries); ``interval(k, p)``: the length of interval k. Returns ``(solver, nc,
    n_defects, n_path)`` with nc = 2 n_int + 1 collocation points; the NLP's variables are
    ``vertcat(vec(X), vec(U), vec(G))`` and its constraints the defects then the path constraints.
    """
    full = (name, key, max_iter, tol)
    if full in _SOLVERS:
        return _SOLVERS[full]
    n_state, n_ctrl, n_int, n_param = sizes
    import casadi as ca

    nc = 2 * n_int + 1
    X = ca.SX.sym("X", n_state, nc)
    U = ca.SX.sym("U", n_ctrl, n_int + 1)
    Gm = ca.SX.sym("G", 1, n_int + 1)
    p = ca.SX.sym("p", n_param)

    def ctrl(j):  # controls at collocation point j: nodes stored, midpoints the mean of their nodes
        if j % 2 == 0:
            return U[:, j // 2], Gm[0, j // 2]
        return 0.5 * (U[:, j // 2] + U[:, j // 2 + 1]), 0.5 * (Gm[0, j // 2] + Gm[0, j // 2 + 1])

    F = [rhs(X[:, j], *ctrl(j), j, p) for j in range(nc)]
    g = []
    for k in range(n_int):
        a, c, b = 2 * k, 2 * k + 1, 2 * k + 2
        h = interval(k, p)
        g.append(X[:, c] - (0.5 * (X[:, a] + X[:, b]) + h / 8 * (F[a] - F[b])))
        g.append(X[:, b] - X[:, a] - h / 6 * (F[a] + 4 * F[c] + F[b]))
    path = [ca.sumsqr(U[:, j]) - Gm[0, j] ** 2 for j in range(n_int + 1)]
    w = ca.vertcat(ca.vec(X), ca.vec(U), ca.vec(Gm))
    nlp = {"x": w, "p": p, "f": -X[n_state - 1, nc - 1], "g": ca.vertcat(*g, *path)}
    opts = {"ipopt.print_level": 0, "print_time": 0, "ipopt.sb": "yes", "ipopt.max_iter": int(max_iter),
            "ipopt.tol": float(tol), **(extra_opts or {}), "ipopt.mu_strategy": "adaptive"}
    out = (ca.nlpsol(name, "ipopt", nlp, opts), nc, 2 * n_state * n_int, n_int + 1)
    _SOLVERS[full] = out
    return out
