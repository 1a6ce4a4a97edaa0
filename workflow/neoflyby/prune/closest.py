"""Closest pair between two sampled curves (the dense step of :meth:`neoflyby.prune.stage.ManifoldSet.nearest`).

Compiled without temporaries: the 241 x 241 distance matrix of the pruning's local re-sampling was most of
the stage's time as numpy arrays. The arithmetic is numpy's ``np.linalg.norm(P[:, None] - Q[None], axis=2)``
term by term (squares summed x, y, z in that order, then the square root, no fused multiply-add) and the
minimum is the first in row-major order, as ``np.argmin`` returns it, so the result is bit-identical.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def closest_pair(P: np.ndarray, Q: np.ndarray):
    """(i, j, |P[i] - Q[j]|) of the smallest distance between rows of P (n, >=3) and Q (m, 3); any length
    unit (the same for both). The first (i, j) in row-major order wins a tie."""
    best = math.inf
    bi = 0
    bj = 0
    for i in range(P.shape[0]):
        px, py, pz = P[i, 0], P[i, 1], P[i, 2]
        for j in range(Q.shape[0]):
            dx = px - Q[j, 0]
            dy = py - Q[j, 1]
            dz = pz - Q[j, 2]
            s = dx * dx
            s = s + dy * dy
            s = s + dz * dz
            d = math.sqrt(s)
            if d < best:
                best = d
                bi = i
                bj = j
    return bi, bj, best
