"""``neoflyby target``: a named asteroid from its orbit-service answer to designed, refined and navigated
flybys from Sun-EMB L1/L2 (issue 34).

The command writes a configuration overlay of the main configuration for the named objects only (written
into the results directory with its provenance) and runs the same Snakemake workflow as every run on it; there
is no second code path. The overlay:

* ``catalog.sbdb_objects`` / ``catalog.sbdb_answer_files``: the run's catalogue is the objects' JPL SBDB orbit
  solutions (``neoflyby.ingest.named``), from recorded answer files (offline) or from the service through
  astroquery (cached and checksum-verified in the run's ``resources/cache``);
* ``window``: the given one, by default from today (UTC) to ten years ahead; it must lie inside DE421;
* ``halo.lpoints``: the L-points asked for;
* ``covariances.source: sbdb`` with ``fallback_modelled: true``: the a priori covariance is the service's own
  solution mapped to each encounter (02 Eq. 5); an answer without covariance gets the modelled one from its
  observation count, arc and RMS, and the options table says which;
* ``scope.tours`` / ``scope.mass`` false: study 03's stages (a tour census of the whole catalogue, flyby mass)
  are not part of a target run;
* ``impulsive.reach.enabled`` false: no reach screen - its clouds (about 8 s per departure point, 205 s of
  the critical path for 2024 YR4 from both L-points) cost more than searching the few candidates it would
  skip (4 of 27 there), and without it no candidate goes unsearched;
* the shard counts of the sharded stages set to the cores (one object has a few dozen rows).

The survey's size cut (``targets.h_max``) does not apply to a named object (``neoflyby.ingest.stage.
select_targets``); its diameter is stated with the albedo it assumes. Every other limit of the configuration
(dV budget, TOF limit, Monte Carlo counts) is the main configuration's.

The run stops with one message naming what to do when the object has no Earth approach in the window
(after the ingest), or no candidate near the manifolds (after the prune, with the closest geometry), and says
so when no candidate converges within the budget (with the cheapest design above it, if any).

Times are UTC dates on the command line, TDB Julian dates in the artifacts.
"""

from __future__ import annotations

import datetime as _dt
import json
import math
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import yaml

from . import artifacts
from .artifacts import locate
from .config import ConfigError, DEFAULT_CONFIG, load_config, merge, validate_config
from . import timescales as ts
from .cli import TABLE_COLS, clear_stale_run_state, live_snakemake, text_table
from .constants import AU_KM
from .ephem import de421
from .flyby_catalogue import view
from .ingest import named, sbdb
from .ingest.raw_cache import LiveSourceError
from .report.browse import slug

ROOT = Path(__file__).resolve().parents[2]    # the checkout holding the Snakefile (workflow/neoflyby/target.py)


class TargetError(RuntimeError):
    """A target run that cannot go on; the message names the cause and what to do."""


def default_window(today: _dt.date | None = None, years: int = 10) -> tuple[str, str]:
    """From ``today`` (UTC) to ``years`` years ahead, ISO dates (29 February maps to 28 February)."""
    d = today or _dt.datetime.now(_dt.timezone.utc).date()
    try:
        end = d.replace(year=d.year + years)
    except ValueError:
        end = d.replace(year=d.year + years, day=28)
    return d.isoformat(), end.isoformat()


def check_window(start: str, end: str) -> None:
    """Both dates parse, start < end, and both lie inside DE421 (TargetError naming the coverage)."""
    try:
        a, b = (float(x) for x in ts.utc_to_tdb_jd([start, end]))
    except Exception as exc:  # noqa: BLE001 - astropy's parse errors vary
        raise TargetError(f"--window {start} {end}: not two ISO dates (YYYY-MM-DD): {exc}") from None
    if not b > a:
        raise TargetError(f"--window {start} {end}: the end must be after the start")
    lo, hi = de421.coverage_tdb_jd()
    if a < lo or b > hi:
        lo_s, hi_s = (str(x)[:10] for x in ts.tdb_jd_to_utc_iso([lo, hi]))
        raise TargetError(f"--window {start} {end} is outside the DE421 ephemeris ({lo_s} to {hi_s}); choose "
                          f"dates inside it")


