"""Live data sources with a raw-response cache (config ``ingest.source: live``).

Services: MPC ``NEA.txt``; CNEOS close-approach data API (``cad.api``); JPL
SBDB API (elements + covariance); JPL Horizons API (vectors). Every raw
response is stored under ``<cache_dir>/<service>/<sha256 of the query>``
with a ``.json`` sidecar (URL, parameters, retrieval time UTC); a cache hit
never touches the network, so reruns are offline.

Plain HTTP (``requests``) is used for all four, rather than astroquery:
astroquery's own cache lives outside the project and returns parsed
tables, while the contract here is the raw response, cached per service
under ``resources/``. (NEODyS OEF covariance files are not wired yet; see
the issue notes.)

A service that cannot be reached raises :class:`LiveSourceError` naming the
service and how to run from the snapshot instead.
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import json
from pathlib import Path

import numpy as np
import pandas as pd

from .. import elements
from .. import timescales as ts
from ..constants import AU_KM, DAY_S, GM_SUN
from ..io import write_text_atomic

SNAPSHOT_HINT = "set ingest.source: snapshot in config/config.yaml (or --config ingest.source=snapshot) to run from the offline catalogue"


class LiveSourceError(RuntimeError):
    pass


class RawCache:
    """Raw responses of one service, keyed by the sha256 of URL + sorted parameters."""

    def __init__(self, cache_dir: str | Path, service: str, timeout_s: float = 60.0, session=None):
        self.dir = Path(cache_dir) / service
        self.service = service
        self.timeout_s = timeout_s
        self.session = session

    def key(self, url: str, params: dict | None) -> str:
        q = json.dumps({"url": url, "params": params or {}}, sort_keys=True)
        return hashlib.sha256(q.encode()).hexdigest()

    def path(self, url: str, params: dict | None) -> Path:
        return self.dir / self.key(url, params)

    def get(self, url: str, params: dict | None = None) -> tuple[str, dict]:
        """Response text and its identity (service, url, params, retrieved_utc, sha256)."""
        p = self.path(url, params)
        side = p.with_suffix(".json")
        if p.is_file() and side.is_file():
            return p.read_text(), json.loads(side.read_text())
        import requests

        sess = self.session or requests
        try:
            r = sess.get(url, params=params, timeout=self.timeout_s)
            r.raise_for_status()
        except Exception as exc:  # any transport or HTTP failure
            raise LiveSourceError(f"live source '{self.service}' could not be reached ({url}): {exc}. "
                                  f"To run offline: {SNAPSHOT_HINT}") from None
        text = r.text
        ident = {"service": self.service, "url": url, "params": params or {},
                 "retrieved_utc": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
                 "sha256": hashlib.sha256(text.encode()).hexdigest()}
        self.dir.mkdir(parents=True, exist_ok=True)
        write_text_atomic(p, text)
        write_text_atomic(side, json.dumps(ident, indent=1))
        return text, ident


# ---------------------------------------------------------------- MPC
class MpcClient:
    URL = "https://minorplanetcenter.net/iau/MPCORB/NEA.txt"

    def __init__(self, cache_dir, timeout_s=60.0, session=None):
        self.cache = RawCache(cache_dir, "mpc", timeout_s, session)

    def nea_txt(self) -> tuple[Path, dict]:
        _, ident = self.cache.get(self.URL)
        return self.cache.path(self.URL, None), ident


# ---------------------------------------------------------------- CNEOS
class CneosClient:
    URL = "https://ssd-api.jpl.nasa.gov/cad.api"

    def __init__(self, cache_dir, timeout_s=60.0, session=None):
        self.cache = RawCache(cache_dir, "cneos_cad", timeout_s, session)

    def close_approaches(self, start_utc, end_utc, dist_max_au, designations=None):
        params = {"date-min": start_utc[:10], "date-max": end_utc[:10], "dist-max": str(dist_max_au),
                  "body": "Earth", "fullname": "true", "neo": "true"}
        text, ident = self.cache.get(self.URL, params)
        df = parse_cad(text)
        if designations is not None:
            keys = {_des_key(d) for d in designations}
            df = df[df["match_key"].isin(keys)]
        return df.reset_index(drop=True), ident


def _des_key(designation: str) -> str:
    """Matching key: the number for numbered objects, else the provisional designation."""
    d = str(designation).strip()
    if d.startswith("("):
        return d[1 : d.index(")")]
    return d


def parse_cad(text: str) -> pd.DataFrame:
    """CNEOS cad.api JSON -> close-approach rows (jd is TDB per the API documentation)."""
    try:
        js = json.loads(text)
        fields = js["fields"]
        data = js.get("data", [])
    except (ValueError, KeyError) as exc:
        raise LiveSourceError(f"cneos_cad: unexpected response format ({exc})") from None
    need = ["des", "jd", "dist", "v_rel", "h"]
    missing = [f for f in need if f not in fields]
    if missing:
        raise LiveSourceError(f"cneos_cad: response lacks fields {missing}")
    df = pd.DataFrame(data, columns=fields)
    out = pd.DataFrame({
        "match_key": df["des"].astype(str),
        "ca_tdb_jd": df["jd"].astype(float),
        "ca_dist_au": df["dist"].astype(float),
        "v_rel_kms": df["v_rel"].astype(float),
        "H_cad": pd.to_numeric(df["h"], errors="coerce"),
    })
    out["ca_dist_km"] = out["ca_dist_au"] * AU_KM
    return out


def attach_catalog_columns(ca: pd.DataFrame, catalog: pd.DataFrame, albedo_default: float) -> pd.DataFrame:
    """Join CAD rows to catalogue rows (designation, packed, H) in the artifact's column order."""
    from .stage import STATE_COLS, diameter_m

    cat = catalog.assign(match_key=catalog["designation"].map(_des_key))
    m = ca.merge(cat[["match_key", "designation", "packed", "H"]], on="match_key", how="inner")
    m["ca_utc"] = ts.tdb_jd_to_utc_iso(m["ca_tdb_jd"].to_numpy()) if len(m) else pd.Series(dtype=str)
    m["diameter_m"] = diameter_m(m["H"].to_numpy(), albedo_default)
    for c in STATE_COLS:
        m[c] = np.nan  # CAD gives no state vectors
    cols = ["designation", "packed", "ca_tdb_jd", "ca_utc", "ca_dist_au", "ca_dist_km", "v_rel_kms", "H",
            "diameter_m"] + STATE_COLS
    return m[cols]


