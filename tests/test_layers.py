"""The package's layers point down (issue 35), read from the import statements themselves (ast, nothing
imported): no module takes a private name (``_x``) from another package part, and the modules below the
stages (the package root, but for the command line on top) import no stage.

A known exception is listed with the reason; the test fails when one disappears (so the list shrinks) or a
new one appears.
"""
import ast
import sys
from pathlib import Path

import neoflyby

sys.path.insert(0, str(Path(__file__).resolve().parent / "benchmarks"))
import code_shape as shape  # noqa: E402  (the scanners the before/after figures of issue 35 use)

PKG = Path(neoflyby.__file__).parent
STAGES = shape.STAGES
# none left: the solver set-ups are built in the solvers' modules (impulsive.search.Setup.from_problem,
# refine.low_thrust.Problem.from_problem), so flyby_problem imports no stage
KNOWN_UPWARD: set = set()


def test_no_private_name_crosses_a_package_part():
    bad = shape.private_crossings(PKG)
    assert not bad, bad


def test_modules_below_the_stages_import_no_stage():
    found = shape.upward_imports(PKG)
    assert found == KNOWN_UPWARD, (found - KNOWN_UPWARD, KNOWN_UPWARD - found)


def test_the_checks_see_a_violation(tmp_path):
    """The scanners find an upward and a private import in a made-up package (the tests can fail)."""
    (tmp_path / "impulsive").mkdir()
    (tmp_path / "impulsive" / "stage.py").write_text("def _finish():\n    pass\n")
    (tmp_path / "shared.py").write_text("from .impulsive.stage import _finish\n")
    assert shape.upward_imports(tmp_path) == {("shared.py", "impulsive.stage")}
    assert shape.private_crossings(tmp_path) == ["shared.py imports ['_finish'] from impulsive.stage"]


# --------------------------------------------------------------------------- one way to fly a stored design
def test_only_flyby_problem_flies_a_stored_design():
    """FlybyProblem.fly / final_state are the one flight of a stored row (issue 35): no other function of the
    package reads a row's impulses and propagates them itself (the scan of tests/benchmarks/code_shape.py)."""
    assert not shape.flight_reimplementations(PKG)


def test_the_flight_check_sees_a_reimplementation():
    """The scan flags the old browse-page flight (row impulses added by hand, then cr3bp.propagate)."""
    src = (
        "def cr3bp_path(r, s, mu):\n"
        "    s[3:] += np.array([r['dv1_syn_x_ms'], r['dv1_syn_y_ms'], r['dv1_syn_z_ms']])\n"
        "    return cr3bp.propagate(s, 1.0, mu)\n")
    assert shape.flies_row_impulses(ast.parse(src).body[0])
    assert not shape.flies_row_impulses(ast.parse("def f(r):\n    return r['dv1_syn_x_ms']\n").body[0])


# package imports that stay inside functions, with the reason: the command line imports a command's stage when
# the command runs (``neoflyby --help`` stays at 0.2 s); config.py and ingest/mpc.py are read by the Snakefile
# at start-up, and DE421 (numba) and the time scales (astropy) cost 0.8 s there; the row memo reads DE421's hash
# only for a stage's code; the flyby view (neoflyby flybys / show) loads the impulsive stage (0.6 s) only to
# answer another budget or TOF limit than the run's
DEFERRED = {"cli.py": None, "config.py": {".ephem.de421", ".timescales"}, "ingest/mpc.py": {"..timescales"},
            "rowmemo.py": {".ephem.de421"}, "flyby_catalogue/view.py": {"..impulsive"}}


def test_package_imports_sit_at_the_top_of_their_module():
    """Every package import is at its module's top (issue 35: so that a real import cycle shows at import time),
    but for the deferred ones of :data:`DEFERRED`."""
    bad = [f"{f}:{line} imports {mod} inside a function" for f, line, mod in shape.local_package_imports(PKG)
           if f not in DEFERRED or (DEFERRED[f] is not None and mod not in DEFERRED[f])]
    assert not bad, bad