def resolve_answers(designations: list[str], answer_files: list[str], cache_dir: Path, timeout_s: float,
                    retries: int) -> list[dict]:
    """Check, before any rule runs, that every object has an answer: each answer file names one of the
    objects and each object without a file is known to the service (fetched into the run's cache, so the
    rules read it offline). Returns per object {requested, designation, file or None, solution_id}."""
    by_file = {}
    for f in answer_files:
        try:
            d, _ = sbdb.read_answer_file(f)
        except LiveSourceError as exc:
            raise TargetError(str(exc)) from None
        who = [o for o in designations if sbdb.answer_names(d, o)]
        if not who:
            raise TargetError(f"--sbdb-file {f} is the answer for {named.designation_parts(d['object'])['designation']}"
                              f", not for {' or '.join(designations)}; give the file of the object, or the "
                              f"object of the file")
        if who[0] in by_file:
            raise TargetError(f"--sbdb-file {by_file[who[0]][0]} and {f} are both answers for {who[0]}; give one "
                              f"per object")
        by_file[who[0]] = (f, d)
    out = []
    client = None
    for o in designations:
        if o in by_file:
            f, d = by_file[o]
        else:
            if client is None:
                client = sbdb.SbdbClient(cache_dir, timeout_s, retries=retries)
            try:
                d, _ = client.answer(o)
            except LiveSourceError as exc:        # the snapshot hint of the ingest's message does not apply here
                why = str(exc).split(". To run offline")[0]
                raise TargetError(f"{o!r}: {why}. Offline, give a recorded SBDB answer with --sbdb-file FILE") \
                    from None
            f = None
        parts = named.designation_parts(d["object"])
        out.append({"requested": o, "designation": parts["designation"], "file": f,
                    "solution_id": f"JPL {d['orbit'].get('orbit_id')}"})
    return out


def overlay(objects: list[dict], window: tuple[str, str], lpoints: list[str], cores: int) -> dict:
    """The configuration overlay of a target run (see the module docstring)."""
    n = max(1, int(cores))
    return {
        "catalog": {"sbdb_objects": [o["requested"] for o in objects],
                    "sbdb_answer_files": [str(Path(o["file"]).resolve()) for o in objects if o["file"]],
                    "select": [], "stride": 1},
        "window": {"start_utc": window[0], "end_utc": window[1]},
        "halo": {"lpoints": list(lpoints)},
        "covariances": {"source": "sbdb", "fallback_modelled": True},
        "scope": {"tours": False, "mass": False},
        "ingest": {"n_batches": 1},
        "impulsive": {"n_batches": n, "reach": {"enabled": False}},
        "low_thrust": {"n_batches": n},
        "navigation": {"n_batches": n},
    }


def write_run_config(results: Path, base: dict, ov: dict, provenance: dict) -> Path:
    """Write ``results/config/target_overlay.yaml`` (the overlay, with the command and time in its header),
    ``results/config/config.yaml`` (the validated merge the run reads) and ``target_provenance.json``;
    returns the merged file's path. Paths in the base configuration are made absolute (the run works in
    ``results``)."""
    cfg = merge(base, ov)
    cp = Path(cfg["data"]["catalog_path"])
    if not cp.is_absolute():
        cfg["data"]["catalog_path"] = str((ROOT / cp).resolve())
    try:
        cfg = validate_config(cfg)
    except ConfigError as exc:
        raise TargetError(f"the target overlay over the main configuration: {exc}") from None
    d = results / "config"
    d.mkdir(parents=True, exist_ok=True)
    head = (f"# neoflyby target: generated overlay of the main configuration\n"
            f"# command: {' '.join(provenance['command'])}\n# written: {provenance['written_utc']}\n")
    (d / "target_overlay.yaml").write_text(head + yaml.safe_dump(ov, sort_keys=False))
    (d / "config.yaml").write_text(yaml.safe_dump(cfg, sort_keys=False))
    (d / "target_provenance.json").write_text(json.dumps(provenance, indent=1, default=str) + "\n")
    return d / "config.yaml"