# ---------------------------------------------------------------- Horizons
class HorizonsClient:
    URL = "https://ssd.jpl.nasa.gov/api/horizons.api"

    def __init__(self, cache_dir, timeout_s=60.0, session=None):
        self.cache = RawCache(cache_dir, "horizons", timeout_s, session)

    def vectors(self, designation: str, start_tdb_jd: float, stop_tdb_jd: float, step: str):
        params = {"format": "json", "COMMAND": f"'DES={_des_key(designation)};'", "EPHEM_TYPE": "VECTORS",
                  "CENTER": "'500@10'", "REF_PLANE": "ECLIPTIC", "REF_SYSTEM": "ICRF", "VEC_TABLE": "2",
                  "OUT_UNITS": "KM-S", "CSV_FORMAT": "YES", "TIME_TYPE": "TDB",
                  "START_TIME": f"'JD{start_tdb_jd:.6f}'", "STOP_TIME": f"'JD{stop_tdb_jd:.6f}'", "STEP_SIZE": f"'{step}'"}
        text, ident = self.cache.get(self.URL, params)
        return parse_horizons_vectors(text), ident

    def encounter_vectors(self, targets: pd.DataFrame, half_window_days: float, step_hours: float):
        parts, idents = [], []
        for _, row in targets.iterrows():
            df, ident = self.vectors(row["designation"], row["ca_tdb_jd"] - half_window_days,
                                     row["ca_tdb_jd"] + half_window_days, f"{int(round(step_hours * 60))} m")
            df.insert(0, "ca_tdb_jd", row["ca_tdb_jd"])
            df.insert(0, "designation", row["designation"])
            parts.append(df)
            idents.append(ident)
        cols = ["designation", "ca_tdb_jd", "tdb_jd", "x_km", "y_km", "z_km", "vx_kms", "vy_kms", "vz_kms"]
        out = pd.concat(parts, ignore_index=True) if parts else pd.DataFrame(columns=cols)
        return out, {"service": "horizons", "queries": len(idents),
                     "retrieved_utc": sorted(i["retrieved_utc"] for i in idents)[-1] if idents else None}


