"""Compare the artifacts of two runs: ``neoflyby diff RUN_A RUN_B``.

A side is a results directory (every ``*.parquet`` under it, by relative
path) or a summary JSON written by :func:`summarize` (``neoflyby diff
--write-summary``), which is what a repository can commit as the expected
outcome of a small run. For each artifact present on either side:

* schema: columns added / removed, dtype changes;
* rows: matched by the artifact's key columns in the registry
  (:mod:`neoflyby.artifacts`; by position where it names none); a table
  the registry does not know is matched by the first registered key set
  (:data:`KEYS`) that identifies its rows uniquely on both sides, else by
  position; rows only in A or only in B are listed;
* values: numeric columns within tolerance |a - b| <= abs + rel * |b|
  (NaN equals NaN), other columns exactly; list columns element-wise
  (numeric) or exactly; a summary side of a large table carries per-column
  statistics (count, NaN count, min, max, mean) instead of rows, and those
  are compared with the same tolerances;
* provenance: differences of the metadata (package version, config
  sha256, input sha256s) are reported; they fail the comparison only with
  ``strict_provenance``;
* environment: the numerical stack's versions and the commit each side was
  computed in (:mod:`neoflyby.environment`, the most common over a side's
  artifacts) are compared first and printed before the artifacts; they
  never fail the comparison by themselves (the values do).

Tolerances (YAML or JSON file): ``default: {abs, rel}``, ``columns: {name:
{abs, rel, unit}}`` for every artifact, and ``artifacts: {relpath:
{columns: {...}, ignore: [...]}}`` per artifact; ``ignore_columns``
globally (e.g. timings). Exit codes of the CLI: 0 within tolerance, 1 not,
2 on error (unreadable side, bad tolerance file).
"""

from __future__ import annotations

import fnmatch
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from .artifacts import REGISTRY, by_relpath
from .environment import difference
from .io import read_meta

def _fallback_keys() -> list[list[str]]:
    """Row keys of unregistered tables: every registered key set, longest first."""
    ks = {tuple(a.keys) for a in REGISTRY if a.keys and a.is_table}
    return [list(k) for k in sorted(ks, key=lambda k: (-len(k), k))]


KEYS = _fallback_keys()
# wall-clock timings, by the naming convention of every artifact: a column holding seconds of computing time
# (not a physical duration) is named ``<step>_wall_s``; they differ between any two runs and never count
WALL_CLOCK_PATTERN = "*_wall_s"
DEFAULT_IGNORE = [WALL_CLOCK_PATTERN]
MAX_SUMMARY_ROWS = 300
MAX_ONLY_LABELS = 1000  # labels made of rows only on one side (the report prints 5)


class DiffError(Exception):
    """A side or the tolerance file cannot be read."""


