"""The software environment a result was computed in: versions of the numerical stack and the commit.

The test record moves with numpy, scipy, numba/llvmlite, casadi and its IPOPT, pymoo, lamberthub and astropy
(and its IERS/leap-second data), so every artifact's provenance carries :func:`environment`
(:func:`neoflyby.io.provenance`), ``neoflyby info`` prints it, the report shows it, and ``neoflyby diff``
prints the environment difference of two runs before their artifact differences (:func:`difference`).
"""

from __future__ import annotations

import copy
import functools
import platform
import subprocess
import sys
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

from . import __version__

# the distributions whose versions can move a number of the pipeline (PyPI names)
STACK = ("numpy", "scipy", "numba", "llvmlite", "casadi", "pymoo", "lamberthub", "astropy", "astropy-iers-data",
         "pandas", "pyarrow", "skyfield-data", "spiceypy", "snakemake")


def _ipopt_version() -> str | None:
    """IPOPT's version from the library casadi bundles (``libipopt.so.3.14.19``); None without casadi."""
    try:
        from importlib.util import find_spec

        spec = find_spec("casadi")
    except (ImportError, ValueError):
        return None
    if spec is None or not spec.submodule_search_locations:
        return None
    best = None
    for p in Path(list(spec.submodule_search_locations)[0]).glob("libipopt*.so.*.*.*"):
        v = p.name.split(".so.", 1)[1]
        if all(x.isdigit() for x in v.split(".")):
            best = max(best or v, v, key=lambda s: tuple(int(x) for x in s.split(".")))
    return best


def _commit() -> str:
    """The git commit of the checkout holding the package (``+dirty`` when anything in it differs from the
    commit: tracked changes or new files git does not ignore), or "not a git checkout" (an installed wheel, an
    exported tree)."""
    here = Path(__file__).resolve().parent
    try:
        # this very file must be tracked there: a wheel installed into a venv inside some repository is not it
        tracked = subprocess.run(["git", "-C", str(here), "ls-files", "--error-unmatch", Path(__file__).name],
                                 capture_output=True, text=True, timeout=10)
        head = subprocess.run(["git", "-C", str(here), "rev-parse", "HEAD"], capture_output=True, text=True,
                              timeout=10)
        if tracked.returncode != 0 or head.returncode != 0:
            return "not a git checkout"
        # any change of the checkout counts (scripts, rules, configuration move results too), untracked
        # non-ignored files included (a new module not yet committed)
        dirty = subprocess.run(["git", "-C", str(here), "status", "--porcelain"], capture_output=True, text=True,
                               timeout=10)
        return head.stdout.strip() + ("+dirty" if dirty.stdout.strip() else "")
    except (OSError, subprocess.SubprocessError):
        return "not a git checkout"


def environment() -> dict:
    """{"neoflyby", "commit", "python", "platform", "packages": {distribution: version or None}} of this process
    (computed once per process, a fresh copy per call so that a caller's edit stays its own)."""
    return copy.deepcopy(_environment())


@functools.lru_cache(maxsize=1)
def _environment() -> dict:
    pk = {}
    for name in STACK:
        try:
            pk[name] = version(name)
        except PackageNotFoundError:
            pk[name] = None
    pk["ipopt (casadi)"] = _ipopt_version()
    return {"neoflyby": __version__, "commit": _commit(), "python": sys.version.split()[0],
            "platform": f"{platform.system()} {platform.machine()}", "packages": pk}


def flatten(env: dict | None) -> dict:
    """{"commit": ..., "numpy": ..., ...}: one level, for comparison and display."""
    if not env:
        return {}
    out = {k: v for k, v in env.items() if k != "packages"}
    out.update(env.get("packages") or {})
    return out


def difference(env_a: dict | None, env_b: dict | None) -> dict:
    """{name: (value in A, value in B)} of the entries that differ (missing: None)."""
    fa, fb = flatten(env_a), flatten(env_b)
    return {k: (fa.get(k), fb.get(k)) for k in sorted(set(fa) | set(fb), key=str) if fa.get(k) != fb.get(k)}
