"""Named targets (issue 34, ``neoflyby target``): the catalogue of the run is the JPL SBDB orbit solutions of
the objects named in ``catalog.sbdb_objects`` instead of the MPC file, one row per object in the MPC
catalogue's columns, so that every later rule (close approaches, targets, ephemerides, covariances) reads it
as it reads the MPC catalogue.

Each answer comes from the service through astroquery (``ingest.source: live``; cached and checksum-verified,
:mod:`.raw_cache`) or from a recorded answer file (``catalog.sbdb_answer_files``, offline). A row holds the
osculating elements of the orbit solution at its epoch (SBDB's ``epoch``: TDB Julian date; heliocentric
ecliptic J2000 elements, degrees and au), H from the physical parameters (``phys_par``),
the fit's observation count, arc and normalised RMS (the modelled covariance's inputs when the answer has no
covariance) and, as provenance, the solution id. SBDB epochs are TDB; ``epoch_tt_jd`` is converted from it
(TT - TDB < 2 ms).

A hyperbolic or parabolic solution (e >= 1), an answer without H, or non-finite elements are refused with
the object's name: the chain's orbit propagation and size estimate need all three.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from .mpc import GAUSS_K_DEG_DAY      # the MPC parser's Kepler check uses the same constant
from .packed import PackedFormatError, pack_number, pack_provisional
from .raw_cache import LiveSourceError
from .sbdb import SbdbClient, _value, answer_names
from .. import timescales as ts


def designation_parts(obj: dict) -> dict:
    """{designation (the MPC catalogue's readable form: '(99942) Apophis', '(137108) 1999 AN10', '2024 YR4'),
    number, name, provisional, packed} of an answer's ``object`` block."""
    des = str(obj["des"]).strip()
    short = str(obj.get("shortname") or "").strip()
    alt = obj.get("des_alt") or {}
    pri = alt.get("pri") if isinstance(alt, dict) else None
    if des.isdigit():
        number = int(des)
        rest = short.split(" ", 1)[1].strip() if " " in short else ""
        rest = rest.strip("()")
        name = rest if rest and not rest[:4].isdigit() else None
        provisional = pri or (rest if rest and rest[:4].isdigit() else None)
        readable = f"({number}) {name or provisional or ''}".strip()
        packed = pack_number(number)
    else:
        number, name, provisional, readable = None, None, des, des
        try:
            packed = pack_provisional(des)
        except PackedFormatError:
            packed = des.replace(" ", "")[:7]
    return {"designation": readable, "number": number, "name": name, "provisional": provisional, "packed": packed}


def catalog_record(d: dict, requested: str) -> dict:
    """One catalogue row (the MPC catalogue artifact's columns) of a parsed SBDB answer ``d`` for the object
    ``requested``; :class:`LiveSourceError` naming the object when the answer cannot give one."""
    orb = d["orbit"]
    el = orb.get("elements") or {}
    try:
        vals = {k: _value(el[src], unit) for k, src, unit in (
            ("a_au", "a", "AU"), ("e", "e", None), ("i_deg", "i", "deg"), ("node_deg", "om", "deg"),
            ("peri_deg", "w", "deg"), ("M_deg", "ma", "deg"))}
        epoch = _value(orb["epoch"], "d")
    except (KeyError, TypeError, ValueError) as exc:
        raise LiveSourceError(f"sbdb: the orbit of {requested!r} lacks an element ({exc})") from None
    if not all(np.isfinite(v) for v in [*vals.values(), epoch]):
        raise LiveSourceError(f"sbdb: the orbit of {requested!r} has a non-finite element: {vals}")
    if not 0.0 <= vals["e"] < 1.0 or vals["a_au"] <= 0.0:
        raise LiveSourceError(f"sbdb: {requested!r} is on an unbound orbit (e = {vals['e']:.6f}, a = "
                              f"{vals['a_au']:.6f} au): the flyby chain needs an elliptic heliocentric orbit")
    phys = d.get("phys_par") or {}
    H = phys.get("H")
    if H is None:
        raise LiveSourceError(f"sbdb: no absolute magnitude H for {requested!r} (phys_par has none): the "
                              f"diameter estimate needs it")
    G = phys.get("G")
    parts = designation_parts(d["object"])
    n_obs = orb.get("n_obs_used")
    arc = orb.get("data_arc")
    last = str(orb.get("last_obs") or "")
    first = str(orb.get("first_obs") or "")
    rms = orb.get("rms")
    return {**parts, "H": float(_value(H, None)), "G": float(_value(G, None)) if G is not None else 0.15,
            "epoch_tt_jd": ts.tdb_jd_to_tt_jd(epoch),
            "epoch_tdb_jd": float(epoch), **vals, "n_deg_day": GAUSS_K_DEG_DAY * vals["a_au"] ** -1.5,
            "U": str(orb.get("condition_code") or "") or None, "reference": f"JPL {orb.get('orbit_id')}",
            "n_obs": int(n_obs) if n_obs not in (None, "") else None, "n_opp": None,
            "arc_days": float(arc) if arc not in (None, "") else np.nan, "arc_days_exact": arc not in (None, ""),
            "first_year": int(first[:4]) if first[:4].isdigit() else None,
            "last_year": int(last[:4]) if last[:4].isdigit() else None,
            "rms_arcsec": float(rms) if rms not in (None, "") else np.nan,
            "perturbers_coarse": "", "perturbers_precise": "", "computer": "JPL SBDB", "flags": 0, "orbit_type": 0,
            "last_obs": last.replace("-", "") or None}


def named_catalog(objects: list[str], answer_files: list[str], cache_dir, timeout_s: float = 60.0,
                  retries: int = 2, session=None) -> tuple[pd.DataFrame, dict]:
    """The catalogue of the named ``objects`` (see the module docstring) and its provenance {objects:
    [{requested, designation, solution_id, epoch_tdb_jd, file or service, sha256}]}. An answer file that names
    none of the objects, an object given twice or an unknown object is an error naming it."""
    client = SbdbClient(cache_dir, timeout_s, session, retries, answer_files=answer_files)
    for f in answer_files:
        d, _ = next(v for v in client.recorded.values() if v[1]["file"] == str(f))
        if not any(answer_names(d, o) for o in objects):
            raise LiveSourceError(f"sbdb answer file {f} is for {designation_parts(d['object'])['designation']}, "
                                  f"which is not among the named objects {list(objects)}")
    rows, idents, seen = [], [], {}
    for i, o in enumerate(objects):
        d, ident = client.answer(o)
        if not answer_names(d, o):
            raise LiveSourceError(f"sbdb answer for {o!r} names another object "
                                  f"({designation_parts(d['object'])['designation']})")
        rec = catalog_record(d, o)
        if rec["designation"] in seen:
            raise LiveSourceError(f"catalog.sbdb_objects names {rec['designation']} twice ({seen[rec['designation']]!r} "
                                  f"and {o!r})")
        seen[rec["designation"]] = o
        rec["line_no"] = i + 1
        rows.append(rec)
        idents.append({"requested": o, "designation": rec["designation"], "solution_id": rec["reference"],
                       "epoch_tdb_jd": rec["epoch_tdb_jd"], **{k: ident.get(k) for k in ("file", "url", "sha256")
                                                               if ident.get(k) is not None}})
    df = pd.DataFrame(rows)
    for c in ("number", "n_obs", "n_opp", "first_year", "last_year"):
        df[c] = df[c].astype("Int64")
    for c in ("designation", "packed", "name", "provisional", "U", "reference", "perturbers_coarse",
              "perturbers_precise", "computer", "last_obs"):
        df[c] = df[c].astype("string")
    return df, {"service": "sbdb", "objects": idents}


__all__ = ["catalog_record", "designation_parts", "named_catalog"]
