"""Rules `montecarlo_batch` / `nav_scenarios_batch`: Monte Carlo of navigation and guidance for a batch of
(asteroid encounter, L-point) groups; baseline strategies or the sensitivity scenarios of 02."""
import pandas as pd

from neoflyby.io import provenance, read_meta, read_parquet, write_parquet
from neoflyby.navigation import stage as ns
from neoflyby.rowmemo import RowMemo
from neoflyby.runlog import rule_logging

sm = snakemake  # noqa: F821
p = dict(sm.params.settings)
mode = sm.params.mode
with rule_logging(sm.log[0], f"{mode} batch {sm.params.batch}") as log:
    imp = read_parquet(sm.input.impulsive)
    cases = ns.analysed_cases(imp, p) if len(imp) else imp
    cases = ns.groups_of_batch(cases, sm.params.n_batches, sm.params.batch) if len(cases) else cases
    ground = read_parquet(sm.input.ground)
    post = ns.post_from_table(ground)
    cat = read_parquet(sm.input.catalog)
    eph = read_parquet(sm.input.ephemerides)
    eph = eph[eph["designation"].isin(set(cases["designation"]))] if len(cases) else eph.iloc[:0]
    log.info("read %d cases in batch %d/%d", len(cases), sm.params.batch, sm.params.n_batches)
    frames = []
    memo = RowMemo(sm.params.memo_dir or None, f"navigation_{mode}", ns.memo_settings(p), code=[ns.__file__])
    if len(cases) and mode == "baseline":
        out = ns.montecarlo_rows(cases, post, eph, cat, p, p["strategies"], p["runs"], p["vlim"], p["dv_budget_ms"],
                                 p["seed"], memo=memo)
        frames.append(out)
    elif len(cases):
        sc = p["scenarios"]
        runs = sc["runs"]
        todo = [(f"vlim{v:g}", v, p["dv_budget_ms"], None) for v in sc["vlim"]]
        todo += [(f"dv{b:g}", p["vlim"], b, None) for b in sc["dv_budget_ms"]]
        todo += [("doppler", p["vlim"], p["dv_budget_ms"], sc["doppler_days"])]
        references = {}  # each case's reference trajectory and flyby covariance, built once over the scenarios
        for name, vlim, budget, dop in todo:
            rows = ns.montecarlo_rows(cases, post, eph, cat, p, ["two_tcm"], runs, vlim, budget, p["seed"], dop,
                                      label=name, cache=references, memo=memo)
            oc = ns.outcome(rows, ground, p["accurate_km"], p["large_apriori_km"], p["max_over_budget_share"])
            oc.insert(0, "scenario", name)
            frames.append(oc)
            log.info("%s: outcomes %s", name, oc["outcome"].value_counts().to_dict())
    out = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(
        columns=ns.BASELINE_EMPTY_COLS if mode == "baseline" else ns.SCENARIO_EMPTY_COLS)
    log.info(memo.summary())
    if mode == "baseline" and len(out):
        for (st,), g in out[out["visible"].astype(bool)].groupby(["strategy"]):
            log.info("%s: median B-plane 3-sigma semi-major %.0f km over %d cases", st,
                     g["bplane_sma_3sigma_km"].median(), len(g))
    write_parquet(out, sm.output[0], provenance(f"navigation_{mode}", p, {
        "impulsive_ephemeris": read_meta(sm.input.impulsive).get("config_sha256"),
        "ground_campaign": read_meta(sm.input.ground).get("config_sha256")},
        counts={"rows": len(out), **memo.counts()}, batch=sm.params.batch, n_batches=sm.params.n_batches))
    log.info("wrote %s", sm.output[0])
