"""Raw responses of the live services, cached per service and verified (config ``ingest.source: live``).

Every response is stored under ``<cache_dir>/<service>/<sha256 of URL + sorted parameters>`` with a
``.json`` sidecar (service, URL, parameters, retrieval time UTC, sha256 of the text). A hit never touches
the network and is checked against its stored sha256 first: a cache file changed or truncated since it was
written is an error naming the file, never a silently different input. A response is validated by the
caller's parser before it is written, so a wrong-shaped answer is never cached.

Failure modes, each one :class:`LiveSourceError` naming the service and the switch back to snapshot mode:
unreachable (connection error or timeout after ``retries`` further attempts with a doubling pause), an
HTTP error status (4xx at once; 5xx and 429 after the retries), a response of the wrong shape (the
parser's message), an object the service does not know (the service's message).
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import json
import time
from pathlib import Path
from typing import Callable

from ..io import write_text_atomic

SNAPSHOT_HINT = ("set ingest.source: snapshot in config/config.yaml (or --config 'ingest={source: snapshot}') "
                 "to run from the offline catalogue")


class TextResponse:
    """A cached answer in the shape a client library's parser reads (``text``, ``content``, ``url``,
    ``status_code``, ``raise_for_status``): astroquery's parsers are handed the verified cache text this way."""

    def __init__(self, text: str, url: str = ""):
        self.text, self.url, self.status_code = text, url, 200
        self.content = text.encode()

    def raise_for_status(self):
        return None


class LiveSourceError(RuntimeError):
    """A live service could not give a usable answer; the message names the service and the way back."""


def astroquery_module(name: str):
    """``astroquery.<name>`` (the JPL clients of live mode and of named targets), or LiveSourceError saying
    which extra installs it: astroquery and its tree are the ``live`` extra, off the default install."""
    import importlib

    try:
        return importlib.import_module(f"astroquery.{name}")
    except ImportError:
        raise LiveSourceError("astroquery is not installed: live mode and neoflyby target read JPL SBDB/Horizons "
                              "through it; install the live extra: pip install -e '.[live]' -c constraints.txt "
                              "(or pip install 'neoflyby[live]')") from None


def _sha(text: str) -> str:
    return hashlib.sha256(text.encode()).hexdigest()


class RawCache:
    """Raw responses of one service. ``transport()`` (given per call) returns an object with ``status_code``
    and ``text`` (a ``requests.Response``, or astroquery's, which is one); the default is ``session.get``
    (``requests`` when no session is given)."""

    def __init__(self, cache_dir: str | Path, service: str, timeout_s: float = 60.0, session=None,
                 retries: int = 2, backoff_s: float = 1.0):
        self.dir = Path(cache_dir) / service
        self.service = service
        self.timeout_s = float(timeout_s)
        self.session = session
        self.retries = int(retries)
        self.backoff_s = float(backoff_s)

    def key(self, url: str, params: dict | None) -> str:
        q = json.dumps({"url": url, "params": params or {}}, sort_keys=True, default=str)
        return _sha(q)

    def path(self, url: str, params: dict | None) -> Path:
        return self.dir / self.key(url, params)

    def error(self, what: str) -> LiveSourceError:
        return LiveSourceError(f"live source '{self.service}': {what}. To run offline: {SNAPSHOT_HINT}")

    def _hit(self, p: Path):
        side = p.with_suffix(".json")
        if not (p.is_file() and side.is_file()):
            return None
        text = p.read_text()
        try:
            ident = json.loads(side.read_text())
        except ValueError as exc:
            raise self.error(f"cache sidecar {side} is not JSON ({exc}); delete {p} and {side} to fetch again")
        if ident.get("sha256") != _sha(text):
            raise self.error(f"cached response {p} does not match the sha256 stored in {side} (changed or "
                             f"truncated since it was fetched); delete both files to fetch again")
        return text, ident

    def get(self, url: str, params: dict | None = None, transport: Callable | None = None,
            validate: Callable[[str], object] | None = None) -> tuple[str, dict]:
        """Response text and its identity (service, url, params, retrieved_utc, sha256, cached)."""
        p = self.path(url, params)
        hit = self._hit(p)
        if hit is not None:
            text, ident = hit
            if validate is not None:
                validate(text)
            return text, {**ident, "cached": True}
        if transport is None:
            import requests

            sess = self.session or requests

            def transport():
                return sess.get(url, params=params, timeout=self.timeout_s)
        text = self._fetch(url, transport)
        if validate is not None:
            validate(text)                       # raises before anything is cached
        ident = {"service": self.service, "url": url, "params": params or {},
                 "retrieved_utc": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
                 "sha256": _sha(text)}
        self.dir.mkdir(parents=True, exist_ok=True)
        write_text_atomic(p, text)
        write_text_atomic(p.with_suffix(".json"), json.dumps(ident, indent=1, default=str))
        return text, {**ident, "cached": False}

    def _fetch(self, url: str, transport: Callable) -> str:
        last = ""
        for attempt in range(self.retries + 1):
            if attempt:
                time.sleep(self.backoff_s * 2 ** (attempt - 1))
            try:
                r = transport()
            except Exception as exc:  # connection refused, DNS, timeout, TLS: every transport failure
                last = f"could not be reached ({url}): {type(exc).__name__}: {exc}"
                continue
            code = int(getattr(r, "status_code", 200) or 200)
            if code == 429 or code >= 500:
                last = f"answered HTTP {code} for {url} after {attempt + 1} attempt(s)"
                continue
            if code >= 400:
                raise self.error(f"answered HTTP {code} for {url}: {str(getattr(r, 'text', ''))[:200]!r}")
            return r.text
        raise self.error(last)
