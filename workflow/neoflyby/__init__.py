"""neoflyby: near-Earth-asteroid flybys from Sun-Earth L1/L2.

Layering (imports point down only):

* ``constants``, ``timescales``, ``io``, ``elements``, ``moid``, ``data`` (package data), ``environment``,
  ``artifacts`` (the registry), ``sharding``, ``parallel`` - bottom.
* ``ephem`` (DE421 via spiceypy), ``frames``, ``astrometry`` and ``interpolation`` (``HermiteEphemeris``).
* ``dynamics`` - compiled right-hand sides and integrators, the n-body sampler (``nbody.sample_orbit``), the
  CR3BP frame and units (``dynamics.cr3bp.ND``, ``units``).
* ``design_rows`` (the design-table contract the design stages share) and ``flyby_problem``.
* stage packages, named after the pipeline's stages and rule files
  (``workflow/rules/<stage>.smk``): ``ingest``, ``cr3bp``, ``prune``,
  ``impulsive``, ``flyby_catalogue``, ``refine``, ``navigation``, ``tours``,
  ``mass``, ``report``; each has a ``stage.py`` (tables in, tables out) beside
  its science modules.
* ``diagnostics`` (rerunnable diagnoses of a finished run), ``diff``,
  ``target`` and ``cli`` on top.

No stage takes a private name of another, and nothing below the stages imports one (``tests/test_layers.py``
reads the import statements; the solvers build their set-ups from ``flyby_problem``, not the reverse).
"""

from . import _cpu_kernels

_cpu_kernels.pin()   # before numpy loads: the same BLAS and SIMD kernels on every AVX2/AVX-512 x86 CPU

import logging as _logging  # noqa: E402
from importlib.metadata import PackageNotFoundError, version  # noqa: E402

# a library's loggers print nothing unless the application configures them (the rules do: neoflyby.runlog)
_logging.getLogger("neoflyby").addHandler(_logging.NullHandler())

try:
    __version__ = version("neoflyby")
except PackageNotFoundError:  # running from a source tree without install
    __version__ = "0.0.0+unknown"

from . import _numba_cache as _nc

_nc.ensure_consistent()
