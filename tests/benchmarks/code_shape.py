"""Figures of the code's shape (issue: code shape): run from the repository root.

    python tests/benchmarks/code_shape.py [--root .]

Prints: the longest functions (lines), the compiled (numba) entry points with
the most arguments, the list/tuple literals that spell out an artifact's key
columns (a literal holding both "designation" and "ca_tdb_jd", or both
"lpoint" and "departure_index") outside the artifact registry, schema keys
with a description, and the lines of the test configuration overlay.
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
    sch = json.loads((a.root / "workflow" / "neoflyby" / "data" / "config.schema.json").read_text())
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
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
