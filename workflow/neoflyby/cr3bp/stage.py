"""Three-body stage tables: halo orbits, departure points, manifolds (no I/O here).

Non-dimensional columns (x, y, z, vx, vy, vz) are synodic CR3BP units;
``*_km`` / ``*_kms`` columns are the same states scaled by the length and
velocity units (barycentric synodic axes); ``*_emb_au`` positions are
relative to the EMB in au (for Earth-centred plots); ``in_*`` columns are
the CR3BP inertial frame aligned with the synodic one at departure.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..constants import AU_KM
from ..dynamics.cr3bp import ND, units  # noqa: F401  (the CR3BP frame and units live beside its dynamics)
from . import halo as halo_mod
from . import manifolds as mf


def compute_halos(lpoints, family, extents_km, mu, length_unit_km, n_samples):
    """Corrected halo per L-point (requested family) plus its mirror; dense samples."""
    u = units(length_unit_km)
    rows, samples, objs = [], [], {}
    for lp in lpoints:
        h = halo_mod.halo_for_extents(lp, mu, length_unit_km, extents_km, family)
        for hh in (h, halo_mod.mirror(h)):
            if n_samples != hh.samples.shape[0]:
                hh = halo_mod.analyse(lp, hh.state0, hh.period / 2, mu, hh.corrector_iterations, n_samples)
            objs[(lp, hh.family)] = hh
            ext_km = hh.extents_nd * u["L_km"]
            rec = {"lpoint": lp, "family": hh.family, "period_days": hh.period * u["T_days"],
                   "period_nd": hh.period, "extent_x_km": ext_km[0], "extent_y_km": ext_km[1], "extent_z_km": ext_km[2],
                   "extent_err_x": ext_km[0] / extents_km[0] - 1, "extent_err_y": ext_km[1] / extents_km[1] - 1,
                   "extent_err_z": ext_km[2] / extents_km[2] - 1, "jacobi": hh.jacobi, "jacobi_drift": hh.jacobi_drift,
                   "stability_index": hh.stability_index, "closure_err": hh.closure_err,
                   "corrector_iterations": hh.corrector_iterations, "mu": mu}
            rec.update({f"{c}0": v for c, v in zip(ND, hh.state0)})
            ev = hh.eigenvalues
            rec["eig_re"] = list(np.real(ev))
            rec["eig_im"] = list(np.imag(ev))
            rec["monodromy"] = list(hh.monodromy.ravel())
            rows.append(rec)
            smp = pd.DataFrame(hh.samples, columns=ND)
            smp.insert(0, "t_days", hh.sample_times * u["T_days"])
            smp.insert(0, "family", hh.family)
            smp.insert(0, "lpoint", lp)
            smp["x_emb_au"] = (smp["x"] - (1 - mu)) * u["L_km"] / AU_KM
            smp["y_emb_au"] = smp["y"] * u["L_km"] / AU_KM
            smp["z_emb_au"] = smp["z"] * u["L_km"] / AU_KM
            samples.append(smp)
    return pd.DataFrame(rows), pd.concat(samples, ignore_index=True), objs


def halo_from_row(row) -> halo_mod.Halo:
    """Re-analyse a stored halo (state0 and period) - cheap, and exact to the stored state."""
    s = np.array([row[f"{c}0"] for c in ND])
    return halo_mod.analyse(row["lpoint"], s, row["period_nd"] / 2, row["mu"], int(row["corrector_iterations"]), 201)


def compute_departures(halos: pd.DataFrame, family: str, n_points: int, length_unit_km: float) -> pd.DataFrame:
    u = units(length_unit_km)
    out = []
    for _, row in halos[halos["family"] == family].iterrows():
        h = halo_from_row(row)
        d = mf.departure_points(h, n_points)
        for k in range(n_points):
            rec = {"lpoint": row["lpoint"], "family": family, "departure_index": k, "phase": d["phase"][k],
                   "t_days": d["t_nd"][k] * u["T_days"]}
            rec.update(dict(zip(ND, d["state"][k])))
            rec.update({f"unstable_dir_{c}": v for c, v in zip(ND, d["unstable_dir"][k])})
            out.append(rec)
    return pd.DataFrame(out)


def compute_manifolds(departures: pd.DataFrame, mu: float, dv_ms_list, duration_days: float, sample_days: float,
                      length_unit_km: float) -> pd.DataFrame:
    u = units(length_unit_km)
    n = int(round(duration_days / sample_days)) + 1
    parts = []
    for _, d in departures.iterrows():
        s = d[ND].to_numpy(dtype=float)
        v = d[[f"unstable_dir_{c}" for c in ND]].to_numpy(dtype=float)
        for dv in dv_ms_list:
            t, X = mf.manifold(s, v, dv / 1000.0 / u["V_kms"], duration_days / u["T_days"], n, mu)
            df = pd.DataFrame(X, columns=ND)
            df.insert(0, "t_days", t * u["T_days"])
            df.insert(0, "dv_ms", float(dv))
            df.insert(0, "departure_index", int(d["departure_index"]))
            df.insert(0, "lpoint", d["lpoint"])
            for c in ("x", "y", "z"):
                df[f"{c}_km"] = df[c] * u["L_km"]
            for c in ("vx", "vy", "vz"):
                df[f"{c}_kms"] = df[c] * u["V_kms"]
            df["x_emb_au"] = (df["x"] - (1 - mu)) * u["L_km"] / AU_KM
            df["y_emb_au"] = df["y"] * u["L_km"] / AU_KM
            df["z_emb_au"] = df["z"] * u["L_km"] / AU_KM
            df["dist_emb_au"] = np.sqrt(df["x_emb_au"] ** 2 + df["y_emb_au"] ** 2 + df["z_emb_au"] ** 2)
            I = mf.synodic_to_cr3bp_inertial(t, X)
            for k, c in enumerate(ND):
                df[f"in_{c}"] = I[:, k]
            parts.append(df)
    return pd.concat(parts, ignore_index=True)


def plot_synodic_xy(halo_samples, departures, manifolds, mu, length_unit_km, path):
    """Halo orbits, departure points and manifolds in the synodic x-y plane, EMB-centred, au."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    L = length_unit_km / AU_KM
    fig, ax = plt.subplots(figsize=(9, 7), dpi=120)
    fam = departures["family"].iloc[0]
    for (lp, dep, dv), g in manifolds.groupby(["lpoint", "departure_index", "dv_ms"]):
        ax.plot(g["x_emb_au"], g["y_emb_au"], lw=0.7, color="tab:red" if lp == "L1" else "tab:blue", alpha=0.7)
    for lp, g in halo_samples[halo_samples["family"] == fam].groupby("lpoint"):
        ax.plot(g["x_emb_au"], g["y_emb_au"], color="k", lw=1.2)
    ax.scatter((departures["x"] - (1 - mu)) * L, departures["y"] * L, s=14, color="orange", zorder=5,
               label="departure points")
    ax.plot([0], [0], "o", color="tab:green", ms=6, label="Earth-Moon barycentre")
    x0 = ax.get_xlim()[0]
    ax.annotate("Sun", xy=(x0 + 0.002, -0.001), xytext=(x0 + 0.012, -0.001), va="center",
                arrowprops={"arrowstyle": "->"})
    ax.set_xlabel("synodic x from the EMB [au]")
    ax.set_ylabel("synodic y [au]")
    ax.set_aspect("equal")
    ax.grid(alpha=0.3)
    ax.plot([], [], color="tab:red", label="L1 approximated unstable manifolds")
    ax.plot([], [], color="tab:blue", label="L2 approximated unstable manifolds")
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title(f"{fam} halo orbits and {manifolds['dv_ms'].max():.0f} m/s manifolds, "
                 f"{manifolds['t_days'].max():.0f} days (Sun-EMB CR3BP)")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
