"""Figures of the code's shape (issue: code shape; issue 35's before/after table): run from the repository root.

    python tests/benchmarks/code_shape.py [--root .]

Prints: the longest functions (lines), the compiled (numba) entry points with
the most arguments, the list/tuple literals that spell out an artifact's key
columns (a literal holding both "designation" and "ca_tdb_jd", or both
"lpoint" and "departure_index") outside the artifact registry, schema keys
with a description, the lines of the test configuration overlay, and issue
35's figures: imports that point up (a module below the stages importing a
stage) or take a private name from another package part, functions that fly
a stored design's impulses themselves (outside ``flyby_problem.py``), strings
naming an artifact's file outside the registry, rule scripts over 30 lines,
and non-compiled functions with more than 8 parameters. ``--root`` may be an
older checkout (``git worktree add /tmp/old REV``) for the "before" column; the
artifact file names are those of the current registry.

The scanners (:func:`relative_imports`, :func:`flies_row_impulses`) are the
ones ``tests/test_layers.py`` asserts on.
"""
from __future__ import annotations

import argparse
import ast
import json
from pathlib import Path


def functions(paths):
    for p in paths:
        tree = ast.parse(p.read_text())
        for n in ast.walk(tree):
            if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef)):
                jit = any("njit" in ast.unparse(d) or "jit" == ast.unparse(d).split("(")[0] for d in n.decorator_list)
                yield p, n, jit


def key_literals(paths, registry: Path):
    pairs = [("designation", "ca_tdb_jd"), ("lpoint", "departure_index")]
    for p in paths:
        if p.resolve() == registry.resolve():
            continue
        for n in ast.walk(ast.parse(p.read_text())):
            if isinstance(n, (ast.List, ast.Tuple)):
                vals = {e.value for e in n.elts if isinstance(e, ast.Constant) and isinstance(e.value, str)}
                if any(a in vals and b in vals for a, b in pairs):
                    yield p, n.lineno


STAGES = {"ingest", "cr3bp", "prune", "impulsive", "flyby_catalogue", "refine", "navigation", "tours", "mass",
          "report"}
TOP = {"cli.py", "target.py", "diagnostics", "report"}     # on top of the stages: they may import any
ROW_IMPULSE = ("dv2_syn_", "dv2_in_", "dv1_syn_", "dv1_in_")
PROPAGATORS = {"propagate", "sample", "sample_orbit", "propagate_state", "propagate_grid"}


def relative_imports(pkg: Path):
    """(importing file parts, imported module parts, imported names) of every relative import of the package."""
    for p in sorted(pkg.rglob("*.py")):
        rel = p.relative_to(pkg).parts
        for n in ast.walk(ast.parse(p.read_text(encoding="utf-8"))):
            if isinstance(n, ast.ImportFrom) and n.level:
                base = list(rel[:-1])[: len(rel) - n.level] if n.level > 1 else list(rel[:-1])
                yield rel, base + (n.module.split(".") if n.module else []), [a.name for a in n.names]


def part(parts) -> str:
    """The package part a module belongs to: its subpackage, or the root module's own name."""
    return parts[0].removesuffix(".py")


def private_crossings(pkg: Path) -> list[str]:
    """Imports of a private name (``_x``) from another package part."""
    out = []
    for rel, mod, names in relative_imports(pkg):
        private = [x for x in names if x.startswith("_") and not x.startswith("__")]
        if private and mod and part(mod) != part(rel):
            out.append(f"{'/'.join(rel)} imports {private} from {'.'.join(mod)}")
    return out


def upward_imports(pkg: Path) -> set:
    """(module, stage module) pairs where a module below the stages imports a stage."""
    found = set()
    for rel, mod, _ in relative_imports(pkg):
        below = rel[0] not in STAGES and rel[0] not in TOP
        if below and mod and mod[0] in STAGES:
            found.add(("/".join(rel), ".".join(mod)))
    return found


def flies_row_impulses(fn: ast.AST) -> bool:
    """Whether a function both reads a stored row's impulse columns (a string naming dv1_syn_/dv2_in_/...) and
    calls a propagator (cr3bp.propagate / sample, nbody.sample_orbit / propagate_state, dop853.propagate_grid):
    a flight of a stored design written outside FlybyProblem."""
    reads = calls = False
    for n in ast.walk(fn):
        if isinstance(n, ast.Constant) and isinstance(n.value, str) and n.value.startswith(ROW_IMPULSE):
            reads = True
        if isinstance(n, ast.Call):
            f = n.func
            name = f.attr if isinstance(f, ast.Attribute) else f.id if isinstance(f, ast.Name) else ""
            calls |= name in PROPAGATORS
    return reads and calls


def flight_reimplementations(pkg: Path) -> list[str]:
    return [f"{p.relative_to(pkg)}:{n.lineno} {n.name}" for p in sorted(pkg.rglob("*.py"))
            if p.name != "flyby_problem.py"
            for n in ast.walk(ast.parse(p.read_text(encoding="utf-8")))
            if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef)) and flies_row_impulses(n)]


def local_package_imports(pkg: Path) -> list[tuple[str, int, str]]:
    """(module file, line, imported package module) of every import of the package inside a function."""
    out = []
    for p in sorted(pkg.rglob("*.py")):
        rel = p.relative_to(pkg)
        for fn in ast.walk(ast.parse(p.read_text(encoding="utf-8"))):
            if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
                for st in ast.walk(fn):
                    if isinstance(st, ast.ImportFrom) and st.level:
                        out.append((str(rel), st.lineno, "." * st.level + (st.module or "")))
    return sorted(set(out))


