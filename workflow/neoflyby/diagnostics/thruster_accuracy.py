"""The dV budget a less accurate thruster needs (issue 33, 02 Table 2 and section 5.3: with a 5 % (3-sigma)
magnitude accuracy instead of the baseline's 1 %, "a larger dV should be allocated for TCMs").

For each thruster magnitude accuracy (``navigation.dv_magnitude_pct``, % 3-sigma, applied to every manoeuvre:
the nominal ones and the TCMs, 02 Eq. 9) and each mission dV budget, this reruns the stage's two-TCM Monte
Carlo (``neoflyby.navigation.stage.montecarlo_rows``: the same linear model, cases and settings as the run's
navigation rules, the run's settings from the provenance of ``navigation/montecarlo.parquet``) and counts the
accurate (asteroid, L-point) pairs by the study's criterion (B-plane 3-sigma semi-major axis below
``accurate_km``), budget-respecting in brackets (over-budget share at most ``max_over_budget_share``). Each
(accuracy, budget) uses the seeds of the stage's sensitivity scenario of it (``Scenario.sensitivity``: label
``vlim<V>`` at the run's accuracy and budget, ``dv<B>`` at the run's accuracy, ``thruster<P>_dv<B>``
otherwise, whose runs draw the errors of ``vlim<V>``),
so at the scenarios' run count the rows are those of the run's ``nav_scenarios`` rules where the run has that
scenario (``navigation.scenarios.thruster_pct``), and other accuracies and budgets extend them. The last line
gives the smallest budget at which each accuracy reaches the baseline's count.

It reruns the stage's own model: a measurement of a study result with the pipeline (consistency), not an
independent check.

    python -m neoflyby.diagnostics.thruster_accuracy --results RUN/results [--pct 1 5] \\
        [--budgets 80 90 100 110 120] [--runs 1000]

Units: % (3-sigma), m/s, km.
"""

from __future__ import annotations

import sys
import time

import numpy as np

from ..navigation import stage as ns
from . import nav_inputs, parser
from .tcm1_threshold import counts


def main(argv=None) -> int:
    ap = parser(__doc__)
    ap.add_argument("--pct", type=float, nargs="+", default=[1.0, 5.0], help="magnitude accuracies, %% 3-sigma")
    ap.add_argument("--budgets", type=float, nargs="+", default=[80.0, 90.0, 100.0, 110.0, 120.0], help="m/s")
    ap.add_argument("--runs", type=int, default=None, help="runs per case (default: the scenarios' run count)")
    a = ap.parse_args(argv)
    inp = nav_inputs.load(a.results, "thruster_accuracy")
    if inp is None:
        return 2
    p, _, cases, post, cat, eph = inp
    acc, share = float(p["accurate_km"]), float(p["max_over_budget_share"])
    runs = int(a.runs or p["scenarios"]["runs"])
    print(f"{len(cases)} analysed cases, {runs} runs per case, two TCMs, V_lim {p['vlim']:g}; run's accuracy "
          f"{p['dv_magnitude_pct']:g} %, budget {p['dv_budget_ms']:g} m/s")
    cache, table = {}, {}
    print(f"{'accuracy %':>10} {'budget':>7} {'accurate (in budget)':>21} {'median 3s km':>13} {'TCM1+2 median':>14} s")
    for pct in a.pct:
        own = pct == float(p["dv_magnitude_pct"])
        for b in a.budgets:
            # the labels (and so the seeds) of the stage's sensitivity scenarios (Scenario.sensitivity)
            label = (f"vlim{p['vlim']:g}" if b == float(p["dv_budget_ms"]) else f"dv{b:g}") if own \
                else f"thruster{pct:g}_dv{b:g}"
            t0 = time.perf_counter()
            sc = ns.Scenario(("two_tcm",), runs, p["vlim"], b, p["seed"], label=label,
                             dv_magnitude_pct=None if own else pct, draws=None if own else f"vlim{p['vlim']:g}")
            rows = ns.montecarlo_rows(cases, post, eph, cat, p, sc, cache=cache)
            n_a, n_b = counts(rows, acc, share)
            vis = rows[rows["visible"].astype(bool)]
            table[(pct, b)] = (n_a, n_b)
            tcm = float((vis["tcm1_dv_median_ms"] + vis["tcm2_dv_median_ms"]).median()) if len(vis) else np.nan
            print(f"{pct:10g} {b:7g} {f'{n_a} ({n_b})':>21} {vis['bplane_sma_3sigma_km'].median():13.1f} "
                  f"{tcm:14.2f} {time.perf_counter() - t0:.0f}", flush=True)
    base = table.get((float(p["dv_magnitude_pct"]), float(p["dv_budget_ms"])))
    if base is not None:
        for pct in a.pct:
            for i, what in ((0, "accurate pairs (study's criterion)"), (1, "budget-respecting accurate pairs")):
                need = [b for b in a.budgets if table[(pct, b)][i] >= base[i]]
                print(f"accuracy {pct:g} %: the baseline's {base[i]} {what} reached at "
                      + (f"{min(need):g} m/s" if need else f"no budget up to {max(a.budgets):g} m/s"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