@dataclass
class Tolerances:
    default_abs: float = 0.0
    default_rel: float = 1e-9
    columns: dict = field(default_factory=dict)
    artifacts: dict = field(default_factory=dict)
    ignore: list = field(default_factory=lambda: list(DEFAULT_IGNORE))

    @classmethod
    def load(cls, path: str | Path | None) -> "Tolerances":
        if path is None:
            return cls()
        p = Path(path)
        try:
            text = p.read_text()
        except OSError as exc:
            raise DiffError(f"tolerance file {p}: {exc}") from exc
        try:
            import yaml

            d = yaml.safe_load(text) or {}
        except Exception as exc:  # yaml.YAMLError and friends
            raise DiffError(f"tolerance file {p}: not YAML/JSON ({exc})") from exc
        if not isinstance(d, dict):
            raise DiffError(f"tolerance file {p}: expected a mapping at the top level")
        unknown = set(d) - {"default", "columns", "artifacts", "ignore_columns"}
        if unknown:
            raise DiffError(f"tolerance file {p}: unknown key(s) {sorted(unknown)}; expected default, columns, "
                            f"artifacts, ignore_columns")
        dflt = d.get("default", {}) or {}
        for key in ("columns", "artifacts"):
            if not isinstance(d.get(key) or {}, dict):
                raise DiffError(f"tolerance file {p}: '{key}' must be a mapping")
        for a, ad in (d.get("artifacts") or {}).items():
            if not isinstance(ad or {}, dict) or not set(ad or {}) <= {"columns", "ignore"}:
                raise DiffError(f"tolerance file {p}: artifact '{a}' needs a mapping with columns/ignore")
        specs = [("default", dflt)] + list((d.get("columns") or {}).items()) + [
            (f"{a}:{c}", s) for a, ad in (d.get("artifacts") or {}).items()
            for c, s in (((ad or {}).get("columns") or {}).items())]
        for name, spec in specs:
            if not isinstance(spec, dict) or not set(spec) <= {"abs", "rel", "unit"}:
                raise DiffError(f"tolerance file {p}: column '{name}' needs a mapping with abs/rel/unit")
            for k in ("abs", "rel"):
                v = spec.get(k, 0.0)
                if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
                    raise DiffError(f"tolerance file {p}: '{name}.{k}' = {v!r}: expected a finite number >= 0")
        ign = d.get("ignore_columns") or []
        if not isinstance(ign, list) or not all(isinstance(x, str) for x in ign):
            raise DiffError(f"tolerance file {p}: 'ignore_columns' must be a list of column names or patterns")
        return cls(float(dflt.get("abs", 0.0)), float(dflt.get("rel", 1e-9)), d.get("columns") or {},
                   d.get("artifacts") or {}, list(DEFAULT_IGNORE) + list(ign))

    def for_column(self, artifact: str, col: str):
        spec = dict(self.columns.get(col, {}))
        spec.update(((self.artifacts.get(artifact) or {}).get("columns") or {}).get(col, {}))
        return float(spec.get("abs", self.default_abs)), float(spec.get("rel", self.default_rel)), spec.get("unit", "")

    def ignored(self, artifact: str, col: str) -> bool:
        pats = self.ignore + list((self.artifacts.get(artifact) or {}).get("ignore", []))
        return any(fnmatch.fnmatch(col, p) for p in pats)


# --- sides ----------------------------------------------------------------------------------------------------------

def _is_list_col(s: pd.Series) -> bool:
    return s.dtype == object and any(isinstance(v, (list, tuple, np.ndarray)) for v in s.head(20))


def _stats(s: pd.Series) -> dict:
    if pd.api.types.is_bool_dtype(s):
        s = s.astype(float)
    if pd.api.types.is_numeric_dtype(s):
        v = s.to_numpy(dtype=float)
        fin = v[np.isfinite(v)]
        return {"count": int(v.size), "nan": int(np.isnan(v).sum()),
                "min": float(fin.min()) if fin.size else None, "max": float(fin.max()) if fin.size else None,
                "mean": float(fin.mean()) if fin.size else None}
    return {"count": int(s.size), "distinct": int(s.astype(str).nunique())}


def load_dir(root: Path) -> dict:
    """{relpath: {"schema", "frame", "provenance"}} for every Parquet file under a results directory."""
    if not root.is_dir():
        raise DiffError(f"{root}: not a results directory or summary JSON")
    out = {}
    for p in sorted(root.rglob("*.parquet")):
        rel = p.relative_to(root).as_posix()
        if "/shards/" in f"/{rel}" or p.name.startswith("."):
            continue
        try:
            df = pd.read_parquet(p)
            meta = read_meta(p)
        except Exception as exc:  # pyarrow raises several types
            raise DiffError(f"{p}: unreadable Parquet ({exc})") from exc
        if not meta.get("artifact"):
            raise DiffError(f"{p}: not a neoflyby artifact (no provenance metadata); diff compares pipeline runs")
        out[rel] = {"schema": {c: str(t) for c, t in df.dtypes.items()}, "frame": df,
                    "provenance": _prov(meta), "environment": meta.get("environment")}
    if not out:
        raise DiffError(f"{root}: no Parquet artifacts under it (not a results directory of a run)")
    return out


def _identity_key(v):
    """What identifies an input across runs: a file's sha256, an upstream artifact's config hash (its path is
    the run's own), a list of those, or the identity as recorded."""
    if isinstance(v, list):
        return [_identity_key(x) for x in v]
    if isinstance(v, dict):
        return v.get("sha256") or v.get("config_sha256") or v
    return v


