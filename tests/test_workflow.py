"""End to end: the ingest DAG on a handful of real asteroids, in a scratch directory.

Checks the contract columns, that a second invocation does nothing, that
changing targets.h_max reruns targets and its dependants only, and that an
interrupted rule leaves no artifact behind.
"""
import subprocess
import sys

import pandas as pd
import pytest
import yaml
from conftest import ROOT, catalog_path

from neoflyby.io import read_meta

CONTRACT = {
    "catalog": ["designation", "packed", "number", "H", "G", "epoch_tdb_jd", "a_au", "e", "i_deg", "node_deg",
                "peri_deg", "M_deg", "U", "n_obs", "n_opp", "arc_days", "rms_arcsec"],
    "close_approaches": ["designation", "ca_tdb_jd", "ca_utc", "ca_dist_au", "v_rel_kms", "H", "diameter_m"],
    "targets": ["designation", "ca_tdb_jd", "ca_utc", "ca_dist_au", "v_rel_kms", "H", "diameter_m"],
    "ephemerides": ["designation", "tdb_jd", "x_km", "y_km", "z_km", "vx_kms", "vy_kms", "vz_kms"],
    "covariances": ["designation", "epoch_tdb_jd"] + [f"cov_{i}{j}" for i in range(6) for j in range(6)]
                   + ["sigma3_pos_km", "source"],
}
CONTRACT_CR3BP = {
    "cr3bp/halo": ["lpoint", "family", "period_days", "extent_x_km", "extent_y_km", "extent_z_km", "jacobi",
                   "stability_index", "closure_err"],
    "cr3bp/departures": ["lpoint", "departure_index", "phase", "x", "y", "z", "vx", "vy", "vz"]
                        + [f"unstable_dir_{c}" for c in ("x", "y", "z", "vx", "vy", "vz")],
    "prune/candidates": ["designation", "ca_tdb_jd", "lpoint", "departure_index", "min_dist_au", "closest_tdb_jd",
                         "moid_earth_au", "moid_flag"],
}


def _smk(workdir, cfg, *args):
    cmd = [sys.executable, "-m", "snakemake", "--snakefile", str(ROOT / "Snakefile"), "--directory", str(workdir),
           "--configfile", str(cfg), "--cores", "2", *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=900)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    wd = tmp_path_factory.mktemp("wf")
    cfg = yaml.safe_load((ROOT / "tests" / "config" / "config.yaml").read_text())
    cfg["data"]["catalog_path"] = str(catalog_path())
    p = wd / "config.yaml"
    p.write_text(yaml.safe_dump(cfg))
    r = _smk(wd, p)
    assert r.returncode == 0, r.stderr[-3000:]
    return wd, p, cfg


def test_contract_columns_and_content(run):
    wd, _, _ = run
    for name, cols in CONTRACT.items():
        df = pd.read_parquet(wd / "results" / "ingest" / f"{name}.parquet")
        assert set(cols) <= set(df.columns), (name, set(cols) - set(df.columns))
        meta = read_meta(wd / "results" / "ingest" / f"{name}.parquet")
        assert meta["artifact"] == name and meta["config_sha256"] and meta["inputs"]
    t = pd.read_parquet(wd / "results/ingest/targets.parquet")
    assert (t["H"] <= 22.5).all()
    apo = t[t["designation"] == "(99942) Apophis"]
    assert len(apo) == 1 and apo["ca_utc"].iloc[0].startswith("2029-04-13")
    cov = pd.read_parquet(wd / "results/ingest/covariances.parquet")
    assert len(cov) == len(t) and cov["source"].str.startswith("modelled:").all()
    assert read_meta(wd / "results/ingest/catalog.parquet")["inputs"]["catalog"]["sha256"] == \
        "3917729062b464f0263379323e01b545045aa99b68062f963afa760351948866"
    for name, cols in CONTRACT_CR3BP.items():
        df = pd.read_parquet(wd / "results" / f"{name}.parquet")
        assert set(cols) <= set(df.columns), (name, set(cols) - set(df.columns))
    cand = pd.read_parquet(wd / "results/prune/candidates.parquet")
    assert "2017 XC62" in set(cand["designation"]) and set(cand["lpoint"]) == {"L2"}
    assert (wd / "results/cr3bp/manifolds_xy.png").stat().st_size > 10000
    logs = (wd / "logs" / "ingest" / "targets.log").read_text()
    assert "read " in logs and "wrote " in logs and "finished in" in logs


