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

from neoflyby.artifacts import get as artifact

# the test DAG and its reruns take 10-15 minutes on 2 cores: CI runs this module in its own step (pytest -m long)
pytestmark = pytest.mark.long
from neoflyby.config import load_overlay
from neoflyby.io import read_meta

# the contract columns of each stage's artifacts are the registry's (keys + required), checked on the real run
CONTRACT = {name: artifact(name).columns_required()
            for name in ("catalog", "close_approaches", "targets", "ephemerides", "covariances")}
CONTRACT_CR3BP = {artifact(name).path[len("results/"):-len(".parquet")]: artifact(name).columns_required()
                  for name in ("halo", "departures", "candidates")}


def _smk(workdir, cfg, *args):
    cmd = [sys.executable, "-m", "snakemake", "--snakefile", str(ROOT / "Snakefile"), "--directory", str(workdir),
           "--configfile", str(cfg), "--cores", "2", *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=900)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    wd = tmp_path_factory.mktemp("wf")
    cfg = load_overlay(ROOT / "tests" / "config" / "config.yaml")   # the test overlay merged into the main config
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
    from neoflyby.interpolation import HermiteEphemeris
    from neoflyby.cr3bp.stage import ND, units
    from neoflyby.flyby_problem import synodic_track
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
        from neoflyby.interpolation import hermite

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
        assert (wd / "results/flyby_catalogue" / f).exists(), f


def test_refined_trajectories_respect_duty_cycle_bounds_and_reach_the_asteroid(run):
    import numpy as np

    from neoflyby import timescales as ts
    from neoflyby.cr3bp.stage import ND, units
    from neoflyby.interpolation import hermite
    from neoflyby.flyby_problem import synodic_track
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
                s, m = thrust.arc(cr3, ctx, t, s, m, np.zeros(3), ta)
                s, m = thrust.arc(cr3, ctx, ta, s, m, np.array([Tx, Ty, Tz]) * 1e-3, ta + da * 60.0 / scale)
                t = ta + da * 60.0 / scale
            tf = t0 + r.tof_days * 86400.0 / scale
            s, m = thrust.arc(cr3, ctx, t, s, m, np.zeros(3), tf)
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


def _cr3bp_thrust_rhs(mu, c_acc, c_mdot, seg):
    """Independent CR3BP + piecewise-linear thrust right-hand side (plain numpy, for scipy's solve_ivp)."""
    import numpy as np

    def f(t, y):
        x, yy, z, vx, vy, vz, m = y
        d1 = ((x + mu) ** 2 + yy**2 + z**2) ** 1.5
        d2 = ((x - 1 + mu) ** 2 + yy**2 + z**2) ** 1.5
        T = np.zeros(3)
        k = np.nonzero((seg[0] <= t) & (seg[1] > t))[0]
        if k.size:
            k = k[0]
            T = seg[2][k] + (t - seg[0][k]) / (seg[1][k] - seg[0][k]) * (seg[3][k] - seg[2][k])
        return [vx, vy, vz,
                2 * vy + x - (1 - mu) * (x + mu) / d1 - mu * (x - 1 + mu) / d2 + c_acc * T[0] / m,
                -2 * vx + yy - (1 - mu) * yy / d1 - mu * yy / d2 + c_acc * T[1] / m,
                -(1 - mu) * z / d1 - mu * z / d2 + c_acc * T[2] / m, -c_mdot * np.linalg.norm(T)]
    return f