def _prov(meta: dict) -> dict:
    inputs = {k: _identity_key(v) for k, v in (meta.get("inputs") or {}).items()}
    out = {"package_version": meta.get("package_version"), "config_sha256": meta.get("config_sha256"),
           "inputs": inputs}
    if meta.get("sources"):     # the external inputs (catalogue, DE421, service answers) the artifact derives from
        out["sources"] = {k: _identity_key(v) for k, v in meta["sources"].items()}
    return out


def summarize(root: Path) -> dict:
    """A JSON-able summary of a results directory: schema, provenance, and rows (small tables, scalar
    columns) or per-column statistics (large tables)."""
    art = load_dir(root)
    out = {}
    for rel, a in art.items():
        df = a["frame"]
        scalar = [c for c in df.columns if not _is_list_col(df[c])]
        entry = {"schema": a["schema"], "provenance": a["provenance"], "environment": a.get("environment"),
                 "n_rows": int(len(df))}
        if len(df) <= MAX_SUMMARY_ROWS:
            rows = df[scalar].astype(object).where(df[scalar].notna(), None)
            entry["rows"] = [{k: _jsonable(v) for k, v in r.items()} for r in rows.to_dict("records")]
        else:
            entry["stats"] = {c: _stats(df[c]) for c in scalar}
        out[rel] = entry
    return {"neoflyby_summary": 1, "artifacts": out}


def _jsonable(v):
    if isinstance(v, (np.integer,)):
        return int(v)
    if isinstance(v, (np.floating,)):
        return None if not np.isfinite(v) else float(v)
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if isinstance(v, (np.bool_,)):
        return bool(v)
    if isinstance(v, pd.Timestamp):
        return v.isoformat()
    return v


def load_side(path: str | Path) -> dict:
    p = Path(path)
    if p.is_file():
        try:
            d = json.loads(p.read_text())
        except (OSError, ValueError) as exc:
            raise DiffError(f"{p}: not a summary JSON ({exc})") from exc
        if not isinstance(d, dict) or not isinstance(d.get("artifacts"), dict) or d.get("neoflyby_summary") != 1:
            raise DiffError(f"{p}: not a neoflyby summary JSON (expected neoflyby_summary: 1 and an 'artifacts' "
                            f"mapping; write one with --write-summary)")
        out = {}
        for rel, e in d["artifacts"].items():
            if not (isinstance(e, dict) and isinstance(e.get("schema"), dict)
                    and (isinstance(e.get("rows"), list) or isinstance(e.get("stats"), dict))):
                raise DiffError(f"{p}: artifact '{rel}' needs a 'schema' mapping and 'rows' (a list) or 'stats' "
                                f"(a mapping)")
            fr = pd.DataFrame(e["rows"]) if "rows" in e else None
            if fr is not None and len(fr) == 0:
                fr = pd.DataFrame(columns=list(e["schema"]))
            out[rel] = {"schema": e["schema"], "frame": fr, "stats": e.get("stats"), "n_rows": e.get("n_rows"),
                        "provenance": e.get("provenance", {}), "environment": e.get("environment")}
        return out
    return load_dir(p)


# --- comparison -----------------------------------------------------------------------------------------------------

def _close(a, b, atol, rtol):
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    both_nan = np.isnan(a) & np.isnan(b)
    ok = np.abs(a - b) <= atol + rtol * np.abs(b)
    return ok | both_nan


def _key_of(fa: pd.DataFrame, fb: pd.DataFrame, rel: str = ""):
    """Row key of an artifact: its registry keys (``None`` = rows in stored order when the registry gives
    none); for a table the registry does not know, the first registered key set both sides hold uniquely."""
    a = by_relpath(rel) if rel else None
    if a is not None:
        k = list(a.keys)
        ok = k and set(k) <= set(fa.columns) and set(k) <= set(fb.columns)
        return k if ok else None
    for k in KEYS:
        if set(k) <= set(fa.columns) and set(k) <= set(fb.columns) and not fa.duplicated(k).any() \
                and not fb.duplicated(k).any():
            return k
    return None


def _frame_stats(a: dict):
    if a.get("stats") is not None:
        return a["stats"], a.get("n_rows")
    df = a["frame"]
    return {c: _stats(df[c]) for c in df.columns if not _is_list_col(df[c])}, len(df)


