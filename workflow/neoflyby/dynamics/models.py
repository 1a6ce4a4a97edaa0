"""Registry of compiled right-hand sides and event functions, selected by integer id.

Why ids and not function arguments: numba's on-disk cache does not survive
functions that take other compiled functions as arguments (the cache
index stores dispatcher types that cannot be restored in a new process,
so every process recompiles and re-saving can fail). With one context
type and an integer id, every driver in :mod:`.dop853` is an ordinary
cacheable function, compiled once per machine.

Context (one numba type for every model), built by :func:`make_ctx`:
``(meta, coef, seg_of, rot, codes, gms, params)`` - the DE421 tables, the
ECLIPJ2000 rotation, perturber codes and GMs, and a float64 parameter
vector whose meaning depends on the model (see each model's module).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from . import cr3bp_kernels as ck
from . import flyby_kernels as fk
from . import nbody_kernels as nk
from . import thrust_kernels as tk
from ..ephem.de421 import load_tables
from ..frames import ECL_FROM_EQ

NBODY, NBODY_STM, CR3BP, CR3BP_STM = 0, 1, 2, 3
NBODY_THRUST, NBODY_THRUST_STM, CR3BP_THRUST, CR3BP_THRUST_STM = 4, 5, 6, 7
DUAL_FLYBY = 8
EV_EARTH_RANGE_RATE, EV_Y_ZERO = 0, 1

STATE_SIZE = {NBODY: 6, NBODY_STM: 42, CR3BP: 6, CR3BP_STM: 42, NBODY_THRUST: 10, NBODY_THRUST_STM: 110,
              CR3BP_THRUST: 10, CR3BP_THRUST_STM: 110, DUAL_FLYBY: 18}


@njit(cache=True)
def rhs(model, t, y, out, ctx):
    if model == NBODY:
        nk.rhs(t, y, out, ctx)
    elif model == NBODY_STM:
        nk.rhs_stm(t, y, out, ctx)
    elif model == CR3BP:
        ck.rhs(t, y, out, ctx[6])
    elif model == CR3BP_STM:
        ck.rhs_stm(t, y, out, ctx[6])
    elif model == CR3BP_THRUST:
        tk.rhs_cr3bp(t, y, out, ctx[6], False)
    elif model == CR3BP_THRUST_STM:
        tk.rhs_cr3bp(t, y, out, ctx[6], True)
    elif model == NBODY_THRUST:
        tk.rhs_nbody(t, y, out, ctx, False)
    elif model == NBODY_THRUST_STM:
        tk.rhs_nbody(t, y, out, ctx, True)
    elif model == DUAL_FLYBY:
        fk.rhs(t, y, out, ctx[6])
    else:
        raise ValueError("unknown dynamical model id")


@njit(cache=True)
def event(ev, t, y, ctx):
    if ev == EV_EARTH_RANGE_RATE:
        return nk.earth_range_rate(t, y, ctx)
    elif ev == EV_Y_ZERO:
        return y[1]
    raise ValueError("unknown event id")


def make_ctx(codes=None, gms=None, params=()):
    """Context tuple with the DE421 tables and the given perturbers/parameters."""
    tab = load_tables()
    codes = np.zeros(0, dtype=np.int64) if codes is None else np.asarray(codes, dtype=np.int64)
    gms = np.zeros(0) if gms is None else np.asarray(gms, dtype=np.float64)
    return (tab.meta, tab.coef, tab.seg_of, np.ascontiguousarray(ECL_FROM_EQ), codes, gms,
            np.asarray(params, dtype=np.float64))
