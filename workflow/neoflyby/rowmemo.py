"""Row-by-row reuse of a stage's results across runs (issue 32 point 3).

A design or refinement stage computes one result per input row (a CR3BP
candidate, an impulsive design, a navigation case). :class:`RowMemo` keeps
each result on disk under a key that is the sha256 of

- the stage's name and the *code* that computes it: the bytes of the
  stage's module and, transitively, of every package module it imports
  (:func:`code_digest`), plus the versions of the numerical libraries
  (:data:`LIBRARIES`) and the sha256 of the DE421 kernel, so that a code,
  library or ephemeris change never serves a stale row;
- the stage's own configuration subset (canonical JSON);
- the row's inputs, passed by the caller as *parts*: a pandas row (its
  design columns, without the filter's verdict ``feasible``/``reason`` and
  without wall-clock timers: :func:`row_part`), a numpy array (an asteroid's
  ephemeris block, a departure state), or any JSON-able value.

A changed filter (``impulsive.dv_max_ms``) or an unrelated key then
recomputes only the rows whose inputs changed. An entry is one file
``<dir>/<stage>/<key[:2]>/<key>.json``: a first line with the sha256 of the
rest, then the result as JSON (floats by their shortest round-trip repr, so
a served row is bit-identical to the computed one; NaN and infinities as
JSON's ``NaN``/``Infinity`` tokens; numpy arrays as lists). An entry whose
checksum, JSON or key does not match (truncated, tampered, written by
another key) is logged by name, recomputed and rewritten - never used.
Writes are atomic (temporary file + rename), so an interrupted run leaves
no half-written entry and a parallel job writing the same key is harmless.

The memo is content-addressed and needs no invalidation beyond its key;
``rm -r resources/rowmemo`` (the configured ``memo.dir``) empties it.
"""

from __future__ import annotations

import hashlib
import json
import logging
import math
import os
from importlib import metadata
from pathlib import Path

import numpy as np
import pandas as pd

from ._numba_cache import PKG, import_closure

log = logging.getLogger("neoflyby")

FORMAT = 2   # 2: integral floats keyed as ints (_key_form)
# distributions whose version enters every key: a different numerical stack may compute other rows
LIBRARIES = ("numpy", "scipy", "numba", "llvmlite", "pymoo", "casadi", "pandas", "pyarrow", "astropy", "lamberthub")
# columns of an input row that never enter a key: the downstream filter's verdict and wall-clock timers
VOLATILE = ("feasible", "reason")


def _versions() -> dict:
    out = {}
    for name in LIBRARIES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return out


def module_closure(module_file: str | Path) -> list[Path]:
    """``module_file`` and, transitively, every package module it imports (sorted paths)."""
    return import_closure([module_file])


def code_digest(*module_files: str | Path) -> str:
    """sha256 over the bytes (and package-relative names) of the modules' import closures."""
    h = hashlib.sha256()
    files = import_closure(module_files)
    for p in files:
        h.update(str(p.relative_to(PKG)).encode())
        h.update(b"\0")
        h.update(p.read_bytes())
    return h.hexdigest()


