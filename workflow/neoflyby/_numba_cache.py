"""Keep numba's on-disk cache consistent with the package's compiled sources.

numba invalidates a cached function only when *its own* source file
changes; a driver in ``dynamics/dop853.py`` that inlines a right-hand side
from another file would otherwise keep running the old right-hand side
after that file is edited. At import, the sha256 of the *compiled* sources
is compared with the one recorded beside the cache; on a mismatch all of the
package's cache files (``*.nbi``, ``*.nbc``) are removed, so the next call
recompiles everything from the current sources.

The compiled sources are every package module that uses numba plus,
transitively, every package module those import (numba freezes imported
module-level values such as GM constants into the compiled code). Editing a
module outside that set - the report builders, the CLI, the diagnostics -
never recompiles a kernel.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

PKG = Path(__file__).resolve().parent
STAMP = PKG / "__pycache__" / "numba_sources.sha256"


def _package_imports(path: Path) -> set[Path]:
    """Package modules imported by the module at ``path`` (relative and ``neoflyby.`` imports)."""
    import ast

    try:
        tree = ast.parse(path.read_text())
    except (OSError, SyntaxError):
        return set()
    here = path.parent
    out = set()
    for node in ast.walk(tree):
        names = []
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = here
                for _ in range(node.level - 1):
                    base = base.parent
            elif node.module and node.module.split(".")[0] == PKG.name:
                base, node_mod = PKG, node.module.split(".", 1)[1] if "." in node.module else ""
                names = [node_mod] if node_mod else []
            else:
                continue
            mod = node.module if node.level else None
            if node.level:
                names = [mod] if mod else []
            names += [f"{mod}.{a.name}" if mod else a.name for a in node.names]
        elif isinstance(node, ast.Import):
            base = PKG
            names = [a.name.split(".", 1)[1] for a in node.names if a.name.startswith(PKG.name + ".")]
        else:
            continue
        for n in names:
            rel = Path(*n.split("."))
            for cand in (base / rel.with_suffix(".py"), base / rel / "__init__.py"):
                if cand.is_file() and PKG in cand.resolve().parents:
                    out.add(cand.resolve())
    return out


def import_closure(paths) -> list[Path]:
    """The modules at ``paths`` and, transitively, every package module they import (sorted, resolved)."""
    todo = [Path(p).resolve() for p in paths]
    seen: set[Path] = set()
    while todo:
        p = todo.pop()
        if p in seen:
            continue
        seen.add(p)
        todo.extend(_package_imports(p) - seen)
    return sorted(seen)


_USES_NUMBA = __import__("re").compile(r"^[ \t]*(import numba|from numba[ .])", __import__("re").M)


def compiled_sources() -> list[Path]:
    """Modules that import numba and, transitively, the package modules they import. A module that only
    names numba (the CLI's version list, a docstring) is not one: before, editing ``cli.py`` purged every
    cached kernel (found when a target run recompiled its close approaches after a CLI edit)."""
    return import_closure(p for p in PKG.rglob("*.py") if _USES_NUMBA.search(p.read_text(errors="replace"))
                          and p.resolve() != Path(__file__).resolve())


def _digest(paths) -> str:
    h = hashlib.sha256()
    for p in paths:
        h.update(str(p.relative_to(PKG)).encode())
        h.update(p.read_bytes())
    return h.hexdigest()


def sources_digest() -> str:
    """sha256 of the compiled sources (:func:`compiled_sources`)."""
    return _digest(compiled_sources())


def _write_stamp(text: str) -> None:
    try:
        STAMP.parent.mkdir(parents=True, exist_ok=True)
        tmp = STAMP.with_suffix(f".{__import__('os').getpid()}.tmp")
        tmp.write_text(text)
        tmp.replace(STAMP)
    except OSError:
        pass  # read-only install: numba cannot cache there either


def ensure_consistent() -> bool:
    """Purge stale cache files; returns True when a purge happened.

    The stamp holds two digests: of every package file (cheap, checked at each import) and of the compiled
    sources (an import-graph walk, computed only when the first one changed)."""
    every = _digest(sorted(p.resolve() for p in PKG.rglob("*.py")))
    try:
        old_every, old_compiled = (STAMP.read_text().split() + ["", ""])[:2]
    except OSError:
        old_every, old_compiled = "", ""
    if every == old_every:
        return False
    compiled = sources_digest()
    if compiled == old_compiled:
        _write_stamp(f"{every}\n{compiled}\n")
        return False
    for pattern in ("*.nbi", "*.nbc"):
        for f in PKG.rglob(pattern):
            try:
                f.unlink()
            except OSError:
                pass
    _write_stamp(f"{every}\n{compiled}\n")
    return True
