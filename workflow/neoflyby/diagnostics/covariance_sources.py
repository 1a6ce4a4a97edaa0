"""A priori covariance of one target from the orbit services beside the modelled one of a run.

For a target of a finished run (``results/ingest/targets.parquet``, ``covariances.parquet``), each given
service answer — an ESA NEOCC / NEODyS OEF2.0 file (``--oef``), a JPL SBDB API answer with ``cov=mat``
(``--sbdb``) — is read by the live clients' own parsers, converted to heliocentric ECLIPJ2000 Cartesian
(:mod:`neoflyby.element_covariance`, analytic Jacobian, non-gravitational parameters marginalised) and mapped
to the target's encounter with the ingest n-body STM from the service's own state (``live.map_to_encounter``,
02 Eq. 5). Printed per source: solution, its epoch (TDB), the largest 3-sigma position semi-axis at that
epoch and at the encounter, and the distance at the encounter between the service's nominal position and
the run's (propagated from the run's catalogue) — beside the run's modelled covariance.

    python -m neoflyby.diagnostics.covariance_sources --results results --designation "(99942) Apophis" \\
        --oef ../shared/data/fixtures/oef/neocc/99942.ke1 \\
        --sbdb ../shared/data/fixtures/sbdb_api/adam-core-0.5.5_sbdb_99942_phys.json
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import yaml

from ..artifacts import locate
from ..astrometry import sigma3_position_km
from ..constants import GM_SUN
from ..element_covariance import covariance_to_cartesian
from ..ingest import live, oef, sbdb
from ..ingest.rulectx import model_context
from ..ingest.stage import COV_COLS
from ..io import read_parquet
from ..dynamics.nbody import propagate_state
from .. import timescales as ts


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--results", type=Path, default=Path("results"))
    ap.add_argument("--config", type=Path, default=Path("config/config.yaml"), help="for the propagator settings")
    ap.add_argument("--designation", required=True)
    ap.add_argument("--oef", type=Path, action="append", default=[], help="NEOCC .ke0/.ke1 or NEODyS .eq0/.eq1 file")
    ap.add_argument("--sbdb", type=Path, action="append", default=[], help="SBDB API answer (JSON) with cov=mat")
    a = ap.parse_args(argv)

    cfg = yaml.safe_load(a.config.read_text())
    ctx = model_context({"bodies": cfg["propagator"]["bodies"], "gr": cfg["propagator"]["gr"]})
    tg = read_parquet(locate(a.results, "targets"))
    cv = read_parquet(locate(a.results, "covariances"))
    rows = tg[tg["designation"] == a.designation]
    if rows.empty:
        print(f"{a.designation!r} is not a target of {a.results} (ingest/targets.parquet)", file=sys.stderr)
        return 2
    t = rows.iloc[0]
    ca = float(t["ca_tdb_jd"])
    r_run = t[["x_km", "y_km", "z_km"]].to_numpy(float)
    m = cv[(cv["designation"] == a.designation) & (np.abs(cv["ca_tdb_jd"] - ca) < 1e-6)]
    print(f"{a.designation}: encounter {t['ca_utc']} (TDB JD {ca:.5f}), {t['ca_dist_au']:.6f} au from Earth")
    print(f"{'source':10s} {'solution':28s} {'epoch TDB JD':>13s} {'3s pos @epoch':>14s} {'3s pos @enc.':>13s} "
          f"{'|r - r_run| @enc.':>18s}")
    if len(m):
        P = m.iloc[0][COV_COLS].to_numpy(float).reshape(6, 6)
        print(f"{'run':10s} {str(m.iloc[0]['source'])[:28]:28s} {ca:13.2f} {'':>14s} {sigma3_position_km(P):11.3f} km "
              f"{0.0:15.3f} km")
    sols = []
    for f in a.oef:
        o = oef.parse(f.read_text(), f.name)
        x, P0 = covariance_to_cartesian(o["kind"], o["elements"], o["cov"], o["epoch_tdb_jd"], GM_SUN)
        svc = "neodys" if o["kind"] == "equinoctial" else "neocc"
        sols.append((svc, f"{f.name} ({o['kind']}, {o['dim']}x{o['dim']})",
                     {"state": x, "P": P0, "epoch_tdb_jd": o["epoch_tdb_jd"]}))
    for f in a.sbdb:
        d = sbdb.solution(sbdb.parse(f.read_text(), a.designation), a.designation)
        sols.append(("sbdb", f"JPL {d['solution_id']} ({len(d['labels'])}x{len(d['labels'])})", d))
    for svc, name, sol in sols:
        P = live.map_to_encounter(ctx, sol, ca)
        x_ca, _ = propagate_state(ctx, float(ts.jd_to_et(sol["epoch_tdb_jd"])), np.asarray(sol["state"], float),
                                  float(ts.jd_to_et(ca)), stm=True)
        dr = float(np.linalg.norm(np.asarray(x_ca)[:3] - r_run))
        print(f"{svc:10s} {name[:28]:28s} {sol['epoch_tdb_jd']:13.2f} {sigma3_position_km(sol['P']):11.3f} km "
              f"{sigma3_position_km(P):10.3f} km {dr:15.3f} km")
    return 0

if __name__ == "__main__":
    sys.exit(main())
