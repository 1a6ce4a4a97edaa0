"""How a sharded rule splits its rows into batches (``<name>_batch`` rules, ``ingest.n_batches`` and the
stages' ``n_batches``): contiguous slices for the catalogue-wide ingest work, interleaved positions for the
design stages. Every row falls in exactly one batch; a row's result never depends on its batch.
"""

from __future__ import annotations

import numpy as np


def batch_slice(n: int, n_batches: int, batch: int) -> slice:
    """Contiguous slice of ``n`` rows for ``batch`` of ``n_batches``."""
    if not 0 <= batch < n_batches:
        raise ValueError(f"batch {batch} outside 0..{n_batches - 1}")
    edges = np.linspace(0, n, n_batches + 1).round().astype(int)
    return slice(int(edges[batch]), int(edges[batch + 1]))


def batch_interleaved(n: int, n_batches: int, batch: int) -> np.ndarray:
    """Positions ``batch, batch + n_batches, ...`` of ``n`` rows: batch ``batch`` of ``n_batches``, every row in
    exactly one batch. For the design stages, whose rows in key order come in clusters of similar cost (one
    asteroid's departure points and L-points): an interleaved batch takes a share of every cluster, where a
    contiguous slice can take a whole dear one (the full run at a1561f1, per-row times of the low-thrust
    ephemeris rows: contiguous batches 481-849 s, interleaved 542-646 s). Each row's result does not depend
    on its batch (its seed is its key), so the gathered artifact is the same."""
    if not 0 <= batch < n_batches:
        raise ValueError(f"batch {batch} outside 0..{n_batches - 1}")
    return np.arange(batch, n, n_batches)