def compare_artifact(rel: str, A: dict, B: dict, tol: Tolerances, max_examples: int = 5) -> dict:
    res = {"artifact": rel, "schema": {}, "rows": {}, "values": [], "provenance": {}, "ok": True}
    sa, sb = A["schema"], B["schema"]
    added = sorted(set(sb) - set(sa))
    removed = sorted(set(sa) - set(sb))
    retyped = {c: [sa[c], sb[c]] for c in sorted(set(sa) & set(sb))
               if sa[c] != sb[c] and not {sa[c], sb[c]} <= {"int64", "float64", "Int64"}
               and not tol.ignored(rel, c)}
    if added or removed or retyped:
        res["schema"] = {"added": added, "removed": removed, "retyped": retyped}
        res["ok"] = False
    pa_, pb = A.get("provenance") or {}, B.get("provenance") or {}
    pdiff = {k: [pa_.get(k), pb.get(k)] for k in sorted(set(pa_) | set(pb)) if pa_.get(k) != pb.get(k)}
    res["provenance"] = pdiff
    common = [c for c in sa if c in sb and not tol.ignored(rel, c)]
    fa, fb = A.get("frame"), B.get("frame")
    if fa is None or fb is None:
        # at least one side has statistics only
        st_a, na = _frame_stats(A)
        st_b, nb = _frame_stats(B)
        if na != nb:
            res["rows"] = {"count": [na, nb]}
            res["ok"] = False
        for c in common:
            if c not in st_a or c not in st_b:
                continue
            atol, rtol, unit = tol.for_column(rel, c)
            for stat in ("count", "nan", "min", "max", "mean", "distinct"):
                va, vb = st_a[c].get(stat), st_b[c].get(stat)
                if va is None and vb is None:
                    continue
                if va is None or vb is None or not bool(_close(va, vb, atol if stat in ("min", "max", "mean") else 0,
                                                               rtol if stat in ("min", "max", "mean") else 0)):
                    res["values"].append({"column": c, "stat": stat, "a": va, "b": vb, "unit": unit})
                    res["ok"] = False
        return res
    key = _key_of(fa, fb, rel)
    if key is None:
        fa = fa.reset_index(drop=True).assign(_row=lambda d: np.arange(len(d)))
        fb = fb.reset_index(drop=True).assign(_row=lambda d: np.arange(len(d)))
        key = ["_row"]
    m = _match_rows(fa, fb, key)
    only_a, only_b = m["only_a"], m["only_b"]
    res["rows"] = {"key": key, "only_in_a": only_a[:max_examples], "only_in_b": only_b[:max_examples],
                   "n_only_in_a": m["n_only_a"], "n_only_in_b": m["n_only_b"], "n_a": int(len(fa)),
                   "n_b": int(len(fb)), "duplicate_keys": m["dup"]}
    if m["n_only_a"] or m["n_only_b"] or m["dup"]:
        res["ok"] = False
    ia, ib = m["ia"], m["ib"]
    if not len(ia):
        return res
    xa = fa.iloc[ia].reset_index(drop=True)
    xb = fb.iloc[ib].reset_index(drop=True)
    both = _KeyLabels(xa, key)
    for c in common:
        if c in key or c not in xa.columns or c not in xb.columns:  # a summary keeps scalar columns only
            continue
        atol, rtol, unit = tol.for_column(rel, c)
        a, b = xa[c], xb[c]
        if _is_list_col(a) or _is_list_col(b):
            bad = list(np.nonzero(~_lists_close_many(a, b, atol, rtol))[0])
        elif _numeric_like(a) and _numeric_like(b):
            ok = _close(_as_float(a), _as_float(b), atol, rtol)
            bad = list(np.nonzero(~ok)[0])
        else:
            na_a, na_b = a.isna().to_numpy(), b.isna().to_numpy()
            same = (na_a & na_b) | (~na_a & ~na_b & (a.astype(str).to_numpy() == b.astype(str).to_numpy()))
            bad = list(np.nonzero(~same)[0])
        if bad:
            res["ok"] = False
            entry = {"column": c, "n_differ": len(bad), "unit": unit, "abs": atol, "rel": rtol, "examples": []}
            if _numeric_like(a) and _numeric_like(b) and not (_is_list_col(a) or _is_list_col(b)):
                d = np.abs(_as_float(a) - _as_float(b))
                entry["max_abs_diff"] = float(np.nanmax(d[bad])) if np.isfinite(d[bad]).any() else None
            for i in bad[:max_examples]:
                entry["examples"].append({"key": both[int(i)], "a": _jsonable(_scalar(a.iloc[i])),
                                          "b": _jsonable(_scalar(b.iloc[i]))})
            res["values"].append(entry)
    return res


