"""Per analysed case: what the navigation Monte Carlo has to correct, what it knows and what the budget allows (study 02 sections 2, 4.2).

Study 02 counts 11 accurate flybys (B-plane 3-sigma semi-major axis below
100 km) and reports the two-TCM strategy about an order of magnitude better
than one TCM; the pipeline's counts and ratio differ (issue: reproduction).
For every visible case of a finished run (``navigation/montecarlo.parquet``)
this script rebuilds the case's linear model exactly as the stage does
(``neoflyby.navigation.stage.case_model``: reference trajectory, observation
schedule, post-campaign asteroid covariance at the flyby) and prints, from
the model's covariances alone (no sampling, independent of the Monte Carlo):

* ``vis h`` - hours the asteroid is brighter than V_lim before the flyby
  (the 6 h criterion), ``budget`` - m/s left for TCMs (dV budget - nominal
  dV1 + dV2 - retargeting);
* ``ast 3s`` - B-plane 3-sigma semi-major axis (km) of the asteroid's
  post-campaign a priori, ``sc 3s`` - of the spacecraft's deviation at the
  flyby without any TCM (initial errors and both nominal manoeuvres'
  execution errors);
* ``DSN gain`` - ratio of the spacecraft's B-plane 3-sigma *knowledge* at
  the end of deep-space navigation without and with its planet / Sun
  observations (1 = the observations teach nothing; TCM1 can then only
  correct what the estimator knows, which is nothing); ``inner`` - share of
  the deep-space planet observations that are of Mercury, Venus or Mars
  (the outer planets at 4-30 au give ~40,000 km per angle at the study's
  0.0033 deg 1-sigma; the study expects "thousands of km" from planets);
* ``dv3s first/last`` - m/s a TCM2 needs to cancel the 3-sigma B-plane
  deviation (spacecraft and asteroid a priori together) at the first and
  the last TCM2 candidate: when the first exceeds the budget, no timing of
  TCM2 keeps the tail of the runs within budget - the case's over-budget
  share is set by visibility, not by the guidance logic;
* ``rel before/first`` - the B-plane 3-sigma relative estimation error (km;
  the estimator's knowledge of the flyby miss, spacecraft and asteroid
  together, no TCM) just before and just after the first asteroid
  observation: the fall at detection the study reports;
* the Monte Carlo's two-TCM and one-TCM 3-sigma (km), their ratio and the
  share of runs over the budget.

Then the one-TCM/two-TCM ratio by visibility class and the count of
accurate cases split by whether the budget can hold at the first TCM2.

    python -m neoflyby.diagnostics.navigation_cases --results results [--only "2001 SQ3"]

Frames: B-plane of the nominal relative velocity at the flyby; km, m/s,
hours; times TDB.
"""

from __future__ import annotations

import numpy as np

from ..artifacts import locate
from . import missing, parser
from ..io import read_parquet
from ..navigation import stage as ns
from ..navigation.knowledge import bplane_sma3 as _sma3, covariance_at, detection_fall


NEEDS = ("navigation_baseline", "ground_campaign", "impulsive_ephemeris", "ephemerides", "catalog")   # registry