def test_low_thrust_solutions_reach_the_asteroid_within_bounds(run):
    """Every stored low-thrust profile (suboptimal and optimal): thrust <= bound at every piece end, propellant
    within the budget, and the profile re-propagated independently reaches the encounter point within 1 km
    (CR3BP: scipy's DOP853 on a plain-numpy right-hand side; ephemeris model: the compiled n-body model)."""
    import numpy as np
    from scipy.integrate import solve_ivp

    from neoflyby import timescales as ts
    from neoflyby.cr3bp.stage import ND, units
    from neoflyby.interpolation import hermite
    from neoflyby.flyby_problem import synodic_track
    from neoflyby.dynamics import dop853, models, thrust

    wd, _, cfg = run
    lc = cfg["low_thrust"]
    mu, L = cfg["cr3bp"]["mu"], cfg["cr3bp"]["length_unit_km"]
    u = units(L)
    m_dry = lc["mass_kg"] * np.exp(-lc["dv_budget_ms"] / (lc["isp_s"] * thrust.G0))
    dep = pd.read_parquet(wd / "results/cr3bp/departures.parquet")
    eph = pd.read_parquet(wd / "results/ingest/ephemerides.parquet")
    n_checked = 0
    for model in ("cr3bp", "ephemeris"):
        lt = pd.read_parquet(wd / f"results/refine/low_thrust_{model}.parquet")
        imp = pd.read_parquet(wd / f"results/impulsive/{model}.parquet")
        assert len(lt) == int(imp.feasible.sum())
        for _, r in lt.iterrows():
            for pre, ok in (("sub", r.subopt_feasible), ("opt", r.feasible)):
                if not ok:
                    continue
                t0d = np.asarray(r[f"{pre}_seg_t0_days"], float)
                t1d = np.asarray(r[f"{pre}_seg_t1_days"], float)
                T0 = np.column_stack([np.asarray(r[f"{pre}_seg_T0_{c}_uN"], float) for c in "xyz"]) * 1e-6
                T1 = np.column_stack([np.asarray(r[f"{pre}_seg_T1_{c}_uN"], float) for c in "xyz"]) * 1e-6
                assert np.linalg.norm(T0, axis=1).max() <= lc["thrust_max_un"] * 1e-6 * (1 + 1e-9)
                assert np.linalg.norm(T1, axis=1).max() <= lc["thrust_max_un"] * 1e-6 * (1 + 1e-9)
                assert np.all(t1d > t0d) and np.all(t0d[1:] >= t1d[:-1] - 1e-9) and t1d.max() <= r.tof_days + 1e-9
                e = eph[(eph.designation == r.designation) & (eph.ca_tdb_jd == r.ca_tdb_jd)]
                if model == "cr3bp":
                    d = dep[(dep.lpoint == r.lpoint) & (dep.departure_index == r.departure_index)].iloc[0]
                    s0 = d[ND].to_numpy(dtype=float)
                    ctx = thrust.cr3bp_ctx(mu, L, u["T_s"], lc["isp_s"])
                    c_acc, c_mdot = ctx[6][1], ctx[6][2]
                    f = _cr3bp_thrust_rhs(mu, c_acc, c_mdot, (t0d / u["T_days"], t1d / u["T_days"], T0, T1))
                    tf = r.tof_days / u["T_days"]
                    knots = np.unique(np.concatenate([[0.0, tf], t0d / u["T_days"], t1d / u["T_days"]]))
                    y = np.concatenate([s0, [lc["mass_kg"]]])
                    for a, b in zip(knots[:-1], knots[1:]):
                        y = solve_ivp(f, (a, b), y, method="DOP853", rtol=1e-12, atol=1e-14).y[:, -1]
                    tt, X, V = synodic_track(e)
                    P, _ = hermite(tt, X, V, r.encounter_tdb_jd)
                    miss = np.linalg.norm(y[:3] - P) * L
                    m_f = y[6]
                else:
                    ir = imp[(imp.designation == r.designation) & (imp.departure_index == r.departure_index)
                             & (imp.lpoint == r.lpoint) & (imp.ca_tdb_jd == r.ca_tdb_jd)].iloc[0]
                    s0 = np.array([ir[f"dep_{c}"] for c in ("x_km", "y_km", "z_km", "vx_kms", "vy_kms", "vz_kms")])
                    t0 = float(ts.jd_to_et(r.departure_tdb_jd))
                    ctx = thrust.nbody_ctx(cfg["ephemeris_model"]["bodies"], cfg["ephemeris_model"]["gr"],
                                           lc["isp_s"])
                    y = np.concatenate([s0, [lc["mass_kg"]], np.zeros(3)])
                    t = t0
                    atol = np.full(10, 1e-9)
                    atol[:3] = 1e-6
                    tf = t0 + r.tof_days * 86400.0
                    for a, b, Ta, Tb in zip(t0 + t0d * 86400.0, t0 + t1d * 86400.0, T0, T1):
                        y[7:] = 0.0
                        y, _, _ = dop853.propagate(models.NBODY_THRUST, ctx, t, y, a, 1e-12, atol, 1e7, 10**7)
                        y = y.copy()
                        y[7:] = Ta
                        cr = thrust.with_rate(ctx, False, (Tb - Ta) / (b - a))
                        y, _, _ = dop853.propagate(models.NBODY_THRUST, cr, a, y, b, 1e-12, atol, 1e7, 10**7)
                        y = y.copy()
                        t = b
                    y[7:] = 0.0
                    y, _, _ = dop853.propagate(models.NBODY_THRUST, ctx, t, y, tf, 1e-12, atol, 1e7, 10**7)
                    e = e.sort_values("tdb_jd")
                    Sx = e[["x_km", "y_km", "z_km", "vx_kms", "vy_kms", "vz_kms"]].to_numpy()
                    P, _ = hermite(ts.jd_to_et(e.tdb_jd.to_numpy()), np.ascontiguousarray(Sx[:, :3]),
                                   np.ascontiguousarray(Sx[:, 3:]), tf)
                    miss = np.linalg.norm(y[:3] - P)
                    m_f = y[6]
                assert miss < 1.0, (model, pre, r.designation, miss)
                assert m_f >= m_dry - 1e-12
                stored = r.m_final_kg if pre == "opt" else r.subopt_m_final_kg
                assert abs(m_f - stored) < 1e-7  # kg: scipy vs the compiled integrator
                n_checked += 1
        comp = pd.read_csv(wd / "results/refine/comparisons.csv")
        got = comp[(comp.model == model) & (comp.comparison == "lt_suboptimal_vs_impulsive")].iloc[0]
        assert got.n_computed == int(lt.subopt_feasible.sum())
    assert n_checked >= 1