def parse_horizons_vectors(text: str) -> pd.DataFrame:
    """Horizons API JSON (CSV vector table between $$SOE and $$EOE) -> tdb_jd, x..vz (km, km/s)."""
    try:
        result = json.loads(text)["result"]
    except (ValueError, KeyError) as exc:
        raise LiveSourceError(f"horizons: unexpected response format ({exc})") from None
    if "$$SOE" not in result:
        first = result.strip().splitlines()[:3]
        raise LiveSourceError(f"horizons: no ephemeris in response: {' '.join(first)}")
    block = result.split("$$SOE", 1)[1].split("$$EOE", 1)[0]
    rows = []
    for line in block.strip().splitlines():
        f = [x.strip() for x in line.split(",")]
        if len(f) < 8:
            raise LiveSourceError(f"horizons: malformed vector line {line!r}")
        rows.append([float(f[0])] + [float(x) for x in f[2:8]])
    return pd.DataFrame(rows, columns=["tdb_jd", "x_km", "y_km", "z_km", "vx_kms", "vy_kms", "vz_kms"])


# ---------------------------------------------------------------- SBDB
class SbdbClient:
    URL = "https://ssd-api.jpl.nasa.gov/sbdb.api"

    def __init__(self, cache_dir, timeout_s=60.0, session=None):
        self.cache = RawCache(cache_dir, "sbdb", timeout_s, session)

    def orbit(self, designation: str):
        params = {"sstr": _des_key(designation), "cov": "mat", "full-prec": "true"}
        text, ident = self.cache.get(self.URL, params)
        return parse_sbdb_covariance(text), ident

    def covariances(self, targets: pd.DataFrame, catalog: pd.DataFrame, ctx):
        """SBDB covariance of each target mapped to its close-approach epoch with the n-body STM."""
        from ..dynamics.nbody import propagate_state
        from .covariance import sigma3_position_km
        from .stage import COV_COLS

        rows, idents = [], []
        for _, row in targets.iterrows():
            sol, ident = self.orbit(row["designation"])
            idents.append(ident)
            et_ep = float(ts.jd_to_et(sol["epoch_tdb_jd"]))
            x0, P0 = sol["state"], sol["cov_cart"]
            _, Phi = propagate_state(ctx, et_ep, x0, float(ts.jd_to_et(row["ca_tdb_jd"])), stm=True)
            P = Phi @ P0 @ Phi.T
            rec = {"designation": row["designation"], "ca_tdb_jd": row["ca_tdb_jd"], "epoch_tdb_jd": row["ca_tdb_jd"]}
            rec.update(dict(zip(COV_COLS, (0.5 * (P + P.T)).ravel())))
            rec["sigma3_pos_km"] = sigma3_position_km(P)
            rec["source"] = "sbdb"
            rows.append(rec)
        return pd.DataFrame(rows), {"service": "sbdb", "queries": len(idents)}


def parse_sbdb_covariance(text: str) -> dict:
    """SBDB API JSON with ``cov=mat`` -> epoch, Cartesian state and Cartesian covariance.

    SBDB gives the covariance of (e, q, tp, node, peri, i) (au, TDB JD, deg)
    at its own epoch, heliocentric ecliptic J2000. It is mapped to Cartesian
    km, km/s with the Jacobian of the elements -> state map by central
    differences.
    """
    try:
        js = json.loads(text)
        cov = js["orbit"]["covariance"]
        labels = [str(x) for x in cov["labels"]]
        C = np.array(cov["data"], dtype=float)
        epoch = float(cov["epoch"])
        el = {e["name"]: float(e["value"]) for e in cov.get("elements", js["orbit"]["elements"])}
    except (ValueError, KeyError, TypeError) as exc:
        raise LiveSourceError(f"sbdb: response has no usable covariance ({exc})") from None
    order = ["e", "q", "tp", "om", "w", "i"]
    if [lab for lab in labels] != order or C.shape != (6, 6):
        raise LiveSourceError(f"sbdb: covariance labels {labels} not {order}")
    p = np.array([el[k] for k in order])

    def to_state(v):
        e, q, tp, om, w, inc = v
        a = q / (1 - e)
        n = np.sqrt(GM_SUN / (a * AU_KM) ** 3)
        M = np.degrees(n * (epoch - tp) * DAY_S)
        return elements.kepler_to_cartesian(a * AU_KM, e, inc, om, w, M, GM_SUN)[0]

    steps = np.array([1e-8, 1e-9, 1e-6, 1e-7, 1e-7, 1e-7])
    J = np.empty((6, 6))
    for k in range(6):
        dp = np.zeros(6)
        dp[k] = steps[k]
        J[:, k] = (to_state(p + dp) - to_state(p - dp)) / (2 * steps[k])
    return {"epoch_tdb_jd": epoch, "state": to_state(p), "cov_cart": J @ C @ J.T, "elements": dict(zip(order, p))}