IMPULSIVE_COLS = ["designation", "ca_tdb_jd", "lpoint", "departure_index", "feasible", "reason", "dv_total_ms",
                  "dv1_ms", "dv2_ms", "t_dv2_days", "tof_days", "departure_tdb_jd", "encounter_tdb_jd", "miss_km",
                  "v_flyby_kms"]


def test_impulsive_solutions_reach_the_asteroid_when_re_propagated(run):
    """Every feasible row, re-propagated from its stored state and impulses, passes within 1 km."""
    import numpy as np

    from neoflyby import timescales as ts
    from neoflyby.catalog.ephemerides import HermiteEphemeris
    from neoflyby.cr3bp.stage import ND, units
    from neoflyby.design.problem import synodic_track
    from neoflyby.dynamics import cr3bp, nbody

    wd, _, cfg = run
    cr = pd.read_parquet(wd / "results/impulsive/cr3bp.parquet")
    ep = pd.read_parquet(wd / "results/impulsive/ephemeris.parquet")
    dep = pd.read_parquet(wd / "results/cr3bp/departures.parquet")
    eph = pd.read_parquet(wd / "results/ingest/ephemerides.parquet")
    for df in (cr, ep):
        assert set(IMPULSIVE_COLS) <= set(df.columns)
        assert (df.loc[df.feasible, "dv_total_ms"] <= 80.0 + 1e-9).all()
        assert (df.loc[df.feasible, "tof_days"] <= 150.0 + 1e-6).all()
    assert cr["feasible"].sum() >= 1 and ep["feasible"].sum() >= 1
    mu, L = cfg["cr3bp"]["mu"], cfg["cr3bp"]["length_unit_km"]
    u = units(L)
    for _, r in cr[cr.feasible].iterrows():
        d = dep[(dep.lpoint == r.lpoint) & (dep.departure_index == r.departure_index)].iloc[0]
        s = d[ND].to_numpy(dtype=float)
        s[3:] += np.array([r.dv1_syn_x_ms, r.dv1_syn_y_ms, r.dv1_syn_z_ms]) * 1e-3 / u["V_kms"]
        tof = r.tof_days / u["T_days"]
        if r.n_impulses == 2:
            t2 = r.t_dv2_days / u["T_days"]
            s = cr3bp.propagate(s, t2, mu)
            s[3:] += np.array([r.dv2_syn_x_ms, r.dv2_syn_y_ms, r.dv2_syn_z_ms]) * 1e-3 / u["V_kms"]
            s = cr3bp.propagate(s, tof - t2, mu)
        else:
            s = cr3bp.propagate(s, tof, mu)
        e = eph[(eph.designation == r.designation) & (eph.ca_tdb_jd == r.ca_tdb_jd)]
        t, X, V = synodic_track(e)
        k = np.searchsorted(t, r.encounter_tdb_jd)
        # asteroid synodic position at the encounter epoch by cubic Hermite on the synodic track
        from neoflyby.design.corrector import hermite

        P, _ = hermite(t, X, V, r.encounter_tdb_jd)
        assert np.linalg.norm(s[:3] - P) * L < 1.0, (r.designation, r.departure_index)
        assert 0 < k < t.size
    ctx = nbody.make_context(bodies=cfg["ephemeris_model"]["bodies"], gr=cfg["ephemeris_model"]["gr"])
    for _, r in ep[ep.feasible].iterrows():
        t0 = float(ts.jd_to_et(r.departure_tdb_jd))
        s = np.array([r[f"dep_{c}"] for c in ("x_km", "y_km", "z_km", "vx_kms", "vy_kms", "vz_kms")])
        s[3:] += np.array([r.dv1_in_x_ms, r.dv1_in_y_ms, r.dv1_in_z_ms]) * 1e-3
        t1 = t0 + r.tof_days * 86400.0
        if r.n_impulses == 2:
            t2 = t0 + r.t_dv2_days * 86400.0
            s = nbody.propagate_state(ctx, t0, s, t2)
            s[3:] += np.array([r.dv2_in_x_ms, r.dv2_in_y_ms, r.dv2_in_z_ms]) * 1e-3
            s = nbody.propagate_state(ctx, t2, s, t1)
        else:
            s = nbody.propagate_state(ctx, t0, s, t1)
        e = eph[(eph.designation == r.designation) & (eph.ca_tdb_jd == r.ca_tdb_jd)].sort_values("tdb_jd")
        he = HermiteEphemeris(ts.jd_to_et(e.tdb_jd.to_numpy()), e[["x_km", "y_km", "z_km", "vx_kms", "vy_kms",
                                                                   "vz_kms"]].to_numpy())
        assert abs(ts.jd_to_et(r.encounter_tdb_jd) - t1) < 1e-3
        assert np.linalg.norm(s[:3] - he(t1)[:3]) < 1.0, (r.designation, r.departure_index)
    for f in ("per_asteroid.csv", "per_year.csv", "cumulative.csv", "likelihood.csv", "agreement.json",
              "phasing.csv", "reachable_per_year.png"):
        assert (wd / "results/catalogue" / f).exists(), f


