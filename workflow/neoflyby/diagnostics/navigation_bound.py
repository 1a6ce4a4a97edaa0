"""Per analysed case: the smallest TCM2 physics allows, against the dV left, and the one-TCM timing under two
readings of study 02 (sections 4.1-4.2.1; issue 33).

**The bound.** Whatever the guidance does, the deviation from the nominal B-plane point that a correction after
the asteroid is seen must remove is at least what the deep-space navigation phase does not know: after a TCM1
that cancels the estimated deviation (executed perfectly - leaving the execution error out keeps this a lower
bound), the true deviation is the estimation error, with covariance P(t_det), the estimator's covariance at the
moment of detection with every Sun/planet observation of phase 1 processed (the asteroid's a priori included:
nothing before detection observes it). Its B-plane 3-sigma semi-major axis a3 (km) along e_maj must be removed by
a TCM at or after detection. The smallest such TCM is at detection itself (later the time to go is shorter):

- ``dv_straight`` = a3 / (t_flyby - t_det): the deviation over the time to go (straight-line motion, an
  estimate that needs no model);
- ``dv_cancel`` = a3 |G^+(t_det) e_maj|, the exact linear value from the case's state transition matrices
  (G = dB/dv of a burn at t_det, the stage's reference trajectory);
- ``dv_accurate`` = (a3 - accurate_km) |G^+(t_det) e_maj|: to bring the 3-sigma tail inside the accuracy
  threshold (100 km) rather than to zero.

Against ``dv_left`` = dV budget - nominal dV - retargeting (m/s; before any TCM1): a case whose ``dv_accurate``
exceeds it cannot be made accurate within budget by any timing or strategy (the TCM1 it needs only adds to the
total). This uses the stage's linear model and covariances (``navigation.stage.case_model``), not its Monte
Carlo: a bound from the same model, not an independent model.

**The readings** (``--readings``): the stage puts the first TCM2 candidate 12 h after detection (study 02:
"considered every 12 hours after asteroid detection"), when 23 asteroid observations are processed. The other
reading puts it at detection itself, before any asteroid observation (``navigation.tcm2_first_at_detection``):
a single TCM that cannot wait then fires with the deep-space knowledge only, and its 3-sigma equals the
no-relative-navigation one - as in the study's per-case tables (issue 33). The one-TCM and two-TCM strategies
are simulated under that reading (the stage's Monte Carlo, ``--runs`` runs per case) and the one/two-TCM
3-sigma ratio is reported under both readings (the default reading from the run's own artifact).

    python -m neoflyby.diagnostics.navigation_bound --results RUN/results [--config CFG] [--readings] [--runs N]
        [--out FILE.csv]

Frames: B-plane of the nominal relative velocity at the flyby; km, m/s, hours; times TDB.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from . import missing, parser
from ..config import load_config
from ..navigation import montecarlo as mc, stage as ns
from ..seeds import derive
from ..navigation.knowledge import covariance_at
from .navigation_cases import NEEDS, visible_cases


def _major(C, P):
    """3-sigma semi-major axis (km) and its unit direction of the B-plane covariance C P C^T."""
    B = C @ P @ C.T
    w, V = np.linalg.eigh(0.5 * (B + B.T))
    return 3.0 * float(np.sqrt(max(w[-1], 0.0))), V[:, -1]


def knowledge_at(model, k_to: int) -> np.ndarray:
    """Estimator covariance (12 x 12) at grid index ``k_to`` with every scheduled observation up to it processed
    (:func:`neoflyby.navigation.knowledge.covariance_at`); no TCM."""
    return covariance_at(model, k_to, True)


def tcm2_bound(model, accurate_km: float) -> dict:
    """The bound of the module docstring for one case's :class:`neoflyby.navigation.montecarlo.Model`."""
    ref, s = model.ref, model.s
    det = int(min(s.det_idx, model.kf))
    P = knowledge_at(model, det)
    a3, e = _major(model.C[det], P)
    ttg_s = float(ref.tf - ref.times_s[det])
    g = float(np.linalg.norm(model.Gpinv[det] @ e)) if ttg_s > 0 else np.inf   # km/s per km
    return {"a3_at_detection_km": a3, "time_to_go_h": ttg_s / 3600.0,
            "dv_straight_ms": a3 / ttg_s * 1e3 if ttg_s > 0 else np.inf,
            "dv_cancel_ms": a3 * g * 1e3, "dv_accurate_ms": max(a3 - accurate_km, 0.0) * g * 1e3}


