"""The chosen tour and the flyby geometry of its members, shared by the tour-level rules.

``ranked`` orders the kept sequences by number of asteroids, then number of
large (> 150 m) asteroids, then total impulse; ``reference`` finds the one
the ``reference_tour`` rule optimised (the first feasible candidate). ``geometry`` recomputes each member's node point and velocity at
its flyby time from the catalogue elements (two-body, as the search did).
Frame heliocentric ecliptic J2000, km, km/s, TDB Julian days.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from . import phasing


def ranked(seq: pd.DataFrame) -> pd.DataFrame:
    """Kept sequences, best first (index = rank)."""
    if seq.empty:
        raise ValueError("sequences.parquet has no sequence: nothing to choose a reference tour from "
                         "(widen tours.sequences or the start dates)")
    return seq.sort_values(["n_asteroids", "n_large", "dv_total_kms", "start_tdb_jd"],
                           ascending=[False, False, True, True]).reset_index(drop=True)


def reference(seq: pd.DataFrame, facts: dict) -> pd.Series:
    """The sequence the reference_tour rule optimised (from its artifact's ``facts``), or, when no low-thrust
    tour validated (``facts['validated']`` False), the best-ranked sequence it names instead."""
    if "members" not in facts:
        raise ValueError(f"results/tours/reference_tour.parquet names no sequence in its facts "
                         f"({facts.get('status', 'no status')}): the tree search kept no sequence to fly by")
    m = seq[(seq["initial_orbit_id"] == facts["initial_orbit_id"]) &
            (np.isclose(seq["start_tdb_jd"], facts["start_tdb_jd"])) & (np.isclose(seq["m0_deg"], facts["m0_deg"]))]
    m = m[[list(x) == list(facts["members"]) for x in m["members"]]]
    if m.empty:
        raise KeyError(f"the reference tour {facts['members']} is not in sequences.parquet (stale artifact?)")
    return m.iloc[0]


def geometry(tour: pd.Series, cat: pd.DataFrame) -> pd.DataFrame:
    """Per member: designation, diameter_m, flyby_tdb_jd, node, r (3) km, v_ast (3) km/s, vflyby_kms,
    v_sc_kms (3) the spacecraft's Lambert arrival velocity."""
    rows = []
    for k, (des, t, node) in enumerate(zip(tour["members"], tour["flyby_tdb_jd"], tour["node"])):
        c = cat[cat["designation"] == des]
        if c.empty:
            raise KeyError(f"tour member {des!r} is not in the tour catalogue")
        c = c.iloc[0]
        el = c[["a_au", "e", "i_deg", "node_deg", "peri_deg", "M_deg"]].to_numpy(dtype=float)[None, :]
        ev = phasing.node_passages(el, np.array([c["epoch_tdb_jd"]]), t - 1.0, t + 1.0)
        want = 0 if node == "asc" else 1
        j = int(np.flatnonzero(ev.node == want)[np.argmin(np.abs(ev.t_jd[ev.node == want] - t))])
        rows.append({"designation": des, "diameter_m": float(c["diameter_m"]), "flyby_tdb_jd": float(ev.t_jd[j]),
                     "node": node, "r_km": ev.r_km[j], "v_ast_kms": ev.v_kms[j],
                     "vflyby_kms": float(tour["vflyby_kms"][k]), "H": float(c["H"]),
                     "v_sc_kms": np.asarray(tour["v_arr_kms"][k], dtype=float)})
    return pd.DataFrame(rows)
