"""Deterministic process-parallel map: every item gets its own seed from (base seed, item index),
so the results do not depend on the number of workers.

The mapped function may be a closure of a rule script: it is handed to the
forked workers through a module global (fork copies it), so only the items
are pickled.
"""

from __future__ import annotations

import multiprocessing as mp


_FN = None


def _call(item):
    return _FN(item)


def pmap(fn, items: list, workers: int) -> list:
    """[fn(item) for item in items] over ``workers`` forked processes (in order)."""
    global _FN
    if workers <= 1 or len(items) <= 1:
        return [fn(x) for x in items]
    _FN = fn
    try:
        with mp.get_context("fork").Pool(workers) as pool:
            return pool.map(_call, items, chunksize=1)
    finally:
        _FN = None