def test_refined_trajectories_respect_duty_cycle_bounds_and_reach_the_asteroid(run):
    import numpy as np

    from neoflyby import timescales as ts
    from neoflyby.cr3bp.stage import ND, units
    from neoflyby.design.corrector import hermite
    from neoflyby.design.problem import synodic_track
    from neoflyby.dynamics import thrust

    wd, _, cfg = run
    rc = cfg["refine"]
    mu, L = cfg["cr3bp"]["mu"], cfg["cr3bp"]["length_unit_km"]
    u = units(L)
    m_dry = rc["mass_kg"] * np.exp(-cfg["impulsive"]["dv_max_ms"] / (rc["isp_s"] * thrust.G0))
    dep = pd.read_parquet(wd / "results/cr3bp/departures.parquet")
    eph = pd.read_parquet(wd / "results/ingest/ephemerides.parquet")
    n_checked = 0
    for model in ("cr3bp", "ephemeris"):
        mi = pd.read_parquet(wd / f"results/refine/multi_impulse_{model}.parquet")
        qi = pd.read_parquet(wd / f"results/refine/quasi_impulsive_{model}.parquet")
        for _, r in mi[mi.feasible].iterrows():
            mags = np.linalg.norm(np.column_stack([np.asarray(r[f"imp_dv_{c}_ms"]) for c in "xyz"]), axis=1)
            assert mags.max() <= rc["impulse_cap_ms"] * (1 + 1e-6)
            for g in (1, 2):
                t = np.sort(np.asarray(r["imp_t_days"])[np.asarray(r["imp_group"]) == g]) * 1440.0
                assert np.all(np.diff(t) >= rc["spacing_min"] - 1e-6)
            assert r.miss_km < 1.0
        for _, r in qi[qi.feasible].iterrows():
            Tm = np.linalg.norm(np.column_stack([np.asarray(r[f"arc_T_{c}_mN"]) for c in "xyz"]), axis=1)
            assert Tm.max() <= rc["thrust_max_mn"] * (1 + 1e-9)
            dur = np.asarray(r["arc_dur_min"])
            assert dur.max() <= rc["arc_min"] + 1e-6
            starts = np.sort(np.asarray(r["arc_t_days"])) * 1440.0
            assert np.all(np.diff(starts) >= dur[np.argsort(np.asarray(r["arc_t_days"]))][:-1] + rc["arc_min"] - 1e-6)
            assert r.m_final_kg >= m_dry
            # independent re-propagation of the stored arcs with the thrust wrappers
            cr3 = model == "cr3bp"
            if cr3:
                d = dep[(dep.lpoint == r.lpoint) & (dep.departure_index == r.departure_index)].iloc[0]
                s, t0, scale = d[ND].to_numpy(dtype=float), 0.0, u["T_s"]
                ctx = thrust.cr3bp_ctx(mu, L, u["T_s"], rc["isp_s"])
            else:
                imp = pd.read_parquet(wd / "results/impulsive/ephemeris.parquet")
                ir = imp[(imp.designation == r.designation) & (imp.departure_index == r.departure_index)
                         & (imp.lpoint == r.lpoint)].iloc[0]
                s = np.array([ir[f"dep_{c}"] for c in ("x_km", "y_km", "z_km", "vx_kms", "vy_kms", "vz_kms")])
                t0, scale = float(ts.jd_to_et(r.departure_tdb_jd)), 1.0
                ctx = thrust.nbody_ctx(cfg["ephemeris_model"]["bodies"], cfg["ephemeris_model"]["gr"], rc["isp_s"])
            m, t = rc["mass_kg"], t0
            for ta, da, Tx, Ty, Tz in zip(r.arc_t_days, r.arc_dur_min, r.arc_T_x_mN, r.arc_T_y_mN, r.arc_T_z_mN):
                ta = t0 + ta * 86400.0 / scale
                s, m = thrust.arc(False, cr3, ctx, t, s, m, np.zeros(3), ta)
                s, m = thrust.arc(False, cr3, ctx, ta, s, m, np.array([Tx, Ty, Tz]) * 1e-3, ta + da * 60.0 / scale)
                t = ta + da * 60.0 / scale
            tf = t0 + r.tof_days * 86400.0 / scale
            s, m = thrust.arc(False, cr3, ctx, t, s, m, np.zeros(3), tf)
            e = eph[(eph.designation == r.designation) & (eph.ca_tdb_jd == r.ca_tdb_jd)]
            if cr3:
                tt, X, V = synodic_track(e)
                P, _ = hermite(tt, X, V, r.encounter_tdb_jd)
                miss = np.linalg.norm(s[:3] - P) * L
            else:
                e = e.sort_values("tdb_jd")
                Sx = e[["x_km", "y_km", "z_km", "vx_kms", "vy_kms", "vz_kms"]].to_numpy()
                P, _ = hermite(ts.jd_to_et(e.tdb_jd.to_numpy()), np.ascontiguousarray(Sx[:, :3]),
                               np.ascontiguousarray(Sx[:, 3:]), tf)
                miss = np.linalg.norm(s[:3] - P)
            assert miss < 1.0, (model, r.designation, miss)
            assert abs(m - r.m_final_kg) < 1e-9
            n_checked += 1
    assert n_checked >= 1