def snakemake(results: Path, cfg_file: Path, cores: int, targets: list[str], log) -> None:
    """Run the workflow in ``results`` on ``cfg_file`` up to ``targets`` (run-relative paths; none: all).

    An interrupted target run resumes with the same command: a stale lock and unfinished temporary files
    are cleared first (as ``neoflyby resume`` does) and jobs Snakemake recorded as incomplete rerun; a
    Snakemake process still working in the directory is an error."""
    base = [sys.executable, "-m", "snakemake", "--snakefile", str(ROOT / "Snakefile"), "--directory", str(results),
            "--configfile", str(cfg_file)]
    live = live_snakemake(results)
    if live:
        raise TargetError(f"a Snakemake run is still working in {results} (pid {', '.join(map(str, live))}); wait "
                          f"for it or stop it first")
    try:
        clear_stale_run_state(results, base)
    except RuntimeError as exc:
        raise TargetError(str(exc)) from None
    cmd = base + ["--cores", str(int(cores)), "--rerun-incomplete", *targets]
    with open(log, "a") as fh:
        fh.write(f"\n$ {' '.join(cmd)}\n")
        fh.flush()
        r = subprocess.run(cmd, stdout=fh, stderr=subprocess.STDOUT)
    if r.returncode != 0:
        tail = Path(log).read_text().splitlines()[-25:]
        raise TargetError("the workflow failed (the last lines of " + str(log) + "):\n  " + "\n  ".join(tail))


def no_approach_message(results: Path, cfg: dict) -> str | None:
    """The message of an object with no close approach in the window, else None."""
    import pandas as pd

    ca = pd.read_parquet(locate(results, "close_approaches"))
    tg = pd.read_parquet(locate(results, "targets"))
    if len(tg):
        return None
    w = cfg["window"]
    lim = cfg["close_approaches"]["dist_max_au"]
    if len(ca):        # approaches exist but every one lacks H
        return (f"{', '.join(sorted(ca['designation'].unique()))}: close approaches found, but no absolute "
                f"magnitude H to size the target")
    return (f"no close approach below {lim:g} au between {w['start_utc']} and {w['end_utc']} "
            f"(close_approaches.dist_max_au); try another --window")


def no_candidate_message(results: Path, cfg: dict) -> str | None:
    """The message of an object whose encounters pass no manifold within the prune threshold, else None:
    per L-point the closest approach of the asteroid to a departure's manifold (au and km, when, from which
    departure point) against the threshold."""
    import pandas as pd

    cand = pd.read_parquet(locate(results, "candidates"))
    if len(cand):
        return None
    allp = pd.read_parquet(locate(results, "prune_all_pairs"))
    thr = cfg["prune"]["threshold_au"]
    lines = [f"no candidate: no encounter passes within {thr:g} au ({thr * AU_KM:,.0f} km) of a departure's "
             f"stable/unstable manifold (prune.threshold_au)."]
    for lp, g in allp.groupby("lpoint"):
        r = g.loc[g["min_dist_au"].idxmin()]
        lines.append(f"  closest from {lp}: {r['min_dist_au']:.4f} au ({r['min_dist_au'] * AU_KM:,.0f} km) on "
                     f"{ts.tdb_jd_to_utc_iso(float(r['closest_tdb_jd']))[:10]}, departure point "
                     f"{int(r['departure_index'])} (manifold dV {r['dv_ms']:g} m/s); it would need a threshold of "
                     f"{math.ceil(r['min_dist_au'] * 1000) / 1000:g} au, i.e. a flyby farther from the manifolds "
                     f"than the studies' search considers")
    if not len(allp):
        lines.append("  (no encounter was compared: the L-points asked for have no departure point)")
    return "\n".join(lines)