def _numeric_like(s: pd.Series) -> bool:
    """Numeric or boolean dtype, or an object column (a JSON summary's) whose non-missing values are all numbers."""
    if pd.api.types.is_numeric_dtype(s) or pd.api.types.is_bool_dtype(s):
        return True
    if s.dtype != object:
        return False
    v = s.dropna()
    return len(v) > 0 and all(isinstance(x, (int, float, bool, np.integer, np.floating, np.bool_)) for x in v)


def _as_float(s: pd.Series) -> np.ndarray:
    if s.dtype != object and (pd.api.types.is_float_dtype(s) or pd.api.types.is_integer_dtype(s)
                              or pd.api.types.is_bool_dtype(s)) and not pd.api.types.is_extension_array_dtype(s):
        return s.to_numpy(dtype=float)
    return pd.to_numeric(s.astype(object).where(s.notna(), np.nan), errors="coerce").astype(float).to_numpy()


def _scalar(v):
    if isinstance(v, (list, tuple, np.ndarray)):
        return f"list[{len(v)}]"
    return v


def _key_columns(fa: pd.DataFrame, fb: pd.DataFrame, key: list[str]):
    """The key columns of both sides in one comparable form: a float key column (a Julian date, a mass) on
    either side is rounded to 6 decimals on both, so a JSON round trip keeps it equal (matching to 1e-6; NaN
    matches NaN); integer keys stay integers; anything else is compared as its string."""
    ca, cb = {}, {}
    for k in key:
        a, b = fa[k], fb[k]
        if _numeric_like(a) and _numeric_like(b) and (pd.api.types.is_float_dtype(a)
                                                      or pd.api.types.is_float_dtype(b)):
            ca[k], cb[k] = np.round(_as_float(a), 6), np.round(_as_float(b), 6)
        elif pd.api.types.is_integer_dtype(a) and pd.api.types.is_integer_dtype(b):
            ca[k], cb[k] = a.to_numpy(np.int64), b.to_numpy(np.int64)
        else:
            ca[k], cb[k] = a.astype(str).to_numpy(), b.astype(str).to_numpy()
    return pd.DataFrame(ca), pd.DataFrame(cb)


def _label(row: dict, key: list[str], frame_types: dict) -> str:
    parts = []
    for k in key:
        v = row[k]
        parts.append(f"{v:.6f}" if frame_types[k] and isinstance(v, (float, np.floating)) else str(v))
    return "|".join(parts)


class _KeyLabels:
    """``labels[i]``: the printable key of row i of a frame (``a|b|c``, float keys with 6 decimals), made only
    for the rows a report names."""

    def __init__(self, df: pd.DataFrame, key: list[str]):
        self.df, self.key = df, key
        self.types = {k: pd.api.types.is_float_dtype(df[k]) for k in key}

    def __getitem__(self, i: int) -> str:
        return _label({k: self.df[k].iloc[i] for k in self.key}, self.key, self.types)

    def many(self, idx) -> list[str]:
        return [self[int(i)] for i in idx]


