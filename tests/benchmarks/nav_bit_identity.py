"""Bit-identity of the navigation reference and Monte Carlo across a refactor (issue 35: ``simulate`` split by
phase, the reference flown by ``FlybyProblem.fly``). Run once per checkout and compare:

    PYTHONPATH=OLD/workflow python tests/benchmarks/nav_bit_identity.py dump old.npz
    python tests/benchmarks/nav_bit_identity.py dump new.npz
    python tests/benchmarks/nav_bit_identity.py compare old.npz new.npz

The case: a 60-day L2-like flyby in the navigation model (as ``tests/test_navigation.py``'s synthetic case), flown
with two impulses (dv1 at departure, dv2 at 25 days) so that both branches of the flight and the nominal dv2's
execution error are exercised; every strategy, 300 runs, seed 7. Prints each array that differs (none: "bit-
identical")."""
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

BODIES = ["mercury", "venus", "earth", "moon", "mars", "jupiter", "saturn", "uranus", "neptune"]
T0 = 7.3e8


def dump(out: str) -> None:
    from neoflyby import timescales as ts
    from neoflyby.dynamics import nbody
    from neoflyby.dynamics.nbody import sample_orbit
    from neoflyby.ephem.de421 import helio_ecl_state
    from neoflyby.navigation import montecarlo as mc
    from neoflyby.navigation import reference
    from neoflyby.navigation import schedule as sch

    e = helio_ecl_state(399, T0)
    u = e[:3] / np.linalg.norm(e[:3])
    s0 = e.copy()
    s0[:3] += 1.5e6 * u
    s0[3:] *= 1.0 + 1.5e6 / np.linalg.norm(e[:3])
    ctx = nbody.make_context(bodies=BODIES, gr=True)
    tof, t2 = 60 * 86400.0, 25 * 86400.0
    dv1, dv2 = np.array([2.0, -3.0, 1.0]) * 1e-3, np.array([-1.0, 0.5, 0.8]) * 1e-3
    a = s0.copy()
    a[3:] += dv1
    m = sample_orbit(ctx, T0, a, np.array([T0 + t2]))[0]
    m[3:] += dv2
    sf = sample_orbit(ctx, T0 + t2, m, np.array([T0 + tof]))[0]
    af = sf.copy()
    af[3:] += np.array([0.0, 6.0, 5.3])
    tt = T0 + tof + np.linspace(-2, 2, 9) * 86400.0
    A = sample_orbit(ctx, T0 + tof, af, tt)
    cols = ["x_km", "y_km", "z_km", "vx_kms", "vy_kms", "vz_kms"]
    blk = pd.DataFrame({"tdb_jd": ts.et_to_jd(tt), **{c: A[:, i] for i, c in enumerate(cols)}})
    row = {"designation": "synthetic", "lpoint": "L2", "departure_index": 0,
           "departure_tdb_jd": float(ts.et_to_jd(T0)), "tof_days": 60.0, "n_impulses": 2, "t_dv2_days": 25.0,
           **{f"dep_{c}": s0[i] for i, c in enumerate(cols)},
           **{f"dv1_in_{c}_ms": v * 1e3 for c, v in zip("xyz", dv1)},
           **{f"dv2_in_{c}_ms": v * 1e3 for c, v in zip("xyz", dv2)}}
    grid = np.linspace(T0, T0 + tof, 60 * 48 + 1)
    root = Path(__file__).resolve().parents[2]
    p = yaml.safe_load((root / "config" / "config.yaml").read_text())["navigation"]
    ref = reference.build(row, blk, grid, BODIES, True)
    s = sch.build(ref, 14.0, 0.15, p, 11.0)
    model = mc.Model(ref, s, p, np.diag([50.0**2] * 3 + [1e-6] * 3))
    arrays = {"ref_sc": ref.sc, "ref_phi_sc": ref.phi_sc, "ref_ast": ref.ast, "ref_dv1": ref.dv1,
              "ref_retarget": np.array([ref.retarget_dv_ms, ref.nominal_miss_km, ref.t2])}
    for strat in mc.STRATEGIES:
        o = mc.simulate(model, strat, 300, 7, 0.08)
        for f in ("B", "tcm1_dv", "tcm2_dv", "tcm1_t", "tcm2_t", "rel_err_tcm2", "err_final", "P_final"):
            arrays[f"{strat}_{f}"] = np.asarray(getattr(o, f))
    np.savez(out, **arrays)
    print(f"wrote {out}: {len(arrays)} arrays")


def compare(a: str, b: str) -> int:
    x, y = np.load(a), np.load(b)
    bad = [k for k in sorted(set(x) | set(y))
           if k not in x or k not in y or not np.array_equal(x[k], y[k], equal_nan=True)]
    for k in bad:
        print(f"differs: {k}")
    print("bit-identical" if not bad else f"{len(bad)} of {len(set(x) | set(y))} arrays differ")
    return 1 if bad else 0


if __name__ == "__main__":
    if sys.argv[1] == "dump":
        dump(sys.argv[2])
    else:
        raise SystemExit(compare(sys.argv[2], sys.argv[3]))