def main(argv=None) -> int:
    ap = parser(__doc__)
    ap.add_argument("--readings", action="store_true", help="also simulate one and two TCMs with the first TCM2 "
                                                            "candidate at detection")
    ap.add_argument("--runs", type=int, default=None, help="Monte Carlo runs per case (default: the config's)")
    ap.add_argument("--out", default=None, help="write the table as CSV here")
    a = ap.parse_args(argv)
    if missing("navigation_bound", [a.results / x / y for x, y in NEEDS], "navigation"):
        return 2
    pn = load_config(a.config)["navigation"]
    runs = int(a.runs or pn["runs"])
    pn_det = dict(pn, tcm2_first_at_detection=True)
    rows = []
    for key, r, c, block, post in visible_cases(
            a.results, pn, ["bplane_sma_3sigma_km", "over_budget_share", "tcm1_dv_median_ms"]):
        des, ca, lp, case = key
        cache: dict = {}
        ref, s, model = ns.case_model(c, block, post, pn, pn["vlim"], cache=cache)
        left = ref.tcm_budget_ms(pn["dv_budget_ms"], c["dv_total_ms"])
        row = {"designation": des, "lpoint": lp, "case": case, "visible_h": s.visible_h, "dv_left_ms": left,
               **tcm2_bound(model, pn["accurate_km"]),
               "two_tcm_3s_km": r[("bplane_sma_3sigma_km", "two_tcm")],
               "one_tcm_3s_km": r[("bplane_sma_3sigma_km", "one_tcm")],
               "no_relnav_3s_km": r[("bplane_sma_3sigma_km", "no_relnav")],
               "no_tcm_3s_km": r[("bplane_sma_3sigma_km", "no_tcm")],
               "two_tcm_over_budget": r[("over_budget_share", "two_tcm")],
               "two_tcm_tcm1_median_ms": r[("tcm1_dv_median_ms", "two_tcm")]}
        row["possible_within_budget"] = bool(row["dv_accurate_ms"] <= left)
        if a.readings:
            _, _, model_d = ns.case_model(c, block, post, pn_det, pn["vlim"], cache=cache)
            for st in ("one_tcm", "two_tcm"):
                o = mc.simulate(model_d, st, runs, derive(pn["seed"], "tcm2_at_detection", des, ca, lp, case, st),
                                left * 1e-3)
                sm = mc.summarize(o)
                row[f"{st}_3s_at_det_km"] = sm["bplane_sma_3sigma_km"]
                row[f"{st}_over_budget_at_det"] = sm["over_budget_share"]
        rows.append(row)
        print(f"{des:22s} {lp} {case:6s} vis {s.visible_h:6.1f} h  a3 {row['a3_at_detection_km']:9.0f} km  "
              f"TCM2 >= {row['dv_accurate_ms']:9.1f} m/s (straight {row['dv_straight_ms']:9.1f})  left {left:5.1f}"
              + (f"  one/two at det {row['one_tcm_3s_at_det_km']:9.1f}/{row['two_tcm_3s_at_det_km']:7.1f} km"
                 if a.readings else ""), flush=True)
    d = pd.DataFrame(rows)
    if not len(d):
        print("no visible case")
        return 0
    if a.out:
        d.to_csv(a.out, index=False)
    print()
    imp = ~d["possible_within_budget"]
    acc = d["two_tcm_3s_km"] < pn["accurate_km"]
    print(f"{len(d)} visible cases; {int(imp.sum())} cannot be made accurate within budget by any timing "
          f"(TCM2 at detection needs more than the dV left); the Monte Carlo calls {int((acc & imp).sum())} of them "
          f"accurate (two-TCM 3-sigma < {pn['accurate_km']:g} km, over budget in a median "
          f"{d.loc[acc & imp, 'two_tcm_over_budget'].median() if (acc & imp).any() else float('nan'):.0%} of runs)")
    r1 = (d["one_tcm_3s_km"] / d["two_tcm_3s_km"]).median()
    print(f"one/two-TCM 3-sigma ratio, default reading (first TCM2 12 h after detection): median {r1:.2f}")
    if a.readings:
        r2 = (d["one_tcm_3s_at_det_km"] / d["two_tcm_3s_at_det_km"]).median()
        eq = (d["one_tcm_3s_at_det_km"] / d["no_relnav_3s_km"] - 1).abs()
        # two 3-sigma estimates from independent samples of N runs each scatter by about sqrt(2) / sqrt(2 N)
        tol = 3.0 / np.sqrt(runs)
        print(f"one/two-TCM 3-sigma ratio, first TCM2 at detection: median {r2:.2f}; one-TCM within {100 * tol:.1f} % "
              f"(three times the sampling scatter of two {runs}-run 3-sigma estimates) of the no-relative-navigation "
              f"3-sigma in {int((eq < tol).sum())} of {len(d)} cases ({int((eq[d['visible_h'] < 24] < tol).sum())} of "
              f"the {int((d['visible_h'] < 24).sum())} visible for less than 24 h)")
        mixed = (d["one_tcm_3s_at_det_km"] / d["two_tcm_3s_km"]).median()
        print(f"one-TCM at detection over the default reading's two-TCM: median {mixed:.1f}; in the "
              f"{int(d['possible_within_budget'].sum())} cases the bound allows within budget: default "
              f"{(d['one_tcm_3s_km'] / d['two_tcm_3s_km'])[d['possible_within_budget']].median():.2f}, at detection "
              f"{(d['one_tcm_3s_at_det_km'] / d['two_tcm_3s_at_det_km'])[d['possible_within_budget']].median():.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