def options_table(results: Path, designations: list[str]) -> tuple[str, list[str], int]:
    """(the options table, notes, feasible rows) of the named objects in a finished target run."""
    notes: list[str] = []
    df = view.flyby_rows(results, notes=notes)
    df = df[df["designation"].isin(designations)].reset_index(drop=True)
    # neoflyby flybys' columns, with the departure date after the departure point
    k = [c for c, _, _ in TABLE_COLS].index("departure_index") + 1
    cols = TABLE_COLS[:k] + [("departure_utc", "departure (UTC)", "{:.10}")] + TABLE_COLS[k:]
    return (text_table(df, cols) if len(df) else ""), notes, int(len(df))


def describe_objects(results: Path) -> list[str]:
    """Per named object: its solution, diameter estimate with the albedo it assumes, and the covariance's
    source at each encounter."""
    import pandas as pd

    cat = pd.read_parquet(locate(results, "catalog"))
    tg = pd.read_parquet(locate(results, "targets"))
    cov = pd.read_parquet(locate(results, "covariances"))
    out = []
    for _, c in cat.iterrows():
        des = c["designation"]
        t = tg[tg["designation"] == des]
        line = (f"{des}: JPL SBDB solution {c['reference'].split()[-1]} (epoch TDB JD {c['epoch_tdb_jd']:.1f}, "
                f"{c['n_obs']} observations over {c['arc_days']:.0f} days), H {c['H']:.2f}")
        if len(t):
            r = t.iloc[0]
            src = r.get("diameter_source", "H")
            if src == "sbdb":
                line += f", diameter {r['diameter_m']:.0f} m (SBDB's published value)"
            else:
                line += (f", diameter about {r['diameter_m']:.0f} m from H with geometric albedo {r['albedo']:.3f} "
                         f"({'SBDB' if r.get('albedo_source') == 'sbdb' else 'assumed: targets.albedo_default'})")
        out.append(line)
        for _, e in t.iterrows():
            cv = cov[(cov["designation"] == des) & ((cov["ca_tdb_jd"] - e["ca_tdb_jd"]).abs() < 1e-9)]
            src = str(cv["source"].iloc[0]) if len(cv) else "none"
            kind = ("the service's own solution, mapped to the encounter" if src == "sbdb"
                    else "modelled (the answer has no covariance)" if src.startswith("modelled") else src)
            s3 = f", 3-sigma position {cv['sigma3_pos_km'].iloc[0]:,.0f} km" if len(cv) else ""
            out.append(f"  encounter {e['ca_utc'][:16]} UTC at {e['ca_dist_au']:.4f} au, {e['v_rel_kms']:.2f} km/s: "
                       f"a priori covariance {kind}{s3}")
    return out


@dataclass(frozen=True)
class Request:
    """What ``neoflyby target`` was asked for: the objects' designations, their recorded JPL SBDB answers
    (files; empty: the service), the window (UTC date strings; None: :func:`default_window`), the L-points and
    the configuration overlays (files)."""

    designations: tuple
    answer_files: tuple = ()
    window: tuple | None = None
    lpoints: tuple = ("L1", "L2")
    overlays: tuple = ()