def n_params(fn) -> int:
    a = fn.args
    names = [x.arg for x in a.posonlyargs + a.args + a.kwonlyargs]
    return len([x for x in names if x not in ("self", "cls")])


def artifact_file_strings(pkg: Path) -> int:
    """Strings of the package's code (docstrings aside) ending in a registered artifact's file name, outside
    the registry module."""
    from neoflyby import artifacts as A

    files = {a.path.rsplit("/", 1)[-1] for a in A.REGISTRY if a.is_table and "{" not in a.path}
    files |= {a.path.rsplit("/", 1)[-1].format(model=m) for a in A.REGISTRY if "{model}" in a.path for m in A.MODELS}
    n = 0
    for p in sorted(pkg.rglob("*.py")):
        if p.name == "artifacts.py" and p.parent == pkg:
            continue
        tree = ast.parse(p.read_text(encoding="utf-8"))
        docs = {id(x.body[0].value) for x in ast.walk(tree)
                if isinstance(x, (ast.Module, ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)) and x.body
                and isinstance(x.body[0], ast.Expr) and isinstance(x.body[0].value, ast.Constant)}
        n += sum(1 for x in ast.walk(tree) if isinstance(x, ast.Constant) and isinstance(x.value, str)
                 and id(x) not in docs and any(x.value.endswith(f) for f in files))
    return n


def issue35(root: Path, fns) -> None:
    pkg = root / "workflow" / "neoflyby"
    priv, up, fl = private_crossings(pkg), upward_imports(pkg), flight_reimplementations(pkg)
    scripts = sorted((root / "scripts").glob("*.py"))
    long_scripts = [(len(p.read_text().splitlines()), p.name) for p in scripts]
    long_scripts = sorted([x for x in long_scripts if x[0] > 30], reverse=True)
    wide = sorted(((n_params(n), p, n) for _, p, n, jit in fns if not jit and n_params(n) > 8), key=lambda x: -x[0])
    print("issue 35 figures:")
    print(f"  imports taking a private name across package parts: {len(priv)}")
    for x in priv:
        print(f"    {x}")
    print(f"  imports pointing up (below the stages into a stage): {len(up)}")
    for x in sorted(up):
        print(f"    {x[0]} -> {x[1]}")
    print(f"  functions flying a stored design's impulses outside flyby_problem.py: {len(fl)}")
    for x in fl:
        print(f"    {x}")
    print(f"  strings naming an artifact file outside the registry: {artifact_file_strings(pkg)}")
    loc = local_package_imports(pkg)
    by_file: dict = {}
    for f, _, _ in loc:
        by_file[f] = by_file.get(f, 0) + 1
    print(f"  package imports inside functions: {len(loc)} in {len(by_file)} modules "
          f"({', '.join(f'{f} {n}' for f, n in sorted(by_file.items(), key=lambda x: -x[1])[:6])})")
    print(f"  rule scripts over 30 lines: {len(long_scripts)} of {len(scripts)}")
    for ln, name in long_scripts:
        print(f"    {ln:4d}  scripts/{name}")
    print(f"  non-compiled functions over 8 parameters: {len(wide)}")
    for k, p, n in wide:
        print(f"    {k:4d}  {p.relative_to(root)}:{n.lineno} {n.name}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--root", type=Path, default=Path("."))
    a = ap.parse_args(argv)
    pkg = sorted((a.root / "workflow" / "neoflyby").rglob("*.py"))
    scripts = sorted((a.root / "scripts").glob("*.py"))
    code = pkg + scripts
    fns = sorted(((n.end_lineno - n.lineno + 1, p, n, jit) for p, n, jit in functions(code)), key=lambda x: -x[0])
    print("longest functions (lines):")
    for ln, p, n, _ in fns[:5]:
        print(f"  {ln:4d}  {p.relative_to(a.root)}:{n.lineno} {n.name}")
    jits = sorted(((len(n.args.args), p, n) for _, p, n, jit in fns if jit), key=lambda x: -x[0])
    print(f"compiled functions: {len(jits)}; most arguments:")
    for k, p, n in jits[:5]:
        print(f"  {k:4d}  {p.relative_to(a.root)}:{n.lineno} {n.name}")
    reg = a.root / "workflow" / "neoflyby" / "artifacts.py"
    lits = list(key_literals(code + sorted((a.root / "tests").glob("*.py")), reg))
    print(f"key-column literals outside the registry (package, scripts, tests): {len(lits)}")
    for p, ln in lits[:40]:
        print(f"  {p.relative_to(a.root)}:{ln}")
    sch_file = next((f for f in (a.root / "workflow" / "neoflyby" / "data" / "config.schema.json",
                                 a.root / "workflow" / "schemas" / "config.schema.json") if f.is_file()), None)
    sch = json.loads(sch_file.read_text()) if sch_file else {}
    n_keys = n_desc = 0

    def walk(node):
        nonlocal n_keys, n_desc
        for sub in node.get("properties", {}).values():
            n_keys += 1
            n_desc += bool(sub.get("description"))
            walk(sub)

    walk(sch)
    print(f"schema keys with a description: {n_desc} of {n_keys}")
    print(f"tests/config/config.yaml: {len((a.root / 'tests' / 'config' / 'config.yaml').read_text().splitlines())} lines")
    issue35(a.root, fns)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
