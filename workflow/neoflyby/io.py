"""Parquet artifacts with provenance, written atomically.

Every artifact carries, in its Parquet key-value metadata under the key
``neoflyby``, a JSON document with: the artifact name, package version, a
sha256 of the config subset that produced it, the input identities (file
sha256 or service + query + retrieval time), the units of its columns, and
free-form counts (e.g. skipped records with reasons).

Writes go to a temporary file in the same directory and are renamed into
place, so an interrupted or failed run never leaves a half-written artifact.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from pathlib import Path
from typing import Any

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from . import __version__
from .artifacts import UnknownArtifact, get, units as registry_units
from .environment import environment

META_KEY = b"neoflyby"


def file_sha256(path: str | Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def config_hash(subset: Any) -> str:
    """sha256 of a JSON-serialisable config subset (keys sorted)."""
    return hashlib.sha256(json.dumps(subset, sort_keys=True, default=str).encode()).hexdigest()


def provenance(artifact: str, config_subset: Any, inputs: dict[str, Any], units: dict[str, str] | None = None,
               **extra: Any) -> dict:
    """The metadata document of an artifact; its column units come from the registry
    (:mod:`neoflyby.artifacts`), ``units`` adds to or overrides them; ``environment`` is the numerical stack's
    versions and the commit (:func:`neoflyby.environment.environment`)."""
    units = {**registry_units(artifact), **(units or {})}
    return {
        "artifact": artifact,
        "package_version": __version__,
        "environment": environment(),
        "config_sha256": config_hash(config_subset),
        "config": config_subset,
        "inputs": inputs,
        "units": units,
        **extra,
    }


def input_identity(value: Any) -> tuple[Any, dict]:
    """(identity, external sources) of one input of an artifact: an upstream artifact's file (a path) is named by
    its artifact name, file and config hash, and brings its own external sources; another file (a recorded
    answer) by its sha256, and is a source; a dict is an external
    source's identity (a file's sha256, or a service's query and retrieval time) and is its own source; a list
    of files (shards) gives a list of identities."""
    if isinstance(value, (list, tuple)):
        ids, src = [], {}
        for v in value:
            i, s_ = input_identity(v)
            ids.append(i)
            src.update(s_)
        return ids, src
    if isinstance(value, (str, os.PathLike)):
        if not str(value).endswith(".parquet"):     # a file outside the pipeline (a recorded answer): its hash
            ident = {"file": str(value), "sha256": file_sha256(value)}
            return ident, {Path(value).name: ident}
        m = read_meta(value)
        ident = {"artifact": m.get("artifact"), "file": str(value), "config_sha256": m.get("config_sha256")}
        return ident, dict(m.get("sources") or {})
    return value, {}


def write_artifact(path: str | Path, name: str, table: pd.DataFrame, config: Any,
                   inputs: dict[str, Any] | None = None, units: dict[str, str] | None = None, **extra: Any) -> dict:
    """Write ``table`` as the registered artifact ``name`` to ``path`` (atomically, after the registry's contract
    check), its provenance assembled one way for every rule (issue 35): the rule's own config subset and its
    sha256; ``inputs`` by role, each an upstream artifact's file (recorded as artifact name, file and config
    hash: :func:`input_identity`) or an external source's identity (dict); ``sources``, every external source
    the artifact derives from (its own external inputs and its upstream artifacts' sources: the catalogue file,
    DE421, a service's answers); the column units from the registry (``units`` adds to them); the
    environment; ``extra`` (counts, batch, facts...) as given. Returns the metadata written."""
    ins, sources = {}, {}
    for role, v in (inputs or {}).items():
        ins[role], src = input_identity(v)
        merge_sources(sources, src)
        if not isinstance(v, (list, tuple, str, os.PathLike)) and v is not None:
            merge_sources(sources, {role: v})
    meta = provenance(name, config, ins, units, sources=sources, **extra)
    write_parquet(table, path, meta)
    return meta


def merge_sources(into: dict, more: dict) -> dict:
    """Add the external sources ``more`` to ``into`` (in place): a name two inputs give with different
    identities (each batch's service answers, say) keeps every distinct one, as a list."""
    for k, v in more.items():
        if k not in into:
            into[k] = v
            continue
        have = into[k] if isinstance(into[k], list) else [into[k]]
        for x in (v if isinstance(v, list) else [v]):
            if x not in have:
                have.append(x)
        into[k] = have if len(have) > 1 else have[0]
    return into


def merged_shard_meta(metas: list[dict]) -> dict:
    """The metadata of an artifact gathered from its shards: the first shard's document without its batch
    number, the shards' counts summed, their ``failed`` / ``skipped`` lists concatenated and their external
    ``sources`` merged (:func:`merge_sources`: a live run's shards each hold their own service answers)."""
    meta = dict(metas[0])
    meta.pop("batch", None)
    sources: dict = {}
    for m in metas:
        merge_sources(sources, m.get("sources") or {})
    if sources or "sources" in meta:
        meta["sources"] = sources
    counts: dict = {}
    for m in metas:
        for k, v in m.get("counts", {}).items():
            counts[k] = counts.get(k, 0) + v
    meta["counts"] = counts
    for key in ("failed", "skipped"):
        items = [x for m in metas for x in m.get(key, [])]
        if items or key in meta:
            meta[key] = items
    return meta


def _atomic_target(path: Path):
    """A temporary file next to ``path`` (same filesystem, so the final rename is atomic), with the mode a
    plain ``open`` would give (mkstemp's 0600 would make artifacts unreadable to the rest of a group)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    umask = os.umask(0)
    os.umask(umask)
    os.fchmod(fd, 0o666 & ~umask)
    os.close(fd)
    return Path(tmp)


class ArtifactError(ValueError):
    """A table breaks its registry entry (missing required column, duplicated row key)."""


def check_contract(df: pd.DataFrame, artifact: str, path: str | Path) -> None:
    """Raise :class:`ArtifactError` when ``df`` (empty or not) lacks a column the registry requires of
    ``artifact`` or repeats a row key; unregistered artifact names pass (ad-hoc tables of diagnostics)."""
    try:
        a = get(artifact)
    except UnknownArtifact:
        return
    missing = [c for c in a.columns_required() if c not in df.columns]
    if missing:                 # an empty table too: it keeps its columns (the DAG's empty-population rule)
        raise ArtifactError(f"{path}: artifact {artifact!r} lacks required column(s) {missing} "
                            f"(neoflyby.artifacts entry {a.name!r})")
    if not len(df):
        return
    if a.keys:
        dup = df.duplicated(list(a.keys))
        if dup.any():
            first = df.loc[dup, list(a.keys)].iloc[0].to_dict()
            raise ArtifactError(f"{path}: artifact {artifact!r} has {int(dup.sum())} row(s) with a repeated key "
                                f"{list(a.keys)}, first {first}")


def write_parquet(df: pd.DataFrame, path: str | Path, meta: dict) -> None:
    """Write ``df`` to ``path`` atomically with provenance ``meta``, after checking it against its registry
    entry (:func:`check_contract`)."""
    path = Path(path)
    check_contract(df, meta.get("artifact", ""), path)
    table = pa.Table.from_pandas(df, preserve_index=False)
    md = dict(table.schema.metadata or {})
    md[META_KEY] = json.dumps(meta, sort_keys=True, default=str).encode()
    table = table.replace_schema_metadata(md)
    tmp = _atomic_target(path)
    try:
        pq.write_table(table, tmp, compression="zstd")
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def read_parquet(path: str | Path, columns: list[str] | None = None) -> pd.DataFrame:
    return pd.read_parquet(path, columns=columns)


def read_meta(path: str | Path) -> dict:
    md = pq.read_schema(path).metadata or {}
    raw = md.get(META_KEY)
    return json.loads(raw) if raw else {}


def write_text_atomic(path: str | Path, text: str) -> None:
    path = Path(path)
    tmp = _atomic_target(path)
    try:
        tmp.write_text(text)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
