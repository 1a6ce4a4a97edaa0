"""When each analysed asteroid can be observed from the ground, against its departure (study 02 section 3.4).

The ground campaign (``neoflyby.navigation.ground``) observes an asteroid only
before the spacecraft leaves L1/L2, on days with V <= ``v_max`` (22, H-G
magnitude from the geocentre) and solar elongation >= ``min_elongation_deg``
(50), within ``search_days`` before departure. Study 02 improves short-arc
objects (2017 XC62, 2014 HK129, 2018 CC14) by this campaign; the pipeline
finds some of them not observable. For every analysed case of a finished
run this script samples the asteroid's nominal orbit (the navigation
model, from its state at the encounter) daily from the catalogue epoch to
its Earth close approach (the encounter epoch of the case) and prints: V at
its brightest before departure, the first observable day of that span and
how many days before the close approach it comes - if after departure, no
campaign "prior to L1/L2 departure" is possible for that trajectory -
i.e. whether a campaign "prior to L1/L2 departure" is possible at all for
that trajectory's time of flight.

    python -m neoflyby.diagnostics.ground_visibility --results results [--config config/config.yaml]

Times TDB (printed as UTC dates); magnitudes V; days.
"""

from __future__ import annotations

import numpy as np
import yaml

from ..artifacts import locate
from . import missing, parser
from .. import timescales as ts
from ..constants import AU_KM
from ..dynamics import nbody
from ..dynamics.nbody import sample_orbit
from ..ephem.de421 import helio_ecl_state
from ..io import read_parquet
from ..navigation import photometry as ph


def main(argv=None) -> int:
    ap = parser(__doc__)
    a = ap.parse_args(argv)
    f = locate(a.results, "ground_campaign")
    if missing("ground_visibility", [f], "navigation"):
        return 2
    cfg = yaml.safe_load(a.config.read_text())
    gp = cfg["navigation"]["ground"]
    nv = cfg["navigation"]
    g = read_parquet(f)
    cat = read_parquet(locate(a.results, "catalog")).drop_duplicates("designation").set_index("designation")
    ctx = nbody.make_context(bodies=nv["bodies"], gr=nv["gr"])
    print(f"{'asteroid':24s} {'LP':3s} {'departure':10s} {'Earth CA':10s} {'to CA d':>7s} {'obs. before dep.':>16s} "
          f"{'V min before dep.':>17s} {'first V<=lim after epoch':>24s} {'days before CA':>15s}")
    for _, r in g.iterrows():
        c = cat.loc[r["designation"]]
        s = np.array([r[f"post_state_{i}"] for i in range(6)])
        t_enc = float(ts.jd_to_et(r["post_epoch_tdb_jd"]))
        jd = np.arange(float(c["epoch_tdb_jd"]), float(r["post_epoch_tdb_jd"]), 1.0)
        et = ts.jd_to_et(jd)
        Y = sample_orbit(ctx, t_enc, s, et)
        E = helio_ecl_state(399, et)
        V = ph.hg_magnitude(c["H"], c["G"], np.linalg.norm(Y[:, :3], axis=1) / AU_KM,
                            np.linalg.norm(Y[:, :3] - E[:, :3], axis=1) / AU_KM, ph.phase_angle(Y[:, :3], E[:, :3]))
        el = np.degrees(ph.elongation(Y[:, :3], E[:, :3]))
        ok = (V <= gp["v_max"]) & (el >= gp["min_elongation_deg"])
        before = jd < r["departure_tdb_jd"]
        first = jd[ok][0] if ok.any() else np.nan
        utc = lambda x: ts.tdb_jd_to_utc_iso(np.array([x]))[0][:10] if np.isfinite(x) else "never"  # noqa: E731
        print(f"{r['designation']:24s} {r['lpoint']:3s} {utc(r['departure_tdb_jd']):10s} "
              f"{utc(r['post_epoch_tdb_jd']):10s} {r['post_epoch_tdb_jd'] - r['departure_tdb_jd']:7.0f} "
              f"{str(bool(r['observable'])):>16s} {V[before].min() if before.any() else np.nan:17.1f} "
              f"{utc(first):>24s} {r['post_epoch_tdb_jd'] - first:15.0f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
