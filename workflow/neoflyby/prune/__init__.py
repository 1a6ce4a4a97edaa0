"""Prune stage: (asteroid, L-point, departure point) candidates near the unstable manifolds, with the Earth MOID (study 01 section 3.3)."""