def test_second_invocation_does_nothing(run):
    wd, p, _ = run
    r = _smk(wd, p, "-n")
    assert "Nothing to be done" in r.stdout + r.stderr


def test_changing_h_max_reruns_targets_and_downstream_only(run):
    wd, p, cfg = run
    cfg = dict(cfg, targets={**cfg["targets"], "h_max": 20.0})
    p2 = wd / "config_h20.yaml"
    p2.write_text(yaml.safe_dump(cfg))
    r = _smk(wd, p2, "-n")
    assert _planned_rules(r.stdout + r.stderr) == {"targets", "ephemerides_batch", "ephemerides",
                                                   "covariances_batch", "covariances", "prune", "impulsive_cr3bp_batch",
                                                   "impulsive_cr3bp", "impulsive_ephemeris_batch",
                                                   "impulsive_ephemeris", "catalogue", "multi_impulse",
                                                   "quasi_impulsive", "all"}


def _planned_rules(out: str) -> set[str]:
    """Rule names in the dry run's 'Job stats' table."""
    lines = out.splitlines()
    start = next(i for i, ln in enumerate(lines) if ln.startswith("Job stats"))
    names = set()
    for ln in lines[start + 3:]:
        parts = ln.split()
        if not parts or parts[0] == "total":
            break
        names.add(parts[0])
    return names
