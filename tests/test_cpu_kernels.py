"""The numerical libraries' CPU-dependent kernels are pinned before numpy loads (neoflyby._cpu_kernels): the
same OpenBLAS kernels and numpy SIMD loops on every AVX2/AVX-512 x86 CPU, so the expected summary holds across
them (tests/expected/README.md)."""

import subprocess
import sys

import pytest

from neoflyby import _cpu_kernels as ck


def test_pin_sets_only_what_is_unset_and_can_be_skipped():
    if not ck._x86_avx2():
        assert ck.pin({}) == {}
        return
    env = {}
    assert ck.pin(env) == {"OPENBLAS_CORETYPE": "Haswell", "NPY_DISABLE_CPU_FEATURES": ck.NUMPY_DISABLED}
    assert env["OPENBLAS_CORETYPE"] == "Haswell"
    mine = {"OPENBLAS_CORETYPE": "Zen"}
    assert ck.pin(mine) == {"NPY_DISABLE_CPU_FEATURES": ck.NUMPY_DISABLED} and mine["OPENBLAS_CORETYPE"] == "Zen"
    assert ck.pin({"NEOFLYBY_NATIVE_KERNELS": "1"}) == {}


@pytest.mark.parametrize("entry", ["import neoflyby", "import neoflyby.cli"])
def test_importing_the_package_first_loads_the_pinned_kernels(entry):
    """In a fresh interpreter that imports the package before numpy, OpenBLAS runs its Haswell kernels and
    numpy has no AVX-512 loops; the same solve gives the same bits as with the variables set by hand."""
    pytest.importorskip("threadpoolctl")
    if not ck._x86_avx2():
        pytest.skip("not an x86-64 CPU with AVX2 and FMA: nothing is pinned")
    code = (f"{entry}\nimport numpy as np, threadpoolctl\n"
            "from numpy._core._multiarray_umath import __cpu_features__ as f\n"
            "arch = {i.get('architecture') for i in threadpoolctl.threadpool_info() if i['internal_api'] == 'openblas'}\n"
            "a = np.random.default_rng(5).standard_normal((40, 40)); b = np.arange(40.0)\n"
            "print(sorted(arch), bool(f.get('X86_V4')), np.linalg.solve(a @ a.T + np.eye(40), b).tobytes().hex())")
    env = {k: v for k, v in __import__("os").environ.items()
           if k not in ("OPENBLAS_CORETYPE", "NPY_DISABLE_CPU_FEATURES", "NEOFLYBY_NATIVE_KERNELS")}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True).stdout.split()
    assert out[0] == "['Haswell']" and out[1] == "False"
    by_hand = subprocess.run([sys.executable, "-c", code.replace(entry, "import os")], capture_output=True, text=True,
                             env={**env, "OPENBLAS_CORETYPE": "Haswell", "NPY_DISABLE_CPU_FEATURES": ck.NUMPY_DISABLED},
                             check=True).stdout.split()
    assert out == by_hand
