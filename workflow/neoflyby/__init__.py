"""neoflyby: near-Earth-asteroid flybys from Sun-Earth L1/L2.

Layering (imports point down only):

* ``constants``, ``timescales``, ``io``, ``elements``, ``moid`` - bottom.
* ``ephem`` (DE421 via spiceypy) and ``frames``.
* ``dynamics`` - compiled right-hand sides and integrators.
* stage packages, named after the pipeline's stages and rule files
  (``workflow/rules/<stage>.smk``): ``ingest``, ``cr3bp``, ``prune``,
  ``impulsive``, ``flyby_catalogue``, ``refine``, ``navigation``, ``tours``,
  ``mass``, ``report``; each has a ``stage.py`` (tables in, tables out) beside
  its science modules.
* ``diagnostics`` (rerunnable diagnoses of a finished run), ``diff``,
  ``cli`` on top.
"""

from . import _cpu_kernels

_cpu_kernels.pin()   # before numpy loads: the same BLAS and SIMD kernels on every AVX2/AVX-512 x86 CPU

from importlib.metadata import PackageNotFoundError, version  # noqa: E402

try:
    __version__ = version("neoflyby")
except PackageNotFoundError:  # running from a source tree without install
    __version__ = "0.0.0+unknown"

from . import _numba_cache as _nc

_nc.ensure_consistent()