def _match_rows(fa: pd.DataFrame, fb: pd.DataFrame, key: list[str]) -> dict:
    """Rows of A and B paired by their key, vectorised (hash join, no per-row Python).

    Returns ``ia``, ``ib`` (positions of the paired rows, in A's order; the first row of a duplicated key),
    the counts and up to :data:`MAX_ONLY_LABELS` sorted labels of the rows only in A / only in B, and the
    number of duplicated keys on both sides. When both sides hold the same keys in the same order (two runs
    of the same code) the pairing is the identity and no join is made."""
    ka, kb = _key_columns(fa, fb, key)
    da, db = ka.duplicated(), kb.duplicated()
    dup = int(da.sum() + db.sum())
    if len(ka) == len(kb) and not dup and all(np.array_equal(ka[k].to_numpy(), kb[k].to_numpy()) for k in key):
        ident = np.arange(len(ka))
        return {"ia": ident, "ib": ident, "only_a": [], "only_b": [], "n_only_a": 0, "n_only_b": 0, "dup": 0}
    ka = ka.assign(_ia=np.arange(len(ka)))[~da.to_numpy()]
    kb = kb.assign(_ib=np.arange(len(kb)))[~db.to_numpy()]
    j = ka.merge(kb, on=key, how="outer", sort=False)
    paired = j[j["_ia"].notna() & j["_ib"].notna()].sort_values("_ia")
    oa = j.loc[j["_ib"].isna(), "_ia"].to_numpy(np.int64)
    ob = j.loc[j["_ia"].isna(), "_ib"].to_numpy(np.int64)
    la, lb = _KeyLabels(fa, key), _KeyLabels(fb, key)
    only_a = sorted(la.many(oa[:MAX_ONLY_LABELS]))
    only_b = sorted(lb.many(ob[:MAX_ONLY_LABELS]))
    return {"ia": paired["_ia"].to_numpy(np.int64), "ib": paired["_ib"].to_numpy(np.int64),
            "only_a": only_a, "only_b": only_b, "n_only_a": int(oa.size), "n_only_b": int(ob.size), "dup": dup}


def _lists_close_many(a: pd.Series, b: pd.Series, atol, rtol) -> np.ndarray:
    """Element-wise :func:`_lists_close` of two aligned list columns; numeric lists of equal lengths are
    compared in one flattened array."""
    n = len(a)
    av, bv = a.to_numpy(dtype=object), b.to_numpy(dtype=object)
    none_a = np.fromiter((v is None or (isinstance(v, float) and math.isnan(v)) for v in av), bool, n)
    none_b = np.fromiter((v is None or (isinstance(v, float) and math.isnan(v)) for v in bv), bool, n)
    ok = none_a & none_b
    live = ~none_a & ~none_b
    la = np.fromiter((len(v) if live[i] else -1 for i, v in enumerate(av)), np.int64, n)
    lb = np.fromiter((len(v) if live[i] else -1 for i, v in enumerate(bv)), np.int64, n)
    cand = live & (la == lb)
    idx = np.nonzero(cand)[0]
    if idx.size:
        try:
            fa_ = np.concatenate([np.asarray(av[i], dtype=float).ravel() for i in idx])
            fb_ = np.concatenate([np.asarray(bv[i], dtype=float).ravel() for i in idx])
            if fa_.size != fb_.size:
                raise ValueError("ragged")
            good = _close(fa_, fb_, atol, rtol)
            bounds = np.cumsum(la[idx])
            bad_el = np.nonzero(~good)[0]
            row_bad = np.zeros(idx.size, bool)
            row_bad[np.searchsorted(bounds, bad_el, side="right")] = True
            ok[idx] = ~row_bad
        except (TypeError, ValueError):
            ok[idx] = [_lists_close(av[i], bv[i], atol, rtol) for i in idx]
    return ok


def _lists_close(a, b, atol, rtol):
    if a is None or b is None:
        return a is None and b is None
    a, b = list(a), list(b)
    if len(a) != len(b):
        return False
    try:
        return bool(np.all(_close(np.array(a, float), np.array(b, float), atol, rtol)))
    except (TypeError, ValueError):
        return a == b


def side_environment(side: dict) -> tuple[dict | None, int]:
    """(the environment most of a side's artifacts were computed in, how many distinct ones it has): a run
    partly rerun after an upgrade has more than one."""
    from collections import Counter

    envs = [a.get("environment") for a in side.values() if a.get("environment")]
    if not envs:
        return None, 0
    keyed = Counter(json.dumps(e, sort_keys=True) for e in envs)
    return json.loads(keyed.most_common(1)[0][0]), len(keyed)


