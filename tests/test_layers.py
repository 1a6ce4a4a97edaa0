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
# flyby_problem builds the solver set-ups of the impulsive search and of the low-thrust transcription; moving
# those set-ups below it (or building its inputs without them) is the remaining step of issue 35's layering
KNOWN_UPWARD = {("flyby_problem.py", "impulsive.search"), ("flyby_problem.py", "refine.low_thrust")}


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