def visible_cases(results, pn: dict, values, only=None):
    """The visible analysed cases of a finished run's navigation Monte Carlo, one at a time: yields (key, r, c,
    block, post) with the case key (designation, ca_tdb_jd, lpoint, case), ``r`` the case's Monte Carlo
    ``values`` pivoted by strategy, ``c`` its analysed-case row with the asteroid's H and G, ``block`` its
    ephemeris block and ``post`` its post-campaign entry - the inputs of ``navigation.stage.case_model``.
    ``only``: designations to keep (None: all)."""
    need = [locate(results, n) for n in NEEDS]
    mcr = read_parquet(need[0])
    vis = mcr[mcr["visible"].astype(bool)]
    if only:
        vis = vis[vis["designation"].isin(only)]
    post = ns.post_from_table(read_parquet(need[1]))
    cases = ns.analysed_cases(read_parquet(need[2]), pn)
    eph = read_parquet(need[3])
    eph = eph[eph["designation"].isin(set(vis["designation"]))]
    groups = dict(tuple(eph.groupby(["designation", "ca_tdb_jd"], sort=False)))
    cat = read_parquet(need[4]).drop_duplicates("designation").set_index("designation")
    piv = vis.pivot_table(index=ns.CASE_KEY, columns="strategy", values=list(values))
    for key, r in piv.iterrows():
        des, ca, lp, case = key
        c = cases[(cases["designation"] == des) & (cases["ca_tdb_jd"] == ca) & (cases["lpoint"] == lp)
                  & (cases["case"] == case)].iloc[0].copy()
        k = cat.loc[des]
        c["H"], c["G"] = float(k["H"]), float(k["G"])
        yield key, r, c, groups[(des, ca)], post[(des, ca, lp)]


def case_facts(model) -> dict:
    """Covariance facts of one case's :class:`neoflyby.navigation.montecarlo.Model` (see the module docstring)."""
    s = model.s
    end1 = int(s.end1_idx)

    def run(observe: bool, k_to: int):
        return covariance_at(model, k_to, observe)

    kf = model.kf
    P_f = run(False, kf)
    C_f = model.C[kf]
    out = {"ast3": _sma3(C_f[:, 6:], P_f[6:, 6:]), "sc3": _sma3(C_f[:, :6], P_f[:6, :6])}
    planets = (s.obs_idx <= end1) & ~np.isin(s.kind, ["sun", "asteroid", "doppler"])
    out["inner"] = float(np.isin(s.kind[planets], ["mercury", "venus", "mars"]).mean()) if planets.any() else np.nan
    if end1 > 0:
        P_no, P_ds = run(False, end1), run(True, end1)
        Csc = model.C[end1][:, :6]
        out["dsn_gain"] = _sma3(Csc, P_no[:6, :6]) / max(_sma3(Csc, P_ds[:6, :6]), 1e-300)
    else:
        out["dsn_gain"] = np.nan
    # the B-plane 3-sigma relative estimation error (knowledge of the flyby miss, spacecraft and asteroid
    # together) just before and just after the first asteroid observation (02 section 5: it falls at detection)
    out["rel_before"], out["rel_first"] = detection_fall(model)
    out["b3"] = B3 = _sma3(C_f, P_f)  # the no-TCM truth's B-plane 3-sigma (spacecraft and asteroid together)
    for tag, idx in (("first", s.tcm2_idx[:1]), ("last", s.tcm2_idx[-1:])):
        if idx.size:
            g = np.linalg.svd(model.Gpinv[int(idx[0])], compute_uv=False)[0]  # worst direction, km/s per km
            out[f"dv3_{tag}"] = B3 * g * 1e3
        else:
            out[f"dv3_{tag}"] = np.nan
    return out


