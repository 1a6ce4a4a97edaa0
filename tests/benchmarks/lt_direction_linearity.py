"""Thrust-direction linearity of a finished run's low-thrust rows (issue 33; study 01 section 5: the optimal
profiles are bang-bang with near-linear thrust directions).

Per collocation row (``source`` "collocation") of ``refine/low_thrust_{MODEL}.parquet``: the thrust arcs of the
stored profile (piece ends with |T| >= 99 % of the row's largest thrust, consecutive ends joined; arcs of at
least 3 ends), the unit thrust direction fitted by a straight line in time per component (least squares), and
the largest angle between a piece end's direction and the normalised fit; per row the largest over its arcs.
Reads the artifact only (no propagation).

    python tests/benchmarks/lt_direction_linearity.py RUN_DIR MODEL      (MODEL: cr3bp or ephemeris)

Units: degrees; the profile's frame (CR3BP synodic, ephemeris model ECLIPJ2000); days after departure.
"""
import sys
import numpy as np, pandas as pd
run, model = sys.argv[1], sys.argv[2]
d = pd.read_parquet(f"{run}/results/refine/low_thrust_{model}.parquet")
d = d[d.feasible.astype(bool) & (d.source == "collocation")]
out = []
for _, r in d.iterrows():
    t0 = np.asarray(r.opt_seg_t0_days, float); t1 = np.asarray(r.opt_seg_t1_days, float)
    T0 = np.column_stack([np.asarray(r[f"opt_seg_T0_{c}_uN"], float) for c in "xyz"])
    T1 = np.column_stack([np.asarray(r[f"opt_seg_T1_{c}_uN"], float) for c in "xyz"])
    if not len(t0):
        continue
    tmax = max(np.linalg.norm(T0, axis=1).max(), np.linalg.norm(T1, axis=1).max())
    t = np.concatenate([t0, t1]); T = np.vstack([T0, T1]); o = np.argsort(t, kind="stable"); t, T = t[o], T[o]
    on = np.linalg.norm(T, axis=1) >= 0.99 * tmax
    worst, arcs = 0.0, 0
    idx = np.flatnonzero(on)
    if not idx.size:
        continue
    groups = np.split(idx, np.flatnonzero(np.diff(idx) > 1) + 1)
    for g in groups:
        if len(g) < 3:
            continue
        arcs += 1
        u = T[g] / np.linalg.norm(T[g], axis=1)[:, None]
        A = np.column_stack([np.ones(len(g)), t[g]])
        coef, *_ = np.linalg.lstsq(A, u, rcond=None)
        f = A @ coef; f /= np.linalg.norm(f, axis=1)[:, None]
        ang = np.degrees(np.arccos(np.clip(np.sum(u * f, axis=1), -1, 1))).max()
        span = np.degrees(np.arccos(np.clip(u[0] @ u[-1], -1, 1)))
        worst = max(worst, ang)
    out.append({"designation": r.designation, "lpoint": r.lpoint, "dep": r.departure_index, "arcs": arcs,
                "max_dev_deg": worst, "bangbang": r.bangbang_share})
o = pd.DataFrame(out)
print(f"{model}: {len(o)} collocation rows; largest deviation of a thrust-arc direction from a linear-in-time fit: "
      f"median {o.max_dev_deg.median():.2f} deg, p90 {o.max_dev_deg.quantile(0.9):.2f}, max {o.max_dev_deg.max():.2f}; "
      f"rows within 5 deg: {(o.max_dev_deg <= 5).mean():.0%}")