def test_the_reference_s_low_thrust_refly_reproduces_every_stored_design(run):
    """design_reference.reflown_low_thrust (the findings' check of a low-thrust run row): each feasible row of
    the test run, its stored profile (the collocation's, or the guess's where the row kept it) flown from its
    impulsive row's departure, gives back the stored dV within 1e-3 m/s, a miss within the bound and no bound
    fault (the opt_seg profile is the row's design, the guess's where the row kept it); the guess's own
    profile (sub_seg) gives the guess's dV where it differs from the row's."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("design_reference", ROOT / "tests/benchmarks/design_reference.py")
    dr = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = dr
    spec.loader.exec_module(dr)
    wd, _, cfg = run
    res = wd / "results"
    n = n_sub = 0
    for base in ("cr3bp", "ephemeris"):
        lt = pd.read_parquet(res / f"refine/low_thrust_{base}.parquet")
        imp = pd.read_parquet(res / f"impulsive/{base}.parquet")
        p, pe, _ = dr.low_thrust_settings(res, base)
        dep, groups = dr.problem_inputs(res, lt["designation"])
        for _, r in lt[lt["feasible"].astype(bool)].iterrows():
            fl = dr.reflown_low_thrust(r, base, imp, dep, groups, cfg["cr3bp"]["mu"], cfg["cr3bp"]["length_unit_km"],
                                       p, pe)
            assert fl["fault"] == "" and fl["miss_km"] < p["miss_max_km"], (base, r["designation"], fl)
            assert abs(fl["dv_ms"] - r["dv_total_ms"]) <= 1e-3, (base, r["designation"], fl, r["dv_total_ms"])
            n += 1
            if r.get("subopt_feasible") and abs(r["subopt_dv_ms"] - r["dv_total_ms"]) > 0.01:
                # the guess's own profile gives the guess's dV, not the row's: the check tells profiles apart
                fs = dr.reflown_low_thrust(r, base, imp, dep, groups, cfg["cr3bp"]["mu"],
                                           cfg["cr3bp"]["length_unit_km"], p, pe, prefix="sub")
                assert abs(fs["dv_ms"] - r["subopt_dv_ms"]) <= 1e-3 and abs(fs["dv_ms"] - r["dv_total_ms"]) > 1e-3
                n_sub += 1
    assert n > 0


def test_report_is_self_contained(run):
    """index.html links only files inside results/report (figures, CSVs), every one of which exists."""
    import re

    wd, _, _ = run
    rep = wd / "results/report"
    page = (rep / "index.html").read_text()
    links = re.findall(r'(?:src|href)="([^"#]+)"', page)
    assert links and all(not ln.startswith(("http:", "https:", "/")) for ln in links)
    missing = [ln for ln in links if not (rep / ln).is_file()]
    assert not missing, missing[:5]
    for anchor in ("data", "cr3bp", "prune", "impulsive", "refine", "navigation"):
        assert f'id="{anchor}"' in page
    assert "sha256" in page and "Selected flyby" in page
    assert (rep / "tables/refine_comparisons.csv").is_file()
    # every caption template of workflow/neoflyby/data/captions.yaml is used by this run's report (none is dead text),
    # but for the live-only ones
    from neoflyby.report.sections import LIVE_ONLY_CAPTIONS

    log = (wd / "logs/report/report.log").read_text()
    unused = re.search(r"unused caption templates: (.*)", log).group(1).strip()
    assert set() if unused == "none" else set(unused.split(", ")) <= set(LIVE_ONLY_CAPTIONS), unused
    # the browsable part: the catalogue, a page per asteroid with a feasible design, the plotting bundle; every
    # link relative and present, no script from the network
    cat = (rep / "catalogue.html").read_text()
    feas = pd.concat([pd.read_parquet(wd / f"results/impulsive/{m}.parquet") for m in ("cr3bp", "ephemeris")])
    feas = feas[feas["feasible"]]
    assert cat.count("<tr data-asteroid=") == len(feas)
    pages = sorted((rep / "asteroids").glob("*.html"))
    assert len(pages) == feas["designation"].nunique() and (rep / "assets/plotly.min.js").stat().st_size > 1e6
    for html_file in [rep / "catalogue.html", *pages]:
        text = html_file.read_text()
        refs = re.findall(r"""(?:src|href)=['"]([^'"#]+)['"]""", text)
        assert refs and all(not r.startswith(("http:", "https:", "/", "//")) for r in refs), html_file
        gone = [r for r in refs if not (html_file.parent / r).is_file()]
        assert not gone, (html_file.name, gone[:3])
    assert "js-plotly-plot" in pages[0].read_text() or "plotly-graph-div" in pages[0].read_text()


def test_navigation_artifacts_follow_the_contract(run):
    wd, _, cfg = run
    g = pd.read_parquet(wd / "results/navigation/ground_campaign.parquet")
    assert {"designation", "lpoint", "arc_before_days", "arc_after_days", "sigma3_before_km", "sigma3_after_km",
            "observable"} <= set(g.columns)
    assert len(g) >= 1 and (g["sigma3_after_km"] <= g["sigma3_before_km"] * (1 + 1e-9)).all()
    assert (g.loc[g.observable, "sigma3_after_km"] < g.loc[g.observable, "sigma3_before_km"]).all()
    m = pd.read_parquet(wd / "results/navigation/montecarlo.parquet")
    assert {"designation", "lpoint", "case", "strategy", "runs", "bplane_sma_3sigma_km", "bplane_smi_3sigma_km",
            "miss_p997_km", "tcm1_dv_median_ms", "tcm2_dv_median_ms", "over_budget_share",
            "rel_err_tcm2_3sigma_km"} <= set(m.columns)
    vis = m[m.visible.astype(bool)]
    assert set(vis.strategy) == set(cfg["navigation"]["strategies"])
    assert (vis.runs == cfg["navigation"]["runs"]).all()
    # correcting beats not correcting, case by case
    for _, c in vis.groupby(["designation", "lpoint", "case"]):
        two = c[c.strategy == "two_tcm"].bplane_sma_3sigma_km.iloc[0]
        assert two < c[c.strategy == "no_tcm"].bplane_sma_3sigma_km.iloc[0]
    sc = pd.read_parquet(wd / "results/navigation/scenarios.parquet")
    assert {"designation", "lpoint", "scenario", "outcome"} <= set(sc.columns)
    thr = cfg["navigation"]["scenarios"]
    assert set(sc.scenario) == {"vlim7", "vlim9", "vlim11", "vlim13", "vlim15", "dv90", "dv100", "doppler"} | {
        f"thruster{p:g}_dv{b:g}" for p in thr.get("thruster_pct", []) for b in thr.get("thruster_dv_budget_ms", [])}
    assert {f"thruster5_dv{b}" for b in (80, 90, 100, 110, 120)} <= set(sc.scenario)   # config/config.yaml: they ran
    assert set(sc.outcome) <= {"all", "min", "max", "none", "not_visible", "large_apriori"}


def test_tours_and_mass_artifacts_follow_the_contract(run):
    wd, _, cfg = run
    res = wd / "results"
    io = pd.read_parquet(res / "tours" / "initial_orbits.parquet")
    assert {"rp_au", "ra_au", "argp_deg", "n_moid_lt_001"} <= set(io.columns)
    assert (io.rp_au <= io.ra_au).all() and io.n_moid_lt_001.max() > 0
    seq = pd.read_parquet(res / "tours" / "sequences.parquet")
    assert {"start_tdb_jd", "initial_orbit_id", "n_asteroids", "n_large", "dv_total_kms", "members",
            "vflyby_max_kms"} <= set(seq.columns)
    q = cfg["tours"]["sequences"]
    assert len(seq) and (seq.dv_total_kms < q["dv_max_kms"]).all() and (seq.vflyby_max_kms < q["vflyby_max_kms"]).all()
    assert (seq.lambert_err_km_max < 1.0).all()                  # Lambert legs validated by propagation
    assert (seq.n_large >= q["n_large_min"]).all() and (seq.n_asteroids == seq.members.map(len)).all()
    rt = pd.read_parquet(res / "tours" / "reference_tour.parquet")
    facts = read_meta(res / "tours" / "reference_tour.parquet")["facts"]
    assert (rt.mass_kg.diff().dropna() <= 1e-6).all() and facts["dv_total_kms"] > 0   # kg; IPOPT tolerance on coasts
    assert max(facts["validation_miss_km"]) <= cfg["tours"]["reference_tour"]["validation_max_km"]
    assert (rt.thrust_mn <= cfg["tours"]["reference_tour"]["thrust_1au_mn"] * (1.495978707e8 / (rt.x_km ** 2 + rt.y_km ** 2) ** 0.5) ** 2 * (1 + 1e-6)).all()
    lid = pd.read_parquet(res / "mass" / "lidar.parquet")
    assert {"isr_sigma_mm", "range_km", "energy_uj", "pulse_ps", "jitter_ps"} <= set(lid.columns)
    est = pd.read_parquet(res / "mass" / "estimates.parquet")
    assert {"designation", "true_mass_kg", "flyby_km", "v_rel_kms", "est_mass_kg", "rel_err"} <= set(est.columns)
    assert set(est.designation) == set(facts["members"])
    for name in ("acquisition", "reachable"):
        assert set(pd.read_parquet(res / "tours" / f"{name}.parquet").designation) == set(facts["members"])


def test_a_tour_search_without_a_validated_tour_names_the_first_candidate_s_sequence(run):
    """When no (sequence, transfer) candidate converges (IPOPT held to one iteration here), the reference-tour
    stage does not stop the run (a thinned catalogue, issue 32 point 5, had no tour among its 6 candidates): it
    writes an empty node table with the full one's columns and types, facts with validated False, the reason
    and every attempt, and the first candidate's sequence, which is what the mass and approach rules then read."""
    from neoflyby.tours import members
    from neoflyby.tours.reference_stage import reference_tour

    wd, _, cfg = run
    res = wd / "results" / "tours"
    seq = pd.read_parquet(res / "sequences.parquet")
    full = pd.read_parquet(res / "reference_tour.parquet")
    q = dict(cfg["tours"]["reference_tour"], ipopt_max_iter=1, max_candidates=2)
    df, facts = reference_tour(seq, pd.read_parquet(res / "catalog.parquet"),
                               pd.read_parquet(res / "initial_orbits.parquet"), q)
    assert df.empty and list(df.columns) == list(full.columns) and dict(df.dtypes) == dict(full.dtypes)
    assert facts["validated"] is False and "no converged, validated" in facts["status"]
    assert facts["tried"] and all(t["status"] not in ("Solve_Succeeded",) for t in facts["tried"])
    ranked = members.ranked(seq)
    top = ranked.loc[facts["tried"][0]["rank"]]                  # the first candidate in the stage's order
    assert facts["members"] == list(top["members"]) and facts["initial_orbit_id"] == top["initial_orbit_id"]
    picked = members.reference(seq, facts)
    assert list(picked["members"]) == list(top["members"]) and picked["start_tdb_jd"] == top["start_tdb_jd"]
    with pytest.raises(ValueError, match="names no sequence"):
        members.reference(seq, {"validated": False, "status": "x"})


