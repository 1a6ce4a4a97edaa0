"""The numba cache guard (neoflyby._numba_cache): which edits purge the compiled kernels."""
from neoflyby import _numba_cache as nc


def test_the_compiled_sources_are_the_numba_modules_and_their_imports_not_every_mention():
    rel = {str(p.relative_to(nc.PKG)) for p in nc.compiled_sources()}
    # kernels and what they import (a GM constant frozen into compiled code)
    assert {"impulsive/corrector.py", "dynamics/dop853.py", "ingest/encounters.py", "constants.py"} <= rel
    # modules that only name numba (the CLI's version list, the row memo's library list, a docstring)
    assert not {"cli.py", "rowmemo.py", "target.py", "__init__.py", "report/browse.py"} & rel
    assert nc._USES_NUMBA.search("from numba import njit\n") and nc._USES_NUMBA.search("    import numba\n")
    assert not nc._USES_NUMBA.search('for pkg in ("numpy", "numba"):\n') and not nc._USES_NUMBA.search("numbafoo\n")