def compare(side_a: dict, side_b: dict, tol: Tolerances, strict_provenance: bool = False) -> dict:
    names = sorted(set(side_a) | set(side_b))
    (env_a, n_a), (env_b, n_b) = side_environment(side_a), side_environment(side_b)
    report = {"environment": {k: list(v) for k, v in difference(env_a, env_b).items()},
              "environments_per_side": [n_a, n_b],
              "artifacts": [], "only_in_a": [n for n in names if n not in side_b],
              "only_in_b": [n for n in names if n not in side_a]}
    ok = not report["only_in_a"] and not report["only_in_b"]
    for n in names:
        if n in side_a and n in side_b:
            r = compare_artifact(n, side_a[n], side_b[n], tol)
            if strict_provenance and r["provenance"]:
                r["ok"] = False
            ok &= r["ok"]
            report["artifacts"].append(r)
    report["ok"] = bool(ok)
    return report


def render(report: dict) -> str:
    """Human-readable summary of :func:`compare`'s report: the environment difference first (it explains
    differences below it), then the artifacts."""
    lines = []
    env = report.get("environment") or {}
    if env:
        lines.append("environment (A -> B): " + "; ".join(f"{k} {a} -> {b}" for k, (a, b) in env.items()))
    else:
        lines.append("environment: the same numerical stack and commit on both sides" if
                     all(report.get("environments_per_side", [0, 0])) else
                     "environment: not recorded on one side (artifacts written before it was recorded)")
    for side, n in zip("AB", report.get("environments_per_side", [])):
        if n > 1:
            lines.append(f"environment: side {side}'s artifacts come from {n} different environments "
                         f"(a partial rerun); the most common is compared")
    for n in report["only_in_a"]:
        lines.append(f"- {n}: only in A")
    for n in report["only_in_b"]:
        lines.append(f"+ {n}: only in B")
    for r in report["artifacts"]:
        flag = "ok  " if r["ok"] else "DIFF"
        rows = r.get("rows") or {}
        head = f"{flag} {r['artifact']}"
        if "n_a" in rows:
            head += f" ({rows['n_a']} vs {rows['n_b']} rows, key {'+'.join(rows['key'])})"
        lines.append(head)
        sc = r.get("schema") or {}
        for c in sc.get("added", []):
            lines.append(f"     schema: column '{c}' added in B")
        for c in sc.get("removed", []):
            lines.append(f"     schema: column '{c}' removed in B")
        for c, (ta, tb) in (sc.get("retyped") or {}).items():
            lines.append(f"     schema: column '{c}' {ta} -> {tb}")
        if rows.get("n_only_in_a"):
            lines.append(f"     rows: {rows['n_only_in_a']} only in A, e.g. {rows['only_in_a'][:3]}")
        if rows.get("n_only_in_b"):
            lines.append(f"     rows: {rows['n_only_in_b']} only in B, e.g. {rows['only_in_b'][:3]}")
        if rows.get("duplicate_keys"):
            lines.append(f"     rows: {rows['duplicate_keys']} duplicate keys")
        if "count" in rows:
            lines.append(f"     rows: {rows['count'][0]} vs {rows['count'][1]}")
        for v in r.get("values", []):
            if "stat" in v:
                lines.append(f"     {v['column']}.{v['stat']}: {v['a']} vs {v['b']} {v['unit']}".rstrip())
            else:
                ex = v["examples"][0] if v["examples"] else {}
                extra = f", max |diff| {v['max_abs_diff']:.3g} {v['unit']}" if v.get("max_abs_diff") is not None else ""
                lines.append(f"     {v['column']}: {v['n_differ']} row(s) beyond abs {v['abs']:g} / rel {v['rel']:g}"
                             f"{extra}; e.g. {ex.get('key')}: {ex.get('a')} vs {ex.get('b')}")
        for k, (a, b) in (r.get("provenance") or {}).items():
            lines.append(f"     provenance {k}: {a} -> {b}")
    n_bad = sum(not r["ok"] for r in report["artifacts"]) + len(report["only_in_a"]) + len(report["only_in_b"])
    lines.append(f"{'WITHIN TOLERANCE' if report['ok'] else 'DIFFERENT'}: {len(report['artifacts'])} artifacts "
                 f"compared, {n_bad} differ")
    return "\n".join(lines)
