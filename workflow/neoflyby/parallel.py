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


def pmap(fn, items: list, workers: int, progress=None) -> list:
    """[fn(item) for item in items] over ``workers`` forked processes (in order); ``progress()`` is called
    once per finished item (in order of the items)."""
    global _FN
    out = []
    if workers <= 1 or len(items) <= 1:
        for x in items:
            out.append(fn(x))
            if progress is not None:
                progress()
        return out
    _FN = fn
    try:
        with mp.get_context("fork").Pool(workers) as pool:
            for r in pool.imap(_call, items, chunksize=1):
                out.append(r)
                if progress is not None:
                    progress()
        return out
    finally:
        _FN = None
