"""Pin the CPU-dependent kernels of the numerical libraries, so that results do not turn on the x86 CPU kind.

OpenBLAS (the BLAS/LAPACK of numpy and scipy) picks its kernels when it is loaded, by CPU: on an AVX-512 CPU
(AMD znver4, Intel Skylake-X and later) its AVX-512 kernels round matrix products and solves differently from
the Haswell kernels every AVX2 CPU (znver3) uses. The halo orbit's differential corrector solves with them, and
the design stages' optimisers amplify a last-bit difference into another GA path. Measured on znver4 with the
constraints.txt stack: the L2 northern halo's x extent is 501140.1409879301 km with the default kernels and
501140.1921790661 km (the znver3 value of tests/expected/summary.json, to the last digit) with
``OPENBLAS_CORETYPE=Haswell``; numpy's own AVX-512 dispatch made no difference there, but its AVX-512 loops
(``X86_V4``, ``AVX512_ICL``, ``AVX512_SPR``) are switched off too, so that every AVX2 and AVX-512 x86 CPU runs
the same numpy and OpenBLAS code. numba compiles without fast-math (no FMA contraction, no reassociation), so
its kernels give the same results on these CPUs without a setting.

:func:`pin` sets ``OPENBLAS_CORETYPE`` and ``NPY_DISABLE_CPU_FEATURES`` in the environment when they are unset
and the CPU is an x86-64 with AVX2 and FMA (elsewhere it does nothing). Both are read when numpy loads, so it
must run before numpy is imported: the package's ``__init__`` calls it (the CLI and the scripts import
``neoflyby`` first), the Snakefile calls it (every job inherits the environment), and so does the tests'
conftest. A user's own value of either variable is kept; ``NEOFLYBY_NATIVE_KERNELS=1`` skips the pinning.
A script that imports numpy before ``neoflyby`` outside Snakemake (some of ``tests/benchmarks/``) runs the
native kernels. Cost: the pipeline's BLAS work is on small matrices; the stage times with and without the
pinning have not been compared.
"""

from __future__ import annotations

import os
import platform

OPENBLAS_CORE = "Haswell"
NUMPY_DISABLED = "X86_V4 AVX512_ICL AVX512_SPR"


def _x86_avx2() -> bool:
    if platform.machine().lower() not in ("x86_64", "amd64"):
        return False
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("flags"):
                    flags = set(line.split(":", 1)[1].split())
                    return {"avx2", "fma"} <= flags
    except OSError:
        return False
    return False


def pin(environ=None) -> dict:
    """Set the two variables (module docstring) in ``environ`` (default ``os.environ``) where unset; returns what
    it set ({} when nothing: another CPU, the variables already set, or ``NEOFLYBY_NATIVE_KERNELS=1``)."""
    env = os.environ if environ is None else environ
    if env.get("NEOFLYBY_NATIVE_KERNELS") == "1" or not _x86_avx2():
        return {}
    done = {}
    for k, v in (("OPENBLAS_CORETYPE", OPENBLAS_CORE), ("NPY_DISABLE_CPU_FEATURES", NUMPY_DISABLED)):
        if k not in env:
            env[k] = v
            done[k] = v
    return done
