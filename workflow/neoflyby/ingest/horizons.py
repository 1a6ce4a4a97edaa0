"""JPL Horizons vectors through ``astroquery.jplhorizons``: heliocentric ECLIPJ2000 states near an encounter.

The query is astroquery's ``Horizons(...).vectors_async`` (geometric states, ``refplane='ecliptic'``,
centre ``500@10`` the Sun's centre, ICRF-based ecliptic of J2000 = ECLIPJ2000, TDB epochs, au and au/day),
the answer read by the class's own parser; the raw text sits in the verified cache in between
(:mod:`.raw_cache`). Grid as in snapshot mode: ``half_window_days`` either side of each encounter every
``step_hours`` (Horizons' step is whole minutes). Output km, km/s; times TDB Julian dates.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..constants import AU_KM, DAY_S
from .raw_cache import LiveSourceError, RawCache, TextResponse, astroquery_module
from .cad import match_key

URL = "https://ssd.jpl.nasa.gov/api/horizons.api"
COLS = ["tdb_jd", "x_km", "y_km", "z_km", "vx_kms", "vy_kms", "vz_kms"]


def _query(designation: str, start_tdb_jd: float, stop_tdb_jd: float, step_min: int):
    Horizons = astroquery_module("jplhorizons").Horizons

    return Horizons(id=match_key(designation), id_type="smallbody", location="500@10",
                    epochs={"start": f"JD{start_tdb_jd:.6f}", "stop": f"JD{stop_tdb_jd:.6f}", "step": f"{step_min}m"})


def parse(text: str, designation: str, query=None) -> pd.DataFrame:
    """A Horizons vectors answer -> tdb_jd, x..vz (km, km/s); LiveSourceError on an answer without an
    ephemeris (an unknown or ambiguous object, a time outside its span) naming the service's message."""
    q = query if query is not None else _query(designation, 2451545.0, 2451546.0, 60)
    q.query_type, q.return_raw = "vectors", False
    if "$$SOE" not in text:
        first = " ".join(ln.strip() for ln in text.strip().splitlines()[:4])
        raise LiveSourceError(f"horizons has no ephemeris of {designation!r}: {first[:300]}")
    try:
        tab = q._parse_result(TextResponse(text, URL))
    except Exception as exc:  # astroquery raises ValueError/IndexError/KeyError on malformed tables
        raise LiveSourceError(f"horizons: answer for {designation!r} not readable ({type(exc).__name__}: {exc})") \
            from None
    try:
        out = pd.DataFrame({
            "tdb_jd": np.asarray(tab["datetime_jd"], dtype=float),
            **{f"{c}_km": np.asarray(tab[c].to("AU").value, dtype=float) * AU_KM for c in "xyz"},
            **{f"v{c}_kms": np.asarray(tab[f"v{c}"].to("AU/d").value, dtype=float) * AU_KM / DAY_S for c in "xyz"},
        })
    except KeyError as exc:
        raise LiveSourceError(f"horizons: answer for {designation!r} lacks column {exc}") from None
    if not np.all(np.isfinite(out.to_numpy())):
        raise LiveSourceError(f"horizons: non-finite values in the vectors of {designation!r}")
    return out[COLS]


class HorizonsClient:
    SERVICE = "horizons"

    def __init__(self, cache_dir, timeout_s=60.0, session=None, retries=2):
        self.cache = RawCache(cache_dir, self.SERVICE, timeout_s, session, retries)
        self.timeout_s = timeout_s

    def vectors(self, designation: str, start_tdb_jd: float, stop_tdb_jd: float, step_min: int):
        q = _query(designation, start_tdb_jd, stop_tdb_jd, step_min)
        q.TIMEOUT = self.timeout_s
        payload = dict(q.vectors_async(get_query_payload=True, refplane="ecliptic"))
        text, ident = self.cache.get(URL, payload,
                                     transport=lambda: q.vectors_async(refplane="ecliptic", cache=False),
                                     validate=lambda t: parse(t, designation, q))
        return parse(text, designation, q), ident

    def encounter_vectors(self, targets: pd.DataFrame, half_window_days: float, step_hours: float):
        """States of every target on the snapshot mode's grid (:func:`.ephemerides.encounter_grid`): the
        coarse grid of ``step_hours`` over +-``half_window_days`` and the fine grid near the encounter (step
        0.1 tau, over +-30 tau, tau = distance / relative speed; Horizons' steps rounded to whole minutes),
        one query each; rows sorted by time, duplicates of the two grids dropped."""
        parts, idents = [], []
        for _, row in targets.iterrows():
            ca = float(row["ca_tdb_jd"])
            pieces = []
            for lo, hi, step_min in vector_pieces(half_window_days, step_hours, float(row["ca_dist_km"]),
                                                   float(row["v_rel_kms"])):
                df, ident = self.vectors(row["designation"], ca + lo, ca + hi, step_min)
                pieces.append(df)
                idents.append(ident)
            df = pd.concat(pieces, ignore_index=True).drop_duplicates("tdb_jd").sort_values("tdb_jd")
            df.insert(0, "ca_tdb_jd", ca)
            df.insert(0, "designation", row["designation"])
            parts.append(df.reset_index(drop=True))
        cols = ["designation", "ca_tdb_jd"] + COLS
        out = pd.concat(parts, ignore_index=True) if parts else pd.DataFrame(columns=cols)
        return out, {"service": self.SERVICE, "queries": len(idents),
                     "retrieved_utc": sorted(i["retrieved_utc"] for i in idents)[-1] if idents else None}


def vector_pieces(half_window_days: float, step_hours: float, dist_km: float, v_rel_kms: float):
    """[(start, stop offset from the encounter in days, step in whole minutes)] of the encounter grid."""
    step_min = max(1, int(round(step_hours * 60)))
    n = int(np.floor(half_window_days * 1440.0 / step_min))
    out = [(-n * step_min / 1440.0, n * step_min / 1440.0, step_min)]
    tau = dist_km / max(v_rel_kms, 1e-3)
    fine_min = max(1, int(round(float(np.clip(0.1 * tau, 60.0, step_min * 60.0)) / 60.0)))
    if fine_min < step_min:
        fine_half = float(np.clip(30.0 * tau, 0.0, half_window_days * 86400.0))
        m = int(np.floor(fine_half / (fine_min * 60.0)))
        if m > 0:
            out.append((-m * fine_min / 1440.0, m * fine_min / 1440.0, fine_min))
    return out
