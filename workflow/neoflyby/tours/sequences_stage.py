"""Stage driver of the ``sequences`` rule: nodal phasing + Lambert tree search per IO and date.

Inputs are plain tables (the IO census, the MOID pairs and the tour
catalogue); the output is one row per distinct sequence kept. See
:mod:`.phasing` and :mod:`.search` for the models.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from .. import timescales as ts
from ..dynamics import nbody
from . import phasing, search


def selected_orbits(io: pd.DataFrame, n_top_pairs: int, argp_per_pair: int) -> pd.DataFrame:
    """The ``argp_per_pair`` most populated IOs of each of the ``n_top_pairs`` top (rp, ra) pairs."""
    top = io[io["pair_rank"] <= n_top_pairs]
    return (top.sort_values(["pair_rank", "n_moid_lt_001", "argp_deg"], ascending=[True, False, True])
            .groupby("pair_rank", sort=True).head(argp_per_pair).reset_index(drop=True))


def validate_legs(legs_r1, legs_v1, legs_r2, legs_t1_jd, legs_t2_jd, ctx) -> np.ndarray:
    """End-point error (km) of each Lambert leg propagated with the compiled Sun-only integrator."""
    err = np.empty(len(legs_r1))
    for k in range(len(legs_r1)):
        y0 = np.concatenate([legs_r1[k], legs_v1[k]])
        y1 = nbody.propagate_state(ctx, ts.jd_to_et(legs_t1_jd[k]), y0, ts.jd_to_et(legs_t2_jd[k]), rtol=1e-12)
        err[k] = float(np.linalg.norm(y1[:3] - legs_r2[k]))
    return err


@dataclass(frozen=True)
class Members:
    """Which asteroids a sequence takes and how many are kept (03 sections 3.2-3.3): nodes within
    ``phasing_max_au`` (au) of the IO's radius range, diameters above ``diameter_min_m`` (m), at least
    ``n_large_min`` members above ``large_min_m`` (m), the best ``keep_per_n`` per start date and length."""

    phasing_max_au: float
    diameter_min_m: float
    large_min_m: float
    n_large_min: int
    keep_per_n: int

    @classmethod
    def of(cls, q: dict) -> "Members":
        """From the ``tours.sequences`` settings."""
        return cls(q["phasing_max_au"], q["diameter_min_m"], q["large_min_m"], q["n_large_min"], q["keep_per_n"])


def run(io_row, cat: pd.DataFrame, pair_desig: list[str], start_dates_jd: np.ndarray, m0_deg: np.ndarray,
        st: search.Settings, members: Members, progress=None):
    """Sequences of one initial orbit ``io_row`` over the start dates ``start_dates_jd`` (TDB JD) and IO
    phases ``m0_deg`` (mean anomaly at the start, deg), among the asteroids ``pair_desig`` of ``cat`` that
    ``members`` admits (:class:`Members`).

    Returns ``(sequences, stats, events)``: one row per distinct member sequence (its cheapest IO phase), the
    best per start date and length (dV km/s, flyby speeds km/s, epochs TDB JD; ``_legs`` keeps the legs for
    :func:`leg_geometry`); counts (asteroids, node events, search roots, Lambert solves); the node events.
    ``progress`` is called once per start date."""
    phasing_max_au, diameter_min_m, large_min_m = members.phasing_max_au, members.diameter_min_m, members.large_min_m
    n_large_min, keep_per_n = members.n_large_min, members.keep_per_n
    sub = cat[cat["designation"].isin(set(pair_desig))]
    sub = sub[sub["diameter_m"] > diameter_min_m].reset_index(drop=True)
    el = sub[["a_au", "e", "i_deg", "node_deg", "peri_deg", "M_deg"]].to_numpy()
    rq = (io_row.rp_au - phasing_max_au, io_row.ra_au + phasing_max_au)
    ev = phasing.node_passages(el, sub["epoch_tdb_jd"].to_numpy(), float(start_dates_jd.min()),
                               float(start_dates_jd.max()) + st.tour_max_days, *rq)
    cache = search.EdgeCache(ev, st)
    large = sub["diameter_m"].to_numpy() > large_min_m
    rows = []
    n_roots = 0
    for t0 in start_dates_jd:
        ph = phasing.phased(ev, io_row.a_au, io_row.e, io_row.argp_deg, m0_deg, t0, phasing_max_au)
        best: dict = {}
        for k, M0 in enumerate(m0_deg):
            cand = np.flatnonzero(ph[k])
            if cand.size == 0:
                continue
            n_roots += 1

            def io_state(t, M0=M0, t0=t0):
                return phasing.io_states(io_row.a_au, io_row.e, io_row.argp_deg, [M0], t0, [t])[0, 0]

            for p in search.search(ev, cand, io_state, t0, st, cache):
                key = tuple(p.events)
                if key not in best or p.dv_total < best[key][0].dv_total:
                    best[key] = (p, M0)
        for key, (p, M0) in best.items():
            ast = ev.ast[list(key)]
            n_large = int(large[ast].sum())
            if n_large < n_large_min:
                continue
            rows.append({
                "start_tdb_jd": float(t0), "m0_deg": float(M0), "n_asteroids": len(key), "n_large": n_large,
                "dv_total_kms": p.dv_total, "vflyby_max_kms": max(p.vrel),
                "members": [str(sub["designation"].iat[a]) for a in ast],
                "diameters_m": [float(sub["diameter_m"].iat[a]) for a in ast],
                "flyby_tdb_jd": [float(ev.t_jd[j]) for j in key],
                "node": ["asc" if ev.node[j] == 0 else "desc" for j in key],
                "dv_legs_kms": list(map(float, p.dv)), "vflyby_kms": list(map(float, p.vrel)),
                "revs": [int(leg.revs) for leg in p.legs],
                "v_arr_kms": [list(map(float, leg.v2)) for leg in p.legs],
                "io_departure_tdb_jd": float(p.t_dep_jd),
                "_legs": (p, list(key)),
            })
        if progress is not None:
            progress()
    df = pd.DataFrame(rows)
    stats = {"asteroids": int(len(sub)), "events": int(ev.t_jd.size), "roots": n_roots, "lambert_edges": cache.n_solves}
    if df.empty:
        return df, stats, ev
    df = (df.sort_values(["start_tdb_jd", "n_asteroids", "dv_total_kms"], ascending=[True, False, True])
          .groupby(["start_tdb_jd", "n_asteroids"], sort=False).head(keep_per_n).reset_index(drop=True))
    return df, stats, ev


def leg_geometry(df: pd.DataFrame, ev, io_row):
    """Per-leg (r1, v1, r2, t1, t2) of the kept sequences, in row order, and the leg count per row."""
    r1, v1, r2, t1, t2, n = [], [], [], [], [], []
    for _, row in df.iterrows():
        p, key = row["_legs"]
        s = phasing.io_states(io_row.a_au, io_row.e, io_row.argp_deg, [row["m0_deg"]], row["start_tdb_jd"],
                              [p.t_dep_jd])[0, 0]
        prev_r, prev_t = s[:3], p.t_dep_jd
        for leg, j in zip(p.legs, key):
            r1.append(prev_r), v1.append(leg.v1), r2.append(ev.r_km[j]), t1.append(prev_t), t2.append(ev.t_jd[j])
            prev_r, prev_t = ev.r_km[j], ev.t_jd[j]
        n.append(len(key))
    return r1, v1, r2, t1, t2, n


def sun_only_context():
    return nbody.make_context(bodies=[], gr=False)

