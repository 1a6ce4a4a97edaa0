"""Benchmark: the mass stage's two long rules (``mass_estimates``, ``mass_sensitivity``) on a finished run's
reference tour, as the rules run them (same settings, seeds, threads).

Prints the wall and CPU time of each (CPU of this process and of the worker processes it forked).
``--n-nodes N`` overrides ``mass.flyby.fit.n_nodes`` (0 propagates every test mass: the fits before the model
ranges were interpolated in GM); ``--out DIR`` writes ``DIR/mass/estimates.parquet`` and ``summary.parquet``
(and ``sensitivity.parquet``), the run's layout, so two settings or code versions can be compared with
``neoflyby diff DIR_A DIR_B`` (or against the run itself). ``--only estimates`` skips the Monte Carlo (the fits
then read the run's own ``mass/sensitivity.parquet``). A small fit is run before the clock starts, so
compilation is not timed.

    python tests/benchmarks/bench_mass.py --results results [--threads 2] [--n-nodes 0] [--only estimates] [--out DIR]
"""

from __future__ import annotations

import argparse
import logging
import resource
import time
from pathlib import Path

import yaml


def cpu_s() -> float:
    """CPU seconds (user + system) of this process and of its finished child processes (the pmap workers)."""
    return sum(r.ru_utime + r.ru_stime for r in (resource.getrusage(resource.RUSAGE_SELF),
                                                 resource.getrusage(resource.RUSAGE_CHILDREN)))


def reference_geometry(results: Path):
    """The reference tour's flyby geometry (``tours.members.geometry``) of a finished run, as the mass rules
    read it from ``tours/sequences``, ``tours/reference_tour`` and ``tours/catalog``."""
    from neoflyby.io import read_meta, read_parquet
    from neoflyby.tours import members

    tour = members.reference(read_parquet(results / "tours" / "sequences.parquet"),
                             read_meta(results / "tours" / "reference_tour.parquet")["facts"])
    return members.geometry(tour, read_parquet(results / "tours" / "catalog.parquet"))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--results", type=Path, default=Path("results"))
    ap.add_argument("--config", type=Path, default=Path("config/config.yaml"))
    ap.add_argument("--threads", type=int, default=None, help="default: resources.background_threads, as the mass rules")
    ap.add_argument("--n-nodes", type=int, default=None)
    ap.add_argument("--only", choices=("estimates", "sensitivity"), default=None)
    ap.add_argument("--out", type=Path, default=None)
    a = ap.parse_args()
    logging.getLogger("neoflyby").setLevel(logging.WARNING)

    import numpy as np

    from neoflyby.config import validate_config
    from neoflyby.io import read_parquet, write_parquet
    from neoflyby.mass import dual_flyby as dfm
    from neoflyby.mass import stage

    cfg = validate_config(yaml.safe_load(a.config.read_text()))
    m = cfg["mass"]
    fl = dict(m["flyby"])
    fl["fit"] = dict(fl["fit"])
    if a.n_nodes is not None:
        fl["fit"]["n_nodes"] = a.n_nodes
    threads = a.threads or cfg["resources"]["background_threads"]
    R = a.results
    geo = reference_geometry(R)
    g = geo.iloc[0]
    dfm.estimate(dfm.Flyby(g.r_km, g.v_ast_kms, g.v_sc_kms, 1.0, 1e9), 1.0, dfm.Window(3600.0, 3600.0, 600.0),
                 dfm.FitGrid(n_coarse=5, n_fine=3, n_refine=1), np.random.default_rng(0), 1)   # compile
    out = a.out / "mass" if a.out else None
    if out:
        out.mkdir(parents=True, exist_ok=True)
    if a.only != "estimates":
        t0, c0 = time.perf_counter(), cpu_s()
        runs, sens = stage.sensitivity_tables(geo, fl, m["sensitivity"], m["seed"], threads)
        print(f"mass_sensitivity: {len(runs)} runs ({len(sens)} asteroid x mass): "
              f"{time.perf_counter() - t0:.1f} s wall, {cpu_s() - c0:.1f} s CPU ({threads} threads)")
        if a.out:
            write_parquet(sens, out / "sensitivity.parquet", {"artifact": "mass_sensitivity"})
    else:
        sens = read_parquet(R / "mass" / "sensitivity.parquet")
    if a.only != "sensitivity":
        t0, c0 = time.perf_counter(), cpu_s()
        est, summ = stage.estimate_tables(geo, read_parquet(R / "mass" / "lidar.parquet"), sens, fl, m["seed"],
                                          threads)
        print(f"mass_estimates (n_nodes {fl['fit']['n_nodes']}): {len(est)} fits: "
              f"{time.perf_counter() - t0:.1f} s wall, {cpu_s() - c0:.1f} s CPU ({threads} threads); "
              f"model propagations per flyby {int(est.model_propagations.max())}, largest interpolant deviation "
              f"{est.model_dev_mm.max():.2g} mm, measurable rows {int(summ.measurable.sum())} of {len(summ)}")
        if a.out:
            write_parquet(est, out / "estimates.parquet", {"artifact": "mass_estimates"})
            write_parquet(summ, out / "summary.parquet", {"artifact": "mass_summary"})
    if out:
        print(f"wrote {out}")


if __name__ == "__main__":
    main()
