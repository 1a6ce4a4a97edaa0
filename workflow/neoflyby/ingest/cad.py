"""CNEOS close-approach data API (``cad.api``, plain HTTP: astroquery has no client for it): the target
list of live mode and the cross-check of the pipeline's own close approaches.

The API's ``jd`` and ``cd`` are TDB (API documentation: "time of close-approach (JD Ephemeris Time, TDB)");
``dist`` in au, ``v_rel`` km/s, ``h`` mag. Rows are matched to catalogue rows by the number of a numbered
object, else the provisional designation (:func:`match_key`).
"""

from __future__ import annotations

import json

import numpy as np
import pandas as pd

from ..constants import AU_KM
from .raw_cache import LiveSourceError, RawCache

URL = "https://ssd-api.jpl.nasa.gov/cad.api"
NEED = ["des", "jd", "dist", "v_rel", "h"]


def match_key(designation: str) -> str:
    """The services' key of an object: the number for numbered objects (``(99942) Apophis`` -> ``99942``),
    else the designation — CNEOS's ``des``, SBDB's search string, Horizons' small-body id."""
    d = str(designation).strip()
    if d.startswith("(") and ")" in d:
        return d[1: d.index(")")]
    return d


def parse(text: str) -> pd.DataFrame:
    """cad.api JSON -> match_key, ca_tdb_jd, ca_dist_au, ca_dist_km, v_rel_kms, H_cad (one row per approach).
    LiveSourceError when the answer is not the API's shape (fields/data, its count)."""
    try:
        js = json.loads(text)
        fields = js["fields"]
        data = js.get("data", [])
        count = int(js["count"])
    except (ValueError, KeyError, TypeError) as exc:
        raise LiveSourceError(f"cneos_cad: answer of unexpected shape ({type(exc).__name__}: {exc}); expected "
                              f"the cad.api JSON with 'count', 'fields' and 'data'") from None
    missing = [f for f in NEED if f not in fields]
    if missing:
        raise LiveSourceError(f"cneos_cad: answer lacks fields {missing} (has {fields})")
    if count != len(data):
        raise LiveSourceError(f"cneos_cad: answer says count {count} but holds {len(data)} rows")
    df = pd.DataFrame(data, columns=fields)
    try:
        out = pd.DataFrame({
            "match_key": df["des"].astype(str),
            "ca_tdb_jd": df["jd"].astype(float),
            "ca_dist_au": df["dist"].astype(float),
            "v_rel_kms": df["v_rel"].astype(float),
            "H_cad": pd.to_numeric(df["h"], errors="coerce"),
        })
    except (ValueError, TypeError) as exc:
        raise LiveSourceError(f"cneos_cad: a row has a non-numeric jd/dist/v_rel ({exc})") from None
    bad = ~np.isfinite(out[["ca_tdb_jd", "ca_dist_au", "v_rel_kms"]].to_numpy()).all(axis=1)
    if bad.any():
        raise LiveSourceError(f"cneos_cad: {int(bad.sum())} rows with non-finite jd/dist/v_rel, e.g. "
                              f"{df.loc[bad, 'des'].iloc[0]!r}")
    out["ca_dist_km"] = out["ca_dist_au"] * AU_KM
    return out


class CneosClient:
    SERVICE = "cneos_cad"

    def __init__(self, cache_dir, timeout_s=60.0, session=None, retries=2):
        self.cache = RawCache(cache_dir, self.SERVICE, timeout_s, session, retries)

    @staticmethod
    def params(start_utc: str, end_utc: str, dist_max_au: float) -> dict:
        return {"date-min": str(start_utc)[:10], "date-max": str(end_utc)[:10], "dist-max": str(dist_max_au),
                "body": "Earth", "fullname": "true", "neo": "true"}

    def close_approaches(self, start_utc, end_utc, dist_max_au, designations=None):
        text, ident = self.cache.get(URL, self.params(start_utc, end_utc, dist_max_au), validate=parse)
        df = parse(text)
        if designations is not None:
            keys = {match_key(d) for d in designations}
            df = df[df["match_key"].isin(keys)]
        return df.reset_index(drop=True), ident


def cross_check(own: pd.DataFrame, cad: pd.DataFrame, window_days: float = 1.0) -> tuple[pd.DataFrame, dict]:
    """The pipeline's close approaches (``designation``, ``ca_tdb_jd``, ``ca_dist_km``) against CNEOS rows of
    the same catalogue and window: each CNEOS approach is paired with the pipeline's approach of the same
    object nearest in time within ``window_days``. Returns (one row per CNEOS approach: match_key,
    cad and own time/distance, dt_min, ddist_km, found) and counts (cad rows, found, missed, own rows
    without a CNEOS partner, median and max |distance difference|)."""
    o = own.assign(match_key=own["designation"].map(match_key))
    rows = []
    used = set()
    by_key = {k: g for k, g in o.groupby("match_key")}
    for r in cad.itertuples(index=False):
        g = by_key.get(r.match_key)
        rec = {"match_key": r.match_key, "cad_tdb_jd": r.ca_tdb_jd, "cad_dist_km": r.ca_dist_km,
               "own_tdb_jd": np.nan, "own_dist_km": np.nan, "dt_min": np.nan, "ddist_km": np.nan, "found": False}
        if g is not None:
            dt = np.abs(g["ca_tdb_jd"].to_numpy() - r.ca_tdb_jd)
            k = int(np.argmin(dt))
            if dt[k] <= window_days:
                idx = g.index[k]
                used.add(idx)
                rec.update(own_tdb_jd=float(g["ca_tdb_jd"].iat[k]), own_dist_km=float(g["ca_dist_km"].iat[k]),
                           dt_min=float((g["ca_tdb_jd"].iat[k] - r.ca_tdb_jd) * 1440.0),
                           ddist_km=float(g["ca_dist_km"].iat[k] - r.ca_dist_km), found=True)
        rows.append(rec)
    t = pd.DataFrame(rows, columns=["match_key", "cad_tdb_jd", "cad_dist_km", "own_tdb_jd", "own_dist_km", "dt_min",
                                    "ddist_km", "found"])
    f = t[t["found"]]
    counts = {"cad_rows": int(len(t)), "found": int(len(f)), "missed": int((~t["found"]).sum()),
              "own_without_cad": int(len(o) - len(used)),
              "median_abs_ddist_km": float(np.median(np.abs(f["ddist_km"]))) if len(f) else None,
              "max_abs_ddist_km": float(np.max(np.abs(f["ddist_km"]))) if len(f) else None,
              "max_abs_dt_min": float(np.max(np.abs(f["dt_min"]))) if len(f) else None}
    return t, counts