def test_changing_the_mass_fit_reruns_the_mass_estimates_only(run):
    wd, p, _ = run
    r = _smk(wd, p, "-n", "--config", "mass={flyby: {n_noise_runs: 3}}")
    assert r.returncode == 0, r.stderr[-2000:]
    assert _planned_rules(r.stdout + r.stderr) == {"mass_estimates", "report", "all"}


def test_empty_tables_carry_the_columns_of_the_full_ones(run):
    """The column lists an empty stage writes (issue 35's empty-population rule) are those of the test run's
    full tables: a column added to the rows without the list fails here."""
    from neoflyby.artifacts import locate
    from neoflyby.flyby_catalogue import stage as fc
    from neoflyby.navigation import stage as ns
    from neoflyby.prune import stage as ps

    wd, _, _ = run
    lists = {"navigation_baseline": ns.BASELINE_EMPTY_COLS, "navigation_scenarios": ns.SCENARIO_EMPTY_COLS,
             "ground_campaign": ns.GROUND_COLS, "flyby_catalogue": fc.PER_ASTEROID_COLS,
             "prune_all_pairs": [*ps.PAIR_COLS, "moid_earth_au", "moid_flag"]}
    for name, cols in lists.items():
        df = pd.read_parquet(locate(wd, name))
        assert len(df) and set(df.columns) == set(cols), (name, set(df.columns) ^ set(cols))