def _plain(v):
    """``v`` as plain JSON-able Python (numpy scalars and arrays, pandas NA, tuples)."""
    if isinstance(v, dict):
        return {str(k): _plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    if isinstance(v, np.ndarray):
        return [_plain(x) for x in v.tolist()]
    if isinstance(v, (np.bool_, bool)):
        return bool(v)
    if isinstance(v, (np.integer,)):
        return int(v)
    if isinstance(v, (np.floating, float)):
        return float(v)
    if v is None or v is pd.NA or v is pd.NaT:
        return None
    if isinstance(v, (int, str)):
        return v
    raise TypeError(f"row memo: cannot store a value of type {type(v).__name__} ({v!r:.60})")


def _key_form(v):
    """``v`` (plain) with every integral float written as the int of the same value, so that a key does not
    depend on how a number was spelt: ``dv_max_ms: 90`` in one YAML and ``90.0`` in another (or a pandas
    column read as float) compute the same rows. Only keys use this form; a stored value keeps its types."""
    if isinstance(v, dict):
        return {k: _key_form(x) for k, x in v.items()}
    if isinstance(v, list):
        return [_key_form(x) for x in v]
    if isinstance(v, float) and v.is_integer() and abs(v) < 2.0 ** 53 and math.copysign(1.0, v) > 0:
        return int(v)   # -0.0 stays a float: a sign of zero can select a branch (atan2)
    return v


def _canonical(v) -> bytes:
    return json.dumps(_key_form(_plain(v)), sort_keys=True, separators=(",", ":"), allow_nan=True).encode()


def row_part(row: pd.Series, exclude=()) -> dict:
    """The design content of an input row as a key part: every column but :data:`VOLATILE`, ``exclude`` and
    wall-clock timers (``*_wall_s``, ``*_wall_s_all``)."""
    skip = set(VOLATILE) | set(exclude)
    return {k: row[k] for k in row.index if k not in skip and "_wall_s" not in k}


def _part_bytes(part) -> bytes:
    if isinstance(part, pd.Series):
        return _canonical(row_part(part))
    if isinstance(part, pd.DataFrame):
        h = hashlib.sha256()
        h.update(_canonical(list(part.columns)))
        h.update(pd.util.hash_pandas_object(part, index=False).to_numpy().tobytes())
        return h.digest()
    if isinstance(part, np.ndarray):
        a = np.ascontiguousarray(part)
        return str(a.dtype).encode() + str(a.shape).encode() + a.tobytes()
    return _canonical(part)


class RowMemo:
    """Per-row results of one stage, reused across runs (module docstring).

    ``directory``: the memo's root (``memo.dir``, relative to the working directory) or None to switch the
    memo off (every row computed, nothing written); ``stage``: a name of the stage and its variant (e.g.
    ``low_thrust_cr3bp``); ``settings``: the stage's configuration subset (every key that changes its
    rows); ``code``: the module files whose import closures compute the rows."""

    def __init__(self, directory: str | Path | None, stage: str, settings, code=()):
        self.stage = stage
        self.root = None if directory in (None, "") else Path(directory) / stage
        h = hashlib.sha256()
        h.update(f"neoflyby-rowmemo-{FORMAT}\0{stage}\0".encode())
        h.update(code_digest(*code).encode() if code else b"")
        h.update(_canonical(_versions()))
        if code:   # the planetary ephemeris every stage's dynamics reads (NEOFLYBY_DE421 can swap it)
            from .ephem.de421 import kernel_sha256

            h.update(kernel_sha256().encode())
        h.update(_canonical(settings))
        self.salt = h.digest()
        self.served = self.computed = self.rejected = 0

    def key(self, *parts) -> str:
        h = hashlib.sha256(self.salt)
        for p in parts:
            b = _part_bytes(p)
            h.update(len(b).to_bytes(8, "little"))
            h.update(b)
        return h.hexdigest()

    def _path(self, key: str) -> Path:
        return self.root / key[:2] / f"{key}.json"

    def _load(self, key: str):
        """(True, stored value) of ``key``, (False, None) when there is none; ValueError when the entry is bad."""
        path = self._path(key)
        try:
            raw = path.read_bytes()
        except FileNotFoundError:
            return False, None
        head, sep, body = raw.partition(b"\n")
        if not sep or len(head) != 64:
            raise ValueError(f"{path}: no checksum line (truncated or not a memo entry)")
        if hashlib.sha256(body).hexdigest().encode() != head:
            raise ValueError(f"{path}: checksum mismatch (truncated or altered)")
        try:
            doc = json.loads(body)
        except ValueError as e:
            raise ValueError(f"{path}: not JSON ({e})") from None
        if not isinstance(doc, dict) or doc.get("key") != key or doc.get("format") != FORMAT or "value" not in doc:
            raise ValueError(f"{path}: entry of another key or format")
        return True, doc["value"]

    def _store(self, key: str, value) -> None:
        path = self._path(key)
        body = json.dumps({"format": FORMAT, "key": key, "stage": self.stage, "value": _plain(value)},
                          separators=(",", ":"), allow_nan=True).encode()
        data = hashlib.sha256(body).hexdigest().encode() + b"\n" + body
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_bytes(data)
        os.replace(tmp, path)

    def get(self, parts: tuple, compute):
        """The result for the inputs ``parts``: the stored one when its entry is sound, else ``compute()``
        (stored for the next run). Results are JSON-able values (a row dict, a list of row dicts); a served
        one has plain Python types and lists where the computed one had numpy scalars and arrays."""
        if self.root is None:
            self.computed += 1
            return compute()
        key = self.key(*parts)
        try:
            found, value = self._load(key)
        except ValueError as e:
            self.rejected += 1
            log.warning("row memo %s: entry %s rejected and recomputed: %s", self.stage, key, e)
            found = False
        if found:
            self.served += 1
            return value
        value = compute()
        self.computed += 1
        self._store(key, value)
        return value

    def counts(self) -> dict:
        """Provenance counts: rows served from the memo, computed, and bad entries recomputed."""
        return {"memo_served": self.served, "memo_computed": self.computed, "memo_rejected": self.rejected}

    def summary(self) -> str:
        where = "off" if self.root is None else str(self.root)
        return (f"row memo {self.stage} ({where}): {self.served} rows served, {self.computed} computed, "
                f"{self.rejected} bad entries recomputed")