def run(req: Request, results: Path, cores: int, argv: list[str], out=sys.stdout) -> int:
    """The whole target run of ``req`` (:class:`Request`) in the folder ``results`` on ``cores`` cores (``argv``:
    the command, for the provenance); returns the exit code (0 options found, 3 no approach / candidate /
    design)."""
    designations, answer_files, lpoints, overlays = req.designations, req.answer_files, req.lpoints, req.overlays
    window = req.window
    t0 = time.perf_counter()
    results = Path(results).resolve()
    window = window or default_window()
    check_window(*window)
    base = load_config(DEFAULT_CONFIG)
    for o in overlays:
        try:
            base = merge(base, yaml.safe_load(Path(o).read_text()) or {})
        except (OSError, yaml.YAMLError) as exc:
            raise TargetError(f"--overlay {o}: {exc}") from None
    cache = results / base["ingest"]["cache_dir"]
    objs = resolve_answers(designations, answer_files, cache, base["ingest"]["timeout_s"], base["ingest"]["retries"])
    ov = overlay(objs, window, lpoints, cores)
    prov = {"command": argv, "written_utc": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
            "objects": objs, "window": list(window), "lpoints": list(lpoints), "overlays": list(overlays),
            "base_config": str(DEFAULT_CONFIG)}
    cfg_file = write_run_config(results, base, ov, prov)
    cfg = yaml.safe_load(cfg_file.read_text())
    log = results / "logs" / "target.log"
    log.parent.mkdir(parents=True, exist_ok=True)
    print(f"neoflyby target: {', '.join(o['designation'] for o in objs)}; window {window[0]} to {window[1]}; "
          f"{', '.join(lpoints)}; run in {results} (workflow log {log})", file=out, flush=True)
    snakemake(results, cfg_file, cores, [artifacts.path("targets"), artifacts.path("covariances")], log)
    for line in describe_objects(results):
        print(line, file=out)
    msg = no_approach_message(results, cfg)
    if msg:
        print(f"neoflyby target: {msg}", file=out)
        return 3
    snakemake(results, cfg_file, cores, [artifacts.path("candidates")], log)
    msg = no_candidate_message(results, cfg)
    if msg:
        print(f"neoflyby target: {msg}", file=out)
        return 3
    snakemake(results, cfg_file, cores, [], log)
    table, notes, n = options_table(results, [o["designation"] for o in objs])
    wall = time.perf_counter() - t0
    if n:
        print(table, file=out)
    else:
        print(no_design_message(results, cfg), file=out)
    for nt in notes:
        print(f"note: {nt}", file=out)

    for o in objs:
        page = locate(results, "report") / "asteroids" / f"{slug(o['designation'])}.html"
        print(f"report page: {page if page.is_file() else results / 'results' / 'report' / 'index.html'}", file=out)
    print(f"{n} feasible designs; {wall / 60:.1f} min wall on {cores} cores", file=out)
    return 0 if n else 3


def no_design_message(results: Path, cfg: dict) -> str:
    """No feasible design: the cheapest converged CR3BP design above the budget (the search runs to its
    ceiling), or that nothing converged within the ceiling."""
    import pandas as pd

    cr = pd.read_parquet(locate(results, "impulsive_cr3bp"))
    imp = cfg["impulsive"]
    lines = [f"no reachable candidate: no design within the dV budget {imp['dv_max_ms']:g} m/s and TOF limit "
             f"{imp['tof_max_days']:g} d ({len(cr)} candidates searched)."]
    c = cr[cr["ceiling_feasible"].astype(bool) & cr["dv_total_ms"].notna()] if "ceiling_feasible" in cr.columns \
        else cr.iloc[0:0]
    if len(c):
        r = c.loc[c["dv_total_ms"].idxmin()]
        lines.append(f"  cheapest converged design: {r['dv_total_ms']:.1f} m/s, TOF {r['tof_days']:.1f} d, from "
                     f"{r['lpoint']} departure point {int(r['departure_index'])}: a budget of "
                     f"{math.ceil(r['dv_total_ms']):g} m/s and a TOF limit of {math.ceil(r['tof_days']):g} d would "
                     f"reach it (an --overlay file with impulsive: {{dv_max_ms: ..., tof_max_days: ...}})")
    else:
        lines.append(f"  nothing converged up to the search ceiling; the closest reasons: "
                     f"{', '.join(cr['reason'].astype(str).value_counts().index[:3])}")
    return "\n".join(lines)