def test_artifacts_match_the_committed_expected_summary(run):
    """The small run's artifacts against tests/expected/summary.json with the diff tool (schema, rows by key,
    values within tests/expected/tolerances.yaml). After a deliberate change of results regenerate it with
    `neoflyby diff RESULTS --write-summary tests/expected/summary.json` from a run of tests/config/config.yaml."""
    wd, _, _ = run
    exp = ROOT / "tests" / "expected"
    r = subprocess.run([sys.executable, "-m", "neoflyby.cli", "diff", str(wd / "results"), str(exp / "summary.json"),
                        "--tolerances", str(exp / "tolerances.yaml"), "--report", str(wd / "diff.json")],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, (r.stdout + r.stderr)[-4000:]


def test_reach_screen_diagnosis_runs_on_the_finished_run(run):
    """The screen's diagnosis reads the run's reach table and CR3BP rows, prints the margin per L-point and exits
    0 (no feasible row screened)."""
    wd, p, _ = run
    r = subprocess.run([sys.executable, "-m", "neoflyby.diagnostics.reach_screen", "--results", str(wd / "results"),
                        "--config", str(p)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, (r.stdout + r.stderr)[-2000:]
    assert "max feasible ratio" in r.stdout and "L2" in r.stdout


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
                                                   "covariances_batch", "covariances", "prune", "impulsive_reach",
                                                   "impulsive_cr3bp_batch", "impulsive_cr3bp_search",
                                                   "impulsive_cr3bp", "impulsive_ephemeris_batch",
                                                   "impulsive_ephemeris_search",
                                                   "impulsive_ephemeris", "flyby_catalogue", "multi_impulse",
                                                   "quasi_impulsive", "low_thrust_batch", "low_thrust",
                                                   "refine_summary", "ground_campaign", "montecarlo_batch",
                                                   "montecarlo", "nav_scenarios_batch", "nav_scenarios", "report",
                                                   "all"}


DOWNSTREAM_OF_DESIGNS = {"flyby_catalogue", "multi_impulse", "quasi_impulsive", "low_thrust_batch", "low_thrust",
                         "refine_summary", "ground_campaign", "montecarlo_batch", "montecarlo",
                         "nav_scenarios_batch", "nav_scenarios", "report", "all"}


def test_a_budget_change_reruns_no_search(run):
    """The dV budget is a filter over the search to the ceiling (issue 32 point 2): the searches and the reach
    screen stay, the selection rules and what reads them rerun (their rows served by the row memo)."""
    wd, p, _ = run
    r = _smk(wd, p, "-n", "--config", "impulsive={dv_max_ms: 90}")
    assert _planned_rules(r.stdout + r.stderr) == {"impulsive_cr3bp", "impulsive_ephemeris"} | DOWNSTREAM_OF_DESIGNS


def test_a_tof_limit_change_reruns_only_the_ephemeris_batches(run):
    """A TOF limit selects another level of the CR3BP search rows; the ephemeris-model search designs the rows
    of that level (again: the memo serves those whose CR3BP design is the same), the CR3BP search stays."""
    wd, p, _ = run
    r = _smk(wd, p, "-n", "--config", "impulsive={tof_max_days: 120}")
    assert _planned_rules(r.stdout + r.stderr) == {"impulsive_cr3bp", "impulsive_ephemeris_batch",
                                                   "impulsive_ephemeris_search", "impulsive_ephemeris"} \
        | DOWNSTREAM_OF_DESIGNS


def test_a_search_key_reruns_the_search_and_downstream_only(run):
    wd, p, _ = run
    r = _smk(wd, p, "-n", "--config", "impulsive={ga_n_gen: 4}")
    assert _planned_rules(r.stdout + r.stderr) == {"impulsive_cr3bp_batch",
                                                   "impulsive_cr3bp_search", "impulsive_cr3bp",
                                                   "impulsive_ephemeris_batch", "impulsive_ephemeris_search",
                                                   "impulsive_ephemeris"} | DOWNSTREAM_OF_DESIGNS


@pytest.mark.parametrize("rule", ["catalog", "close_approaches_batch", "halo", "manifolds", "prune",
                                  "impulsive_reach", "impulsive_cr3bp_batch", "impulsive_ephemeris_batch", "flyby_catalogue",
                                  "multi_impulse", "quasi_impulsive", "low_thrust_batch", "refine_summary",
                                  "ground_campaign", "montecarlo_batch", "nav_scenarios_batch", "report",
                                  "tours_catalog", "initial_orbits", "sequences_batch", "reference_tour", "approach",
                                  "lidar", "mass_sensitivity", "mass_estimates"])
def test_forcerun_plans_every_stage(run, rule):
    wd, p, _ = run
    r = _smk(wd, p, "-n", "--forcerun", rule)
    assert r.returncode == 0, r.stderr[-2000:]
    assert rule in _planned_rules(r.stdout + r.stderr)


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


def test_query_commands_answer_from_the_finished_run(run, capsys, tmp_path):
    """`neoflyby flybys` lists every feasible design of both models with its refinements and navigation
    class; filters select; `neoflyby show` names the asteroid's encounters; a missing run is exit 2."""
    import json

    from neoflyby import cli

    wd = run[0] if isinstance(run, tuple) else run
    res = wd / "results"
    feas = sum(int(pd.read_parquet(res / f"impulsive/{m}.parquet")["feasible"].sum()) for m in ("cr3bp", "ephemeris"))
    assert cli.main(["flybys", "--results", str(res), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["n"] == feas > 0
    assert out["units"]["dv_ms"] == "m/s" and out["units"]["ca_tdb_jd"] == "TDB Julian date"
    rows = out["rows"]
    assert {r["model"] for r in rows} <= {"cr3bp", "ephemeris"} and all(r["navigation"] for r in rows)
    cheap = min(r["dv_ms"] for r in rows)
    assert cli.main(["flybys", "--results", str(res), "--dv-max", str(cheap), "--csv"]) == 0
    csv = capsys.readouterr().out.strip().splitlines()
    assert len(csv) == 1 + sum(r["dv_ms"] <= cheap for r in rows) and csv[0].startswith("designation,")
    des = rows[0]["designation"]
    assert cli.main(["show", des, "--results", str(res), "--json"]) == 0
    shown = json.loads(capsys.readouterr().out)
    assert shown["designation"] == des and len(shown["flybys"]) == sum(r["designation"] == des for r in rows)
    assert shown["encounters"] and shown["units"]["ca_dist_au"] == "au" and shown["units"]["v_rel_kms"] == "km/s"
    assert cli.main(["show", "1999 NOPE", "--results", str(res)]) == 2
    assert "not a target" in capsys.readouterr().err
    assert cli.main(["flybys", "--results", str(tmp_path / "none")]) == 2
    assert "no results directory" in capsys.readouterr().err
    # above the run's budget, up to the search ceiling: answered from the search rows, without a rerun; the
    # CR3BP rows are those the selection rule would give at that budget
    from neoflyby.impulsive.stage import select_designs

    search = pd.read_parquet(res / "impulsive/cr3bp_search.parquet")
    want = int(select_designs(search, 99.0, 150.0)["feasible"].sum())
    assert cli.main(["flybys", "--results", str(res), "--dv-max", "99", "--model", "cr3bp", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["n"] == want
    assert cli.main(["flybys", "--results", str(res), "--dv-max", "99", "--tof-max", "120"]) == 0
    err = capsys.readouterr().err
    assert "ephemeris-model designs at the TOF level of 120 d need a rerun" in err
    assert cli.main(["flybys", "--results", str(res), "--dv-max", "101"]) == 2
    assert "above the run's search ceiling" in capsys.readouterr().err


def _memo_lines(wd) -> list[str]:
    return [line for f in sorted((wd / "logs").rglob("*.log")) for line in f.read_text().splitlines()
            if "row memo" in line]


def _same_tables(a, b, names):
    """The named artifacts of two results directories are equal, wall-clock timers aside."""
    for rel in names:
        x, y = pd.read_parquet(a / rel), pd.read_parquet(b / rel)
        cols = [c for c in x.columns if "_wall_s" not in c]
        pd.testing.assert_frame_equal(x[cols], y[cols], check_exact=True, obj=rel)


def test_a_budget_what_if_and_back_reuses_every_row(run, tmp_path):
    """A budget change and its reversal (issue 32 points 2-3): no search reruns, every refinement and navigation
    row that the first run computed is served by the row memo, and back at the original budget the artifacts
    equal the original run's."""
    import shutil

    wd, p, _ = run
    before = tmp_path / "before"
    shutil.copytree(wd / "results", before)
    r = _smk(wd, p, "--config", "impulsive={dv_max_ms: 90}")
    assert r.returncode == 0, r.stderr[-3000:]
    r = _smk(wd, p)
    assert r.returncode == 0, r.stderr[-3000:]
    lines = [ln for ln in _memo_lines(wd) if "row memo impulsive_" not in ln]   # the searches did not run again
    assert lines and all(" 0 computed" in ln for ln in lines), "\n".join(lines)
    _same_tables(before, wd / "results", ["impulsive/cr3bp.parquet", "impulsive/ephemeris.parquet",
                                          "refine/low_thrust_cr3bp.parquet", "refine/quasi_impulsive_ephemeris.parquet",
                                          "navigation/montecarlo.parquet", "navigation/scenarios.parquet"])


def test_a_tof_what_if_takes_the_ceiling_design_where_it_fits_and_equals_a_run_from_empty(run, tmp_path):
    """A TOF limit below the ceiling (issue 32 point 2): an ephemeris-model row whose CR3BP design is the
    ceiling level's own and whose ceiling design fits the limit is that design (served from the default run's
    memo), the others are searched at the level; recomputed without the memo, the rows are the same."""
    import shutil

    from neoflyby.impulsive.stage import KEY, _same_design, select_designs

    wd, p, _ = run
    res = wd / "results"
    search = pd.read_parquet(res / "impulsive/cr3bp_search.parquet")
    eph150 = pd.read_parquet(res / "impulsive/ephemeris_search.parquet").set_index(KEY)
    lv120, lv150 = (select_designs(search, 100.0, t).set_index(KEY) for t in (120.0, 150.0))
    expect = {k for k in eph150.index
              if k in lv120.index and lv120.loc[k, "ceiling_feasible"]
              and _same_design(lv120.loc[k].rename(None), lv150.loc[k].rename(None))
              and eph150.loc[k, "feasible"] and eph150.loc[k, "tof_days"] <= 120.0 + 1e-6}
    r = _smk(wd, p, "--config", "impulsive={tof_max_days: 120}", "--until", "impulsive_ephemeris")
    assert r.returncode == 0, r.stderr[-3000:]
    got = pd.read_parquet(res / "impulsive/ephemeris_search.parquet").set_index(KEY)
    assert len(got) == int(lv120["ceiling_feasible"].sum())
    assert (got.loc[got["feasible"], "tof_days"] <= 120.0 + 1e-6).all()
    assert expect   # the test configuration has such rows (Apophis L2 departures 0 and 2)
    assert read_meta(res / "impulsive/ephemeris_search.parquet")["counts"]["from_ceiling_level"] == len(expect)
    logs = "".join(f.read_text() for f in (wd / "logs/impulsive").glob("ephemeris_*.log"))
    assert "rows are the ceiling level's ephemeris-model design" in logs
    cols = [c for c in got.columns if "_wall_s" not in c]
    for k in expect:   # the default run's row, bit for bit
        pd.testing.assert_frame_equal(got.loc[[k], cols], eph150.loc[[k], cols], check_exact=True, check_dtype=False)
    # from empty: the ephemeris memo moved aside, the level's rows recomputed, the same table
    memo = wd / "resources/rowmemo/impulsive_ephemeris"
    shutil.move(memo, tmp_path / "memo")
    try:
        r = _smk(wd, p, "--config", "impulsive={tof_max_days: 120}", "--forcerun", "impulsive_ephemeris_batch",
                 "--until", "impulsive_ephemeris")
        assert r.returncode == 0, r.stderr[-3000:]
        again = pd.read_parquet(res / "impulsive/ephemeris_search.parquet").set_index(KEY)
        pd.testing.assert_frame_equal(got[cols], again[cols], check_exact=True)
    finally:
        shutil.rmtree(memo, ignore_errors=True)
        shutil.move(tmp_path / "memo", memo)
    r = _smk(wd, p)   # back to the default limit: every ephemeris row served again
    assert r.returncode == 0, r.stderr[-3000:]
    back = pd.read_parquet(res / "impulsive/ephemeris_search.parquet").set_index(KEY)
    pd.testing.assert_frame_equal(back[cols], eph150[cols], check_exact=True)


def test_a_low_thrust_budget_change_recomputes_no_row(run):
    """low_thrust.dv_budget_ms below the search ceiling is a filter (issue 32 point 2): every low-thrust row is
    served by the row memo, the rows are the default run's with those above the new budget made infeasible."""
    wd, p, _ = run
    res = wd / "results"
    before = {m: pd.read_parquet(res / f"refine/low_thrust_{m}.parquet") for m in ("cr3bp", "ephemeris")}
    feas = pd.concat([b.loc[b["feasible"], "dv_total_ms"] for b in before.values()])
    assert len(feas) >= 2
    budget = float(feas.median())
    r = _smk(wd, p, "--config", f"low_thrust={{dv_budget_ms: {budget!r}}}", "--until", "low_thrust")
    assert r.returncode == 0, r.stderr[-3000:]
    for m, b in before.items():
        logs = "".join(f.read_text() for f in (wd / "logs/refine").glob(f"low_thrust_{m}_*.log"))
        memo = [ln for ln in logs.splitlines() if "row memo low_thrust_" in ln]
        assert memo and all(" 0 computed" in ln for ln in memo), memo
        a = pd.read_parquet(res / f"refine/low_thrust_{m}.parquet")
        assert len(a) == len(b) and a["ceiling_feasible"].tolist() == b["feasible"].tolist()
        want = b["feasible"] & (b["dv_total_ms"] <= budget + 1e-9)
        assert a["feasible"].tolist() == want.tolist()
        assert a.loc[b["feasible"] & ~want, "reason"].str.contains("above the propellant budget").all()
        sub = b["subopt_feasible"].astype(bool) & (b["subopt_dv_ms"] <= budget + 1e-9)
        assert a["subopt_feasible"].astype(bool).tolist() == sub.tolist()
        cols = [c for c in b.columns if c not in ("feasible", "reason", "m_dry_kg", "subopt_feasible")
                and "_wall_s" not in c]
        pd.testing.assert_frame_equal(a[cols], b[cols], check_exact=True)
    r = _smk(wd, p)
    assert r.returncode == 0, r.stderr[-3000:]
    for m, b in before.items():
        pd.testing.assert_frame_equal(pd.read_parquet(res / f"refine/low_thrust_{m}.parquet").drop(
            columns=[c for c in b.columns if "_wall_s" in c]), b.drop(columns=[c for c in b.columns if "_wall_s" in c]),
            check_exact=True)


def test_damaged_memo_entries_are_named_and_recomputed_to_the_same_artifacts(run, tmp_path):
    """A truncated and a tampered row-memo entry are detected by their checksum, named in the rule's log and
    recomputed; the artifact equals the one built from sound entries."""
    import shutil

    wd, p, _ = run
    entries = sorted((wd / "resources" / "rowmemo" / "multi_impulse_cr3bp").rglob("*.json"))
    assert len(entries) >= 2
    before = tmp_path / "multi_impulse_cr3bp.parquet"
    shutil.copy(wd / "results/refine/multi_impulse_cr3bp.parquet", before)
    raw = entries[0].read_bytes()
    entries[0].write_bytes(raw[: len(raw) // 3])
    raw = entries[1].read_bytes()
    i = raw.index(b'"dv_total_ms":') + len(b'"dv_total_ms":')
    entries[1].write_bytes(raw[:i] + (b"9" if raw[i:i + 1] != b"9" else b"8") + raw[i + 1:])
    r = _smk(wd, p, "--forcerun", "multi_impulse", "--until", "multi_impulse")
    assert r.returncode == 0, r.stderr[-3000:]
    log = (wd / "logs/refine/multi_impulse_cr3bp.log").read_text()
    for e in entries[:2]:
        assert f"entry {e.stem} rejected and recomputed" in log
    assert "2 bad entries recomputed" in log
    x, y = pd.read_parquet(before), pd.read_parquet(wd / "results/refine/multi_impulse_cr3bp.parquet")
    pd.testing.assert_frame_equal(x, y, check_exact=True)
    # the rewritten entries are sound again
    r = _smk(wd, p, "--forcerun", "multi_impulse", "--until", "multi_impulse")
    assert r.returncode == 0 and "0 bad entries recomputed" in (wd / "logs/refine/multi_impulse_cr3bp.log").read_text()
