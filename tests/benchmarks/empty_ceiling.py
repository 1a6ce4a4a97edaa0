"""Today's CR3BP stage on the candidates a finished run searched and found nothing for (issue 33, the
``design_levels`` early return).

    python tests/benchmarks/empty_ceiling.py RUN_DIR [--config config/config.yaml] [--limit N] [--save ROWS.parquet]

RUN_DIR is a finished run (``results/impulsive/cr3bp_search.parquet``, ``results/cr3bp/departures.parquet``,
``results/ingest/ephemerides.parquet``). Its candidates whose every TOF level reads ``stage.NOT_CONVERGED``
("no converged trajectory below the search ceiling": searched, not screened) are searched again by
``neoflyby.impulsive.stage.design_cr3bp`` with the configuration's search settings (the run's own
``config/config.yaml`` unless ``--config``) and today's code, and every row that is feasible now is printed
(dV m/s, TOF days, TOF level). Until the fix, ``design_levels`` returned
every level empty when the ceiling's pool was empty even if a level's own grid ranking had converged; this
counts what that cost a run. It re-runs the stage's own search: a consistency check, not an independent one.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path


HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import design_quality as dq  # noqa: E402  (the run's search inputs, the stage rerun, the key columns)


def main(argv=None) -> int:
    from neoflyby.impulsive import stage

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run", type=Path, help="a finished run's directory")
    ap.add_argument("--config", type=Path, default=None,
                    help="the configuration whose search settings are used (default: the run's config/config.yaml)")
    ap.add_argument("--limit", type=int, default=0, help="at most this many candidates (0: all)")
    ap.add_argument("--save", type=Path, default=None, help="write today's rows (every TOF level) to this Parquet")
    a = ap.parse_args(argv)
    if a.limit < 0:
        ap.error(f"--limit {a.limit}: expected 0 (all) or a positive count")
    import neoflyby
    print(f"code: {Path(neoflyby.__file__).resolve().parent}", flush=True)
    try:
        cfg = dq.run_config(a.run, a.config)
        rows, dep, eph = dq.run_search_inputs(a.run)
    except dq.InputError as e:
        print(f"empty_ceiling.py: {a.run} is not a finished run: {e}", file=sys.stderr)
        return 2
    key = dq.KEY
    empty = rows.groupby(key, sort=False)["reason"].agg(lambda r: bool((r.astype(str) == stage.NOT_CONVERGED).all()))
    cands = empty[empty].reset_index()[key]
    if a.limit:
        cands = cands.iloc[:a.limit]
    print(f"{len(cands)} of {rows[key].drop_duplicates().shape[0]} candidates of {a.run} were searched and found "
          f"nothing at any TOF level; searching them again", flush=True)
    now, cpu = dq.search_again(cands, dep, eph, cfg)
    print(f"the stage's search: {cpu:.0f} s of CPU for {len(cands)} candidates")
    if a.save is not None:
        now.to_parquet(a.save)
    ok = now[now["feasible"].astype(bool)]
    print(f"{ok[key].drop_duplicates().shape[0]} candidates now have a design at some TOF level "
          f"({len(ok)} rows of {len(now)})")
    for _, r in ok.sort_values(key + ["tof_level_days"]).iterrows():
        print(f"  {r['designation']:28s} {r['lpoint']} dep {int(r['departure_index']):2d}  level "
              f"{r['tof_level_days']:5.0f} d  dV {r['dv_total_ms']:7.2f} m/s  TOF {r['tof_days']:6.1f} d  "
              f"source {r['source']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
