"""B-plane frame and linear B-plane maps (02 section 4.2; Kizner's convention).

S = v_rel / |v_rel| (spacecraft velocity relative to the asteroid at the
nominal encounter), T = S x k / |S x k| with k the ECLIPJ2000 pole, R = S x T.
A relative-position deviation dr at the nominal encounter epoch maps to the
B-plane as (T . dr, R . dr); the component along S is a shift of the
encounter time, not a miss (linear theory). Units follow the input (km).
"""

from __future__ import annotations

import numpy as np


def frame(v_rel, pole=(0.0, 0.0, 1.0)):
    """(S, T, R) unit vectors (3,) each."""
    S = np.asarray(v_rel, float) / np.linalg.norm(v_rel)
    T = np.cross(S, pole)
    n = np.linalg.norm(T)
    if n < 1e-8:
        raise ValueError("relative velocity parallel to the reference pole: B-plane T axis undefined")
    T /= n
    R = np.cross(S, T)
    return S, T, R


def projector(v_rel):
    """2x3 matrix M with B = M dr (B_T, B_R)."""
    _, T, R = frame(v_rel)
    return np.vstack([T, R])


def ellipse_3sigma(cov2):
    """3-sigma ellipse of a 2x2 covariance: (semi-major, semi-minor, angle of the major axis from T, rad)."""
    w, V = np.linalg.eigh(np.asarray(cov2, float))
    w = np.clip(w, 0.0, None)
    a, b = 3.0 * np.sqrt(w[1]), 3.0 * np.sqrt(w[0])
    ang = float(np.arctan2(V[1, 1], V[0, 1]))
    return float(a), float(b), ang


def miss_percentile(B, q=99.7):
    """Percentile of the B-plane miss distance |B| over samples B (n, 2)."""
    return float(np.percentile(np.linalg.norm(B, axis=1), q))
