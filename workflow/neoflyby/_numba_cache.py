"""Keep numba's on-disk cache consistent with the package's compiled sources.

numba invalidates a cached function only when *its own* source file
changes; a driver in ``dynamics/dop853.py`` that inlines a right-hand side
from another file would otherwise keep running the old right-hand side
after that file is edited. At import, the sha256 of every package source
file is compared with the one recorded beside the cache; on a mismatch all
of the package's cache files (``*.nbi``, ``*.nbc``) are removed, so the next
call recompiles everything from the current sources.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

PKG = Path(__file__).resolve().parent
STAMP = PKG / "__pycache__" / "numba_sources.sha256"


def sources_digest() -> str:
    h = hashlib.sha256()
    for p in sorted(PKG.rglob("*.py")):
        h.update(str(p.relative_to(PKG)).encode())
        h.update(p.read_bytes())
    return h.hexdigest()


def ensure_consistent() -> bool:
    """Purge stale cache files; returns True when a purge happened."""
    digest = sources_digest()
    try:
        if STAMP.read_text().strip() == digest:
            return False
    except OSError:
        pass
    for pattern in ("*.nbi", "*.nbc"):
        for f in PKG.rglob(pattern):
            try:
                f.unlink()
            except OSError:
                pass
    try:
        STAMP.parent.mkdir(parents=True, exist_ok=True)
        tmp = STAMP.with_suffix(f".{__import__('os').getpid()}.tmp")
        tmp.write_text(digest)
        tmp.replace(STAMP)
    except OSError:
        pass  # read-only install: numba cannot cache there either
    return True
