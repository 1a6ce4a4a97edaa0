"""The package's layers point down (issue 35), read from the import statements themselves (ast, nothing
imported): no module takes a private name (``_x``) from another package part, and the modules below the
stages (the package root, but for the command line on top) import no stage.

A known exception is listed with the reason; the test fails when one disappears (so the list shrinks) or a
new one appears.
"""
import ast
from pathlib import Path

import neoflyby

PKG = Path(neoflyby.__file__).parent
STAGES = {"ingest", "cr3bp", "prune", "impulsive", "flyby_catalogue", "refine", "navigation", "tours", "mass",
          "report"}
TOP = {"cli.py", "target.py", "diagnostics", "report"}     # on top of the stages: they may import any
# none left: the solver set-ups are built in the solvers' modules (impulsive.search.Setup.from_problem,
# refine.low_thrust.Problem.from_problem), so flyby_problem imports no stage
KNOWN_UPWARD: set = set()


def _imports():
    """(importing file parts, imported module parts, imported names) of every relative import."""
    for p in sorted(PKG.rglob("*.py")):
        rel = p.relative_to(PKG).parts
        for n in ast.walk(ast.parse(p.read_text(encoding="utf-8"))):
            if isinstance(n, ast.ImportFrom) and n.level:
                base = list(rel[:-1])[: len(rel) - n.level] if n.level > 1 else list(rel[:-1])
                mod = base + (n.module.split(".") if n.module else [])
                yield rel, mod, [a.name for a in n.names]


def _part(parts) -> str:
    """The package part a module belongs to: its subpackage, or the root module's own name."""
    return parts[0].removesuffix(".py")


def test_no_private_name_crosses_a_package_part():
    bad = []
    for rel, mod, names in _imports():
        private = [x for x in names if x.startswith("_") and not x.startswith("__")]
        if private and mod and _part(mod) != _part(rel):
            bad.append(f"{'/'.join(rel)} imports {private} from {'.'.join(mod)}")
    assert not bad, bad


def test_modules_below_the_stages_import_no_stage():
    found = set()
    for rel, mod, _ in _imports():
        if len(rel) == 1 and rel[0] not in TOP and mod and mod[0] in STAGES:
            found.add((rel[0], ".".join(mod)))
        if len(rel) > 1 and rel[0] not in STAGES and rel[0] not in TOP and mod and mod[0] in STAGES:
            found.add(("/".join(rel), ".".join(mod)))
    assert found == KNOWN_UPWARD, (found - KNOWN_UPWARD, KNOWN_UPWARD - found)


def test_the_checks_see_a_violation():
    """The parser finds an upward and a private import in a made-up module (the test can fail)."""
    src = "from .impulsive.stage import _finish\n"
    n = next(x for x in ast.walk(ast.parse(src)) if isinstance(x, ast.ImportFrom))
    assert n.level == 1 and n.module.split(".")[0] in STAGES and n.names[0].name.startswith("_")


# --------------------------------------------------------------------------- one way to fly a stored design
ROW_IMPULSE = ("dv2_syn_", "dv2_in_", "dv1_syn_", "dv1_in_")
PROPAGATORS = {"propagate", "sample", "sample_orbit", "propagate_state", "propagate_grid", "dop_propagate"}


def _flies_row_impulses(fn: ast.AST) -> bool:
    """Whether a function both reads a stored row's impulse columns (a string or f-string naming dv1_syn_/
    dv2_in_/... ) and calls a propagator (cr3bp.propagate / sample, nbody.sample_orbit / propagate_state,
    dop853.propagate_grid): a flight of a stored design written outside FlybyProblem."""
    reads = calls = False
    for n in ast.walk(fn):
        if isinstance(n, ast.Constant) and isinstance(n.value, str) and n.value.startswith(ROW_IMPULSE):
            reads = True
        if isinstance(n, ast.Call):
            f = n.func
            name = f.attr if isinstance(f, ast.Attribute) else f.id if isinstance(f, ast.Name) else ""
            calls |= name in PROPAGATORS
    return reads and calls


def _outer_functions(tree):
    for n in ast.walk(tree):
        if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef)):
            yield n


def test_only_flyby_problem_flies_a_stored_design():
    """FlybyProblem.fly / final_state are the one flight of a stored row (issue 35): no other function of the
    package reads a row's impulses and propagates them itself."""
    found = []
    for p in sorted(PKG.rglob("*.py")):
        if p.name == "flyby_problem.py":
            continue
        for fn in _outer_functions(ast.parse(p.read_text(encoding="utf-8"))):
            if _flies_row_impulses(fn):
                found.append(f"{p.relative_to(PKG)}:{fn.lineno} {fn.name}")
    assert not found, found


def test_the_flight_check_sees_a_reimplementation():
    """The scan flags the old browse-page flight (row impulses added by hand, then cr3bp.propagate)."""
    src = (
        "def cr3bp_path(r, s, mu):\n"
        "    s[3:] += np.array([r['dv1_syn_x_ms'], r['dv1_syn_y_ms'], r['dv1_syn_z_ms']])\n"
        "    return cr3bp.propagate(s, 1.0, mu)\n")
    fn = next(_outer_functions(ast.parse(src)))
    assert _flies_row_impulses(fn)
    assert not _flies_row_impulses(next(_outer_functions(ast.parse("def f(r):\n    return r['dv1_syn_x_ms']\n"))))