def main(argv=None) -> int:
    import pandas as pd
    import yaml

    ap = parser(__doc__)
    ap.add_argument("--only", nargs="*", default=None, help="designations to diagnose (default: every visible case)")
    a = ap.parse_args(argv)
    if missing("navigation_cases", [locate(a.results, n) for n in NEEDS], "navigation"):
        return 2
    pn = yaml.safe_load(a.config.read_text())["navigation"]
    print(f"{'asteroid':22s} {'LP':2s} {'case':6s} {'vis h':>6s} {'budget':>6s} {'ast 3s':>9s} {'sc 3s':>8s} "
          f"{'DSN gain':>8s} {'inner':>5s} {'dv3s first':>10s} {'dv3s last':>10s} {'rel before':>10s} {'rel first':>9s} "
          f"{'2TCM 3s':>8s} {'1TCM 3s':>8s} {'ratio':>6s} {'over 2TCM':>9s}")
    rows = []
    for key, r, c, block, post in visible_cases(a.results, pn, ["bplane_sma_3sigma_km", "over_budget_share"],
                                                a.only):
        des, ca, lp, case = key
        ref, s, model = ns.case_model(c, block, post, pn, pn["vlim"])
        f = case_facts(model)
        budget = ref.tcm_budget_ms(pn["dv_budget_ms"], c["dv_total_ms"])
        two, one = r[("bplane_sma_3sigma_km", "two_tcm")], r[("bplane_sma_3sigma_km", "one_tcm")]
        over = r[("over_budget_share", "two_tcm")]
        rows.append({"designation": des, "lpoint": lp, "case": case, "visible_h": s.visible_h, "budget_ms": budget,
                     **f, "two": two, "one": one, "over": over})
        print(f"{des:22s} {lp:2s} {case:6s} {s.visible_h:6.1f} {budget:6.1f} {f['ast3']:9.0f} {f['sc3']:8.0f} "
              f"{f['dsn_gain']:8.2f} {f['inner']:5.2f} {f['dv3_first']:10.1f} {f['dv3_last']:10.1f} {f['rel_before']:10.0f} "
              f"{f['rel_first']:9.0f} {two:8.1f} {one:8.1f} "
              f"{one / two:6.2f} {over:9.2f}")
    if not rows:
        print("no visible case")
        return 0
    d = pd.DataFrame(rows)
    d["ratio"] = d["one"] / d["two"]
    d["fits"] = d["dv3_first"] <= d["budget_ms"]
    print()
    for lo, hi in ((6, 24), (24, 48), (48, 1e9)):
        m = (d["visible_h"] > lo) & (d["visible_h"] <= hi)
        if m.any():
            print(f"visible {lo:g}-{hi:g} h: {int(m.sum())} cases, one/two-TCM 3-sigma ratio median "
                  f"{d.loc[m, 'ratio'].median():.2f} (min {d.loc[m, 'ratio'].min():.2f}, max "
                  f"{d.loc[m, 'ratio'].max():.2f}), deep-space navigation gain median {d.loc[m, 'dsn_gain'].median():.2f}")
    fall = (d["rel_before"] / d["rel_first"]).dropna()
    if len(fall):
        print(f"relative estimation error at the first asteroid observation: falls by a factor median "
              f"{fall.median():.1f} (p10 {fall.quantile(0.1):.1f}, p90 {fall.quantile(0.9):.1f}) over {len(fall)} cases; "
              f"{int((fall >= 10).sum())} fall 10x or more")
    inner = d["inner"] > 0.5
    print(f"deep-space navigation gain median {d.loc[inner, 'dsn_gain'].median():.2f} in the {int(inner.sum())} cases "
          f"observing mostly Mercury/Venus/Mars, {d.loc[~inner, 'dsn_gain'].median():.2f} in the {int((~inner).sum())} "
          f"observing mostly the outer planets")
    acc = d["two"] < pn["accurate_km"]
    print(f"accurate (two-TCM 3-sigma < {pn['accurate_km']:g} km): {int(acc.sum())} of {len(d)} cases; of them "
          f"{int((acc & d['fits']).sum())} where a 3-sigma TCM2 at the first candidate fits the budget, "
          f"{int((acc & ~d['fits']).sum())} where it cannot (their runs over budget: median "
          f"{d.loc[acc & ~d['fits'], 'over'].median() if (acc & ~d['fits']).any() else float('nan'):.2f})")
    fit, nofit = d.loc[d["fits"], "over"], d.loc[~d["fits"], "over"]
    print(f"over-budget share of the two-TCM runs: median {fit.median() if len(fit) else float('nan'):.2f} in the "
          f"{len(fit)} cases where the first TCM2 fits, {nofit.median() if len(nofit) else float('nan'):.2f} in the "
          f"{len(nofit)} where it cannot")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
