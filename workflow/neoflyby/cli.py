"""neoflyby command line: thin wrappers over the package.

States are heliocentric ECLIPJ2000, km and km/s. Epochs are ISO UTC calendar
dates or Julian dates (``propagate --scale`` says which time scale; a Julian
date is TDB unless told otherwise). ``--json`` means the same in every
command: machine-readable output on stdout, strict JSON (RFC 8259: a value
that is not a finite number is written as ``null`` and named under
``"non_finite"``) with a ``"units"`` entry naming the unit of every
dimensioned field. Every argument is checked before any computation (finite
numbers, epochs inside DE421's coverage, a > 0 and 0 <= e < 1 for MOID,
positive counts, non-empty names); every failure is one line on stderr
naming the argument, exit code 2 (``diff``: 0 same, 1 different, 2 error).
``NEOFLYBY_DEBUG=1`` adds the traceback of an unexpected error.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import sys
from pathlib import Path

import numpy as np

from .artifacts import locate, units_by_suffix

SUN_RADIUS_KM = 695_700.0
CONFIG_HELP = "configuration file (default: config/config.yaml of this checkout)"


class _HelpFormatter(argparse.HelpFormatter):
    """Help text with each option's default appended (``(default: X)``), unless the default is None, False or
    an empty list (nothing to show) or the help already says it."""

    def _get_help_string(self, action):
        text = action.help or ""
        d = action.default
        if (action.option_strings and d not in (None, False, [], argparse.SUPPRESS) and "default" not in text
                and not isinstance(action, (argparse._HelpAction, argparse._VersionAction))):
            shown = " ".join(map(str, d)) if isinstance(d, (list, tuple)) else d
            text = f"{text} (default: {shown})" if text else f"(default: {shown})"
        return text


# a negative number, also in scientific notation (-2.6e7, -.5, -1E-3): a value, never an option
_NEGATIVE_NUMBER = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$")


class _Parser(argparse.ArgumentParser):
    """argparse, with every usage error as one line on stderr and exit code 2, defaults shown in the help, and
    negative numbers in scientific notation read as values (argparse's own pattern knows only -1 and -1.5)."""

    def __init__(self, *args, **kw):
        kw.setdefault("formatter_class", _HelpFormatter)
        super().__init__(*args, **kw)
        self._negative_number_matcher = _NEGATIVE_NUMBER

    def error(self, message):
        sys.stderr.write(f"{self.prog}: {message}\n")
        sys.exit(2)


def _name(text: str) -> str:
    """A designation, name or number: non-empty after stripping (an empty name would match every asteroid)."""
    if not text.strip():
        raise argparse.ArgumentTypeError("an empty name; give a designation, name or number (e.g. 'Apophis')")
    return text.strip()


def _finite(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return v


def _positive(text: str) -> float:
    v = _finite(text)
    if v <= 0:
        raise argparse.ArgumentTypeError(f"{text} must be > 0")
    return v


def _count(minimum: int):
    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
        if v < minimum:
            raise argparse.ArgumentTypeError(f"{v} must be at least {minimum}")
        return v
    return parse


def epoch_tdb_jd(text: str, scale: str | None) -> float:
    """TDB Julian date of an epoch given as a Julian date (``2462240.4``) or an ISO calendar date
    (``2029-04-13``, ``2029-04-13T21:46``, ``2029-04-13T21:46:30.5``) in the time scale ``scale`` ('utc' or
    'tdb'; None: UTC for a calendar date, TDB for a Julian date). It must lie inside DE421's coverage.
    ArgumentTypeError (one line) otherwise."""
    from . import timescales as ts
    from .ephem import de421

    text = text.strip()
    try:
        jd = float(text)
    except ValueError:
        jd = None
    if jd is not None:
        if not math.isfinite(jd):
            raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
        v = jd if (scale or "tdb") == "tdb" else float(ts.utc_jd_to_tdb_jd(jd))
    else:
        if not re.fullmatch(r"\d{4}-\d{2}-\d{2}([T ]\d{2}:\d{2}(:\d{2}(\.\d*)?)?)?", text):
            raise argparse.ArgumentTypeError(f"{text!r} is neither a Julian date nor an ISO date "
                                             f"(YYYY-MM-DD[THH:MM[:SS]])")
        try:
            v = float(ts.iso_to_tdb_jd(text, scale or "utc"))
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a valid calendar date or time") from None
    lo, hi = de421.coverage_tdb_jd()
    if not lo <= v <= hi:
        raise argparse.ArgumentTypeError(f"{text} is outside the DE421 ephemeris (TDB JD {lo:.1f} to {hi:.1f}, "
                                         f"{ts.tdb_jd_to_utc_iso(lo)[:10]} to {ts.tdb_jd_to_utc_iso(hi)[:10]} UTC)")
    return v


class _EpochText(argparse.Action):
    """Keeps an epoch's text and the option it came by (``--epoch-tdb-jd`` fixes the TDB scale) for
    :func:`epoch_tdb_jd` after parsing, when ``--scale`` is known."""

    def __call__(self, parser, namespace, values, option_string=None):
        setattr(namespace, self.dest, (values, option_string))


def _vlim(text: str) -> float:
    v = _finite(text)
    if not 0 <= v <= 25:
        raise argparse.ArgumentTypeError(f"{text}: a camera limiting magnitude in [0, 25] is expected")
    return v


def _strict(obj, path="", bad=None):
    """(obj with every non-finite float replaced by None, list of the replaced paths)."""
    bad = [] if bad is None else bad
    if isinstance(obj, dict):
        return {k: _strict(v, f"{path}.{k}" if path else str(k), bad)[0] for k, v in obj.items()}, bad
    if isinstance(obj, (list, tuple)):
        return [_strict(v, f"{path}[{i}]", bad)[0] for i, v in enumerate(obj)], bad
    if isinstance(obj, (float, np.floating)) and not math.isfinite(float(obj)):
        bad.append(path)
        return None, bad
    if isinstance(obj, np.integer):
        return int(obj), bad
    if isinstance(obj, np.floating):
        return float(obj), bad
    if isinstance(obj, np.bool_):
        return bool(obj), bad
    return obj, bad


def dump_json(out: dict, stream) -> None:
    """Strict JSON: non-finite numbers become null and are named under ``non_finite``."""
    clean, bad = _strict(out)
    if bad:
        clean["non_finite"] = {"fields": bad, "reason": "not a finite number (NaN or infinity), written as null"}
    json.dump(clean, stream, indent=2, allow_nan=False)
    stream.write("\n")


def _resolve_epoch(given, scale: str | None, name: str) -> float:
    text, opt = given
    if opt and opt.endswith("-tdb-jd"):
        if scale == "utc":
            raise ValueError(f"{opt}: a TDB Julian date by its name; with --scale utc use {name} instead")
        try:
            float(text)
        except ValueError:
            raise ValueError(f"{opt}: {text!r} is not a Julian date; give a calendar date with {name}") from None
        scale = "tdb"
    try:
        return epoch_tdb_jd(text, scale)
    except argparse.ArgumentTypeError as exc:
        raise ValueError(f"{opt or name}: {exc}") from None


def _cmd_propagate(a) -> dict:
    from . import timescales as ts
    from .dynamics import nbody

    t0_jd = _resolve_epoch(a.epoch, a.scale, "--epoch")
    t1_jd = _resolve_epoch(a.to, a.scale, "--to")
    r = float(np.linalg.norm(a.state[:3]))
    if r <= SUN_RADIUS_KM:
        raise ValueError(f"--state: heliocentric distance {r:.0f} km is inside the Sun (radius {SUN_RADIUS_KM:.0f} km)")
    ctx = nbody.make_context(bodies=a.bodies, gr=not a.no_gr)
    t0, t1 = float(ts.jd_to_et(t0_jd)), float(ts.jd_to_et(t1_jd))
    out = {"epoch_tdb_jd": t1_jd, "epoch_utc": ts.tdb_jd_to_utc_iso(t1_jd, precision=3),
           "from_epoch_tdb_jd": t0_jd, "from_epoch_utc": ts.tdb_jd_to_utc_iso(t0_jd, precision=3),
           "frame": "ECLIPJ2000", "center": "Sun", "bodies": list(a.bodies), "gr": not a.no_gr,
           "units": {"state": "km (x, y, z), km/s (vx, vy, vz)", "epoch_tdb_jd": "TDB Julian date",
                     "from_epoch_tdb_jd": "TDB Julian date", "epoch_utc": "UTC ISO 8601",
                     "from_epoch_utc": "UTC ISO 8601", "stm": "d(state at epoch)/d(state at from_epoch), "
                                                          "km, km/s, s"}}
    if a.stm:
        s, phi = nbody.propagate_state(ctx, t0, a.state, t1, rtol=a.rtol, stm=True)
        out["stm"] = phi.tolist()
    else:
        s = nbody.propagate_state(ctx, t0, a.state, t1, rtol=a.rtol)
    out["state"] = [float(x) for x in s]
    return out


def _cmd_info(a) -> dict:
    from . import __version__
    from .config import load_config
    from .environment import environment
    from .ephem import de421
    from .timescales import leap_second_expiry, tdb_jd_to_utc_iso

    lo, hi = de421.coverage_tdb_jd()
    cfg = load_config(a.config)
    return {
        "neoflyby": __version__,
        "environment": environment(),
        "leap_seconds_expire_utc": leap_second_expiry()[1],
        "ephemeris": {"file": str(de421.kernel_path()), "sha256": de421.kernel_sha256(),
                      "coverage_tdb_jd": [lo, hi], "coverage_utc": [tdb_jd_to_utc_iso(lo), tdb_jd_to_utc_iso(hi)]},
        "data_sources": {"ingest.source": cfg["ingest"]["source"], "catalog_path": cfg["data"]["catalog_path"],
                         "cache_dir": cfg["ingest"]["cache_dir"],
                         "live_services": ["mpc NEA.txt", "cneos cad.api", "jpl sbdb.api", "jpl horizons.api"]},
        "units": {"ephemeris.coverage_tdb_jd": "TDB Julian date", "ephemeris.coverage_utc": "UTC ISO 8601",
                  "leap_seconds_expire_utc": "UTC date"},
    }


def _cmd_halo(a) -> dict:
    from .config import load_config
    from .cr3bp import halo as halo_mod
    from .dynamics.cr3bp import units

    cfg = load_config(a.config)
    mu, L = cfg["cr3bp"]["mu"], cfg["cr3bp"]["length_unit_km"]
    for name, v in (("--az-km", [a.az_km] if a.az_km is not None else []), ("--extents-km", a.extents_km or [])):
        if any(x > 2.0e6 for x in v):
            raise ValueError(f"{name}: {max(v):g} km is beyond the halo family the corrector continues "
                             f"(up to 2,000,000 km; L1/L2 are 1.5e6 km from the Earth)")
    if a.az_km is not None:
        h = halo_mod.halo_for_extents(a.lpoint, mu, L, (np.nan, np.nan, a.az_km), a.family, weights=(0, 0, 1))
    else:
        ext = a.extents_km or cfg["halo"]["extents_km"]
        h = halo_mod.halo_for_extents(a.lpoint, mu, L, ext, a.family)
    u = units(L)
    return {"lpoint": a.lpoint, "family": h.family, "mu": mu, "frame": "Sun-EMB synodic, non-dimensional",
            "state0": [float(x) for x in h.state0], "period_nd": h.period, "period_days": h.period * u["T_days"],
            "extents_km": [float(x) for x in h.extents_nd * L], "jacobi": h.jacobi,
            "stability_index": h.stability_index, "closure_err": h.closure_err,
            "units": {"state0": "non-dimensional synodic (length: cr3bp.length_unit_km, time: period / 2 pi)",
                      "period_nd": "non-dimensional time", "period_days": "day", "extents_km": "km",
                      "jacobi": "non-dimensional", "stability_index": "dimensionless",
                      "closure_err": "non-dimensional synodic state"}}


def _cmd_moid(a) -> dict:
    from .moid import moid

    for k, (sa, e, i, _, _) in enumerate(a.elements, start=1):
        if sa <= 0 or not 0 <= e < 1 or not 0 <= i <= 180:
            raise ValueError(f"--elements (orbit {k}): expected a > 0 au, 0 <= e < 1 and 0 <= i <= 180 deg, got "
                             f"a = {sa:g}, e = {e:g}, i = {i:g}")
    d, flag = moid(a.elements[0], a.elements[1], degrees=True)
    return {"moid_au": d, "moid_flag": flag, "elements": a.elements,
            "units": {"moid_au": "au", "elements": "a (au), e, i, node, argument of perihelion (deg, ecliptic "
                                                   "J2000)"}}


def _cmd_design(a) -> dict:
    """One candidate, computed from the catalogue alone (no results/ needed)."""
    import pandas as pd

    from . import timescales as ts
    from .ingest import stage as ingest
    from .ingest.mpc import parse_catalog, select_asteroids
    from .ingest.rulectx import model_context, window_tdb_jd
    from .config import load_config
    from .cr3bp import stage as cstage
    from .impulsive import stage as dstage

    cfg = load_config(a.config)
    cat, _ = parse_catalog(cfg["data"]["catalog_path"], cfg["catalog"]["max_bad_fraction"])
    try:
        one = select_asteroids(cat, [a.asteroid])
    except KeyError:
        raise ValueError(f"--asteroid: {a.asteroid!r} is not in the catalogue {cfg['data']['catalog_path']} "
                         f"(give a designation, name or number)") from None
    win = window_tdb_jd(cfg["window"]["start_utc"], cfg["window"]["end_utc"])
    ctx = model_context(cfg["propagator"])
    ca, _ = ingest.close_approaches(one, ctx, *win, cfg["close_approaches"]["dist_max_au"], cfg["propagator"]["rtol"])
    if a.encounter:
        ca = ca[ca["ca_utc"].str.startswith(a.encounter)]
    if ca.empty:
        raise ValueError(f"{a.asteroid}: no Earth encounter below {cfg['close_approaches']['dist_max_au']} au "
                         f"in the window{' on ' + a.encounter if a.encounter else ''}")
    enc = ca.iloc[[0]]
    eph = ingest.ephemerides(enc, one, ctx, cfg["ephemerides"]["half_window_days"], cfg["ephemerides"]["step_hours"],
                             cfg["propagator"]["rtol"])
    mu, L = cfg["cr3bp"]["mu"], cfg["cr3bp"]["length_unit_km"]
    H, _, _ = cstage.compute_halos([a.lpoint], cfg["halo"]["family"], cfg["halo"]["extents_km"], mu, L, 501)
    dep = cstage.compute_departures(H, cfg["halo"]["family"], cfg["departures"]["n_points"], L)
    if not a.departure < len(dep):
        raise ValueError(f"--departure: {a.departure} is not a departure point (0..{len(dep) - 1})")
    cand = pd.DataFrame([{"designation": enc["designation"].iloc[0], "ca_tdb_jd": enc["ca_tdb_jd"].iloc[0],
                          "lpoint": a.lpoint, "departure_index": a.departure}])
    p = cfg["impulsive"]
    search = dstage.design_cr3bp(cand, dep, eph, p, mu, L, win)   # one row per TOF level of the search
    out = dstage.select_designs(search, p["dv_max_ms"], p["tof_max_days"])   # the level of tof_max_days
    if a.model == "ephemeris":
        top = dstage.select_designs(search, p["search_dv_ceiling_ms"], p["search_tof_ceiling_days"])
        rows = dstage.design_ephemeris(out, dep, eph, p, cfg["ephemeris_model"], ceiling_rows=top)
        if rows.empty or not bool(out["feasible"].iloc[0]):
            raise ValueError(f"no CR3BP design within impulsive.dv_max_ms = {p['dv_max_ms']:g} m/s and "
                             f"tof_max_days = {p['tof_max_days']:g} d to carry into the ephemeris model "
                             f"({out['reason'].iloc[0]})")
        out = dstage.select_ephemeris(rows, out, p["dv_max_ms"], p["tof_max_days"])
    row = out.iloc[0].to_dict()
    res = {k: (None if isinstance(v, float) and np.isnan(v) else (v.item() if hasattr(v, "item") else v))
           for k, v in row.items()}
    res["model"] = a.model
    res["encounter_utc_catalogue"] = ts.tdb_jd_to_utc_iso(float(enc["ca_tdb_jd"].iloc[0]))
    return res


def _cmd_navigate(a) -> dict:
    """B-plane statistics of one (asteroid, L-point, departure point) from a pipeline run's artifacts."""

    import pandas as pd

    from .config import load_config
    from .io import read_parquet
    from .navigation import montecarlo as mc
    from . import seeds
    from .navigation import stage as ns

    cfg = load_config(a.config)
    pn = cfg["navigation"]
    res = Path(a.results)
    imp = read_parquet(locate(res, "impulsive_ephemeris"))
    cat = read_parquet(locate(res, "catalog"))
    from .ingest.mpc import find_asteroid

    try:
        des = find_asteroid(cat, a.asteroid)["designation"]
    except KeyError:
        raise ValueError(f"--asteroid: {a.asteroid!r} is not in {locate(res, 'catalog')}") from None
    rows = imp[(imp["designation"] == des) & (imp["lpoint"] == a.lpoint) & imp["feasible"]]
    if a.departure is not None:
        rows = rows[rows["departure_index"] == a.departure]
    if not len(rows):
        raise ValueError(f"no feasible ephemeris-model flyby of {des} from {a.lpoint}"
                         + (f" departure point {a.departure}" if a.departure is not None else "")
                         + f" in {locate(res, 'impulsive_ephemeris')}")
    r = rows.sort_values("dv_total_ms").iloc[0].to_dict() | {"case": "cli"}
    cases = pd.DataFrame([r])
    cov = read_parquet(locate(res, "covariances"))
    eph = read_parquet(locate(res, "ephemerides"))
    eph = eph[eph["designation"] == des]
    g, post = ns.ground_rows(cases, cat, cov, eph, None, pn)
    k = cat[cat["designation"] == des].iloc[0]
    r["H"], r["G"] = float(k["H"]), float(k["G"])
    blk = eph[eph["ca_tdb_jd"] == r["ca_tdb_jd"]]
    ref, s, model = ns.case_model(pd.Series(r), blk, post[(des, r["ca_tdb_jd"], a.lpoint)], pn,
                                  a.vlim if a.vlim is not None else pn["vlim"])
    out = {"designation": des, "lpoint": a.lpoint, "departure_index": int(r["departure_index"]),
           "dv_nominal_ms": float(r["dv_total_ms"]), "visible_h": s.visible_h,
           "sigma3_apriori_km": float(g["sigma3_after_km"].iloc[0]), "strategy": a.strategy.replace("-", "_")}
    if s.visible_h <= pn["min_visible_h"]:
        return out | {"visible": False}
    budget = ref.tcm_budget_ms(pn["dv_budget_ms"], r["dv_total_ms"]) * 1e-3
    o = mc.simulate(model, out["strategy"], a.runs, seeds.derive(pn["seed"], "cli", des, a.lpoint), budget)
    return out | {"visible": True} | mc.summarize(o)


def _cmd_diff(a) -> int:
    """Compare two runs (results directories or summary JSONs); 0 within tolerance, 1 not, 2 on error."""
    from . import diff as df

    try:
        if a.write_summary:
            from .io import write_text_atomic

            out = Path(a.write_summary)
            if out.is_dir():
                raise df.DiffError(f"--write-summary {out}: is a directory; give a file name (e.g. {out}/summary.json)")
            if not out.parent.is_dir():
                raise df.DiffError(f"--write-summary {out}: directory {out.parent} does not exist")
            write_text_atomic(out, json.dumps(df.summarize(Path(a.run_a)), indent=1, sort_keys=True))
            print(f"wrote summary of {a.run_a} to {a.write_summary}")
            return 0
        if a.run_b is None:
            raise df.DiffError("give RUN_B (or --write-summary FILE)")
        if a.report and Path(a.report).is_dir():
            raise df.DiffError(f"--report {a.report}: is a directory; give a file name (e.g. {a.report}/diff.json)")
        tol = df.Tolerances.load(a.tolerances)
        rep = df.compare(df.load_side(a.run_a), df.load_side(a.run_b), tol, a.strict_provenance)
    except df.DiffError as exc:
        print(f"neoflyby diff: {exc}", file=sys.stderr)
        return 2
    doc = json.loads(json.dumps(rep, default=str)) | {
        "units": {"values[].a, values[].b, values[].max_abs_diff, values[].abs": "the column's unit, named in "
                  "values[].unit", "values[].rel": "dimensionless"}}
    if a.json:
        dump_json(doc, sys.stdout)
    else:
        print(df.render(rep))
    if a.report:
        import io as _io

        from .io import write_text_atomic

        buf = _io.StringIO()
        dump_json(doc, buf)                 # strict JSON in the file too (a NaN is null, named in non_finite)
        write_text_atomic(a.report, buf.getvalue())
    return 0 if rep["ok"] else 1


def diagnoses() -> dict:
    """{name: first line of its docstring} of the modules of :mod:`neoflyby.diagnostics`, read from the source
    (nothing is imported, so listing is instant)."""
    import ast
    import pkgutil

    from . import diagnostics

    out = {}
    for m in sorted(pkgutil.iter_modules(diagnostics.__path__), key=lambda m: m.name):
        if m.name.startswith("_"):
            continue
        src = Path(diagnostics.__path__[0]) / f"{m.name}.py"
        doc = ast.get_docstring(ast.parse(src.read_text(encoding="utf-8"))) or ""
        out[m.name] = " ".join(doc.split("\n\n")[0].split()).replace("``", "")
    return out


def _cmd_diagnose(a) -> int:
    """List the diagnoses, or run one: ``neoflyby diagnose NAME ARGS...`` is ``python -m
    neoflyby.diagnostics.NAME ARGS...`` (its ``main(argv)``; exit code passed on)."""
    import importlib

    known = diagnoses()
    if a.name is None:
        w = max(map(len, known))
        for name, line in known.items():
            print(f"{name.ljust(w)}  {line}")
        print(f"\n{len(known)} diagnoses; run one with 'neoflyby diagnose NAME [ARGS]' ('NAME --help' for its "
              f"arguments)", file=sys.stderr)
        return 0
    if a.name not in known:
        print(f"neoflyby diagnose: no diagnosis {a.name!r}; known: {', '.join(known)}", file=sys.stderr)
        return 2
    mod = importlib.import_module(f"{__package__}.diagnostics.{a.name}")
    args = list(a.args)
    if args and args[0] == "--":
        args = args[1:]
    argv0, sys.argv[0] = sys.argv[0], f"neoflyby diagnose {a.name}"    # argparse's prog in its usage lines
    try:
        rc = mod.main(args)
    except SystemExit as exc:           # argparse's --help and usage errors inside the diagnosis
        rc = exc.code
    finally:
        sys.argv[0] = argv0
    return int(rc or 0) if not isinstance(rc, str) else 2


def live_snakemake(workdir) -> list[int]:
    """PIDs of running Snakemake processes working in ``workdir`` (Linux /proc: cwd or --directory)."""

    wd = Path(workdir).resolve()
    pids = []
    for proc in Path("/proc").glob("[0-9]*"):
        try:
            if int(proc.name) == os.getpid():
                continue
            argv = (proc / "cmdline").read_bytes().split(b"\0")
            if not any(b"snakemake" in x for x in argv[:3]) or any(x == b"--unlock" for x in argv):
                continue
            cwd = (proc / "cwd").resolve()
            dirs = [Path(argv[i + 1].decode()) for i, x in enumerate(argv[:-1]) if x in (b"--directory", b"-d")]
            if any((cwd / d).resolve() == wd for d in dirs) or (not dirs and cwd == wd):
                pids.append(int(proc.name))
        except (OSError, ValueError):
            continue
    return pids


def clear_stale_run_state(wd, base: list[str]) -> tuple[list, list]:
    """What a killed run leaves in the run directory ``wd``, removed: the temporary files of writes that never
    reached their atomic rename (``results/**/.*.tmp``; finished artifacts are never touched) and Snakemake's
    stale lock (``base + --unlock``, ``base`` the Snakemake command without targets). Call it only when no
    Snakemake process works in ``wd`` (:func:`live_snakemake`). Returns (lock files, temporary files);
    RuntimeError when the unlock fails."""
    import subprocess

    wd = Path(wd)
    stale = [p for p in (wd / "results").rglob(".*.tmp")] if (wd / "results").is_dir() else []
    for p in stale:
        p.unlink(missing_ok=True)
    locks = list((wd / ".snakemake" / "locks").glob("*")) if (wd / ".snakemake" / "locks").is_dir() else []
    if locks:
        r = subprocess.run(base + ["--unlock", "--cores", "1"], capture_output=True, text=True)
        if r.returncode != 0:
            raise RuntimeError(f"snakemake --unlock failed: {r.stderr.strip().splitlines()[-1:]}")
    return locks, stale


SNAKEFILES = ("Snakefile", "workflow/Snakefile", "snakefile", "workflow/snakefile")   # Snakemake's search


def _cmd_resume(a) -> int:
    """Resume an interrupted run (SIGINT, SIGKILL, power loss) with one command.

    Refuses while a Snakemake process works in the directory. Otherwise removes
    the stale lock a killed run leaves (``snakemake --unlock``), deletes the
    temporary files of writes that never reached their atomic rename
    (``results/**/.*.tmp``; finished artifacts are never touched), and reruns
    with ``--rerun-incomplete`` - every job Snakemake recorded as started but
    not finished runs again, everything finished is kept."""
    import subprocess

    extra = list(a.snakemake_args)
    if extra and extra[0] == "--":
        extra = extra[1:]
    wd = Path(a.directory).resolve()
    if not wd.is_dir():
        print(f"neoflyby resume: --directory {a.directory}: no such directory", file=sys.stderr)
        return 2
    if not a.snakefile and not any((wd / f).is_file() for f in SNAKEFILES):
        print(f"neoflyby resume: {wd} holds no Snakefile ({' or '.join(SNAKEFILES)}): not a neoflyby run "
              f"directory; give the run's directory with --directory, or its Snakefile with --snakefile",
              file=sys.stderr)
        return 2
    live = live_snakemake(wd)
    if live:
        print(f"neoflyby resume: a Snakemake run is still working in {wd} (pid {', '.join(map(str, live))}); "
              f"wait for it or stop it first", file=sys.stderr)
        return 2
    base = [sys.executable, "-m", "snakemake", "--directory", str(wd)]
    if a.snakefile:
        base += ["--snakefile", a.snakefile]
    for c in a.configfile or []:
        base += ["--configfile", c]
    try:
        locks, stale = clear_stale_run_state(wd, base)
    except RuntimeError as exc:
        print(f"neoflyby resume: {exc}", file=sys.stderr)
        return 2
    print(f"neoflyby resume: {len(locks)} stale lock file(s) removed, {len(stale)} unfinished temporary "
          f"file(s) deleted; rerunning incomplete jobs", file=sys.stderr)
    cores = [] if any(x in ("--cores", "-c", "--jobs", "-j", "--profile") for x in extra) else ["--cores", "2"]
    return subprocess.run(base + cores + ["--rerun-incomplete"] + extra).returncode


def _cmd_config_doc(a) -> int:
    from .config import reference_markdown
    from .io import write_text_atomic

    text = reference_markdown()
    if a.write:
        write_text_atomic(a.write, text)
    else:
        sys.stdout.write(text)
    return 0


# --- questions to a finished run: neoflyby flybys / neoflyby show -------------------------------------------------

TABLE_COLS = [("designation", "asteroid", "{}"), ("encounter_utc", "encounter (UTC)", "{:.16}"),
               ("lpoint", "L", "{}"), ("departure_index", "dep", "{:d}"), ("model", "model", "{}"),
               ("dv_ms", "dV m/s", "{:.1f}"), ("tof_days", "TOF d", "{:.1f}"), ("v_flyby_kms", "v km/s", "{:.2f}"),
               ("quasi_impulsive_dv_ms", "QI m/s", "{:.1f}"), ("low_thrust_dv_ms", "LT m/s", "{:.1f}"),
               ("navigation", "navigation", "{}")]


def text_table(df, cols=TABLE_COLS) -> str:
    import pandas as pd

    cells = [[head for _, head, _ in cols]]
    for r in df.itertuples(index=False):
        row = []
        for c, _, fmt in cols:
            v = getattr(r, c)
            if v is None or (isinstance(v, float) and math.isnan(v)) or v is pd.NA:
                row.append("-")
            else:
                row.append(fmt.format(int(v) if fmt == "{:d}" else v))
        cells.append(row)
    w = [max(len(row[k]) for row in cells) for k in range(len(cols))]
    lines = ["  ".join(x.ljust(w[k]) for k, x in enumerate(row)).rstrip() for row in cells]
    lines.insert(1, "  ".join("-" * n for n in w))
    return "\n".join(lines)


def _emit(df, a) -> None:
    if a.json:
        dump_json({"n": int(len(df)), "units": units_by_suffix(df.columns),
                   "rows": json.loads(df.to_json(orient="records"))}, sys.stdout)
    elif a.csv:
        df.to_csv(sys.stdout, index=False)
    else:
        print(text_table(df) if len(df) else "no flyby matches")


def _run_rows(a):
    """The flyby rows of the run ``a.results``, or None after the one-line message of a missing/incomplete run."""
    from .flyby_catalogue import view

    try:
        return view.flyby_rows(a.results, getattr(a, "dv_max", None), getattr(a, "tof_max", None),
                               notes=getattr(a, "notes", None))
    except view.RunIncomplete as exc:
        print(f"neoflyby {a.command}: {exc}", file=sys.stderr)
        return None


def _cmd_flybys(a) -> int:
    from .flyby_catalogue import view

    a.notes = []
    df = _run_rows(a)
    if df is None:
        return 2
    out = view.select(df, a.lpoint, a.year, a.dv_max, a.model, a.asteroid)
    if a.tof_max is not None:
        out = out[out["tof_days"] <= a.tof_max + 1e-6].reset_index(drop=True)
    out = out.sort_values(a.sort, kind="mergesort").reset_index(drop=True) if a.sort else out
    if a.limit:
        out = out.head(a.limit)
    _emit(out, a)
    if not (a.json or a.csv):
        print(f"{len(out)} of {len(df)} feasible designs in {a.results}", file=sys.stderr)
    for n in a.notes:
        print(f"note: {n}", file=sys.stderr)
    return 0


def _cmd_target(a) -> int:

    from .config import ConfigError
    from .report.browse import slug
    from .target import Request, TargetError, run

    results = Path(a.results) if a.results else Path("targets") / slug("-".join(a.designations))
    req = Request(tuple(a.designations), tuple(a.sbdb_file), tuple(a.window) if a.window else None, tuple(a.lpoints),
                  tuple(a.overlay))
    try:
        return run(req, results, a.cores, ["neoflyby", *sys.argv[1:]] if sys.argv else ["neoflyby"])
    except (TargetError, ConfigError) as exc:
        print(f"neoflyby target: {exc}", file=sys.stderr)
        return 2


def _cmd_show(a) -> int:

    from .flyby_catalogue import view
    from .io import read_parquet

    df = _run_rows(a)
    if df is None:
        return 2
    rows = view.select(df, asteroid=a.asteroid)
    root = Path(a.results)
    tg = read_parquet(locate(root, "targets")) if locate(root, "targets").is_file() else None
    known = tg[view.matches(tg["designation"], a.asteroid)] if tg is not None else rows.iloc[0:0]
    if not len(rows) and not len(known):
        print(f"neoflyby show: {a.asteroid!r} is not a target of {a.results} (no encounter in the window, or "
              f"fainter than targets.h_max)", file=sys.stderr)
        return 2
    des = (rows["designation"].iloc[0] if len(rows) else known["designation"].iloc[0])
    gc_path = locate(root, "ground_campaign")
    gc = read_parquet(gc_path) if gc_path.is_file() else None
    camp = gc[gc["designation"] == des] if gc is not None else None
    if a.json:
        enc_cols = ["ca_utc", "ca_tdb_jd", "ca_dist_au", "v_rel_kms", "H", "diameter_m"]
        camp_cols = ["lpoint", "observable", "sigma3_before_km", "sigma3_after_km", "n_campaign_obs"]
        out = {"designation": des,
               "encounters": json.loads(known[enc_cols].to_json(orient="records")) if len(known) else [],
               "flybys": json.loads(rows.to_json(orient="records")),
               "ground_campaign": json.loads(camp[camp_cols].to_json(orient="records")) if camp is not None else [],
               # from the tables' columns, so that a section without rows still names its units
               "units": dict(sorted(units_by_suffix([*enc_cols, *rows.columns, *camp_cols]).items()))}
        dump_json(out, sys.stdout)
        return 0
    print(des)
    for r in known.itertuples(index=False):
        print(f"  Earth encounter {r.ca_utc} at {r.ca_dist_au:.4f} au, {r.v_rel_kms:.2f} km/s; H {r.H:.2f}, "
              f"D ~{r.diameter_m:.0f} m")
    if len(rows):
        print()
        print(text_table(rows, [c for c in TABLE_COLS if c[0] != "designation"]))
        best = rows.loc[rows["dv_ms"].idxmin()]
        print(f"\ncheapest: {best['dv_ms']:.1f} m/s from {best['lpoint']} departure point {int(best['departure_index'])} "
              f"({best['model']}), {best['tof_days']:.1f} d, flyby at {best['v_flyby_kms']:.2f} km/s")
    else:
        print("  no feasible flyby within the run's dV budget")
    if camp is not None and len(camp):
        print()
        for r in camp.itertuples(index=False):
            print(f"  ground campaign before the {r.lpoint} departure: "
                  + (f"observable, a priori 3-sigma {r.sigma3_before_km:,.0f} km -> {r.sigma3_after_km:,.0f} km "
                     f"({int(r.n_campaign_obs)} observations)" if r.observable else "not observable before departure"))
    return 0


def _add_propagate(sub) -> None:
    """The ``propagate`` command's parser."""
    from .dynamics.nbody import DEFAULT_PERTURBERS

    pr = sub.add_parser("propagate", help="propagate a heliocentric ECLIPJ2000 state in the n-body model (JSON)",
                        description="Propagate a heliocentric ECLIPJ2000 state (km, km/s) in the n-body model "
                                    "(DE421 perturbers) from --epoch to --to; JSON on stdout.")
    ep = pr.add_mutually_exclusive_group(required=True)
    ep.add_argument("--epoch", action=_EpochText, metavar="EPOCH",
                    help="epoch of --state: ISO date (2029-04-13T21:46) or Julian date, in --scale")
    ep.add_argument("--epoch-tdb-jd", dest="epoch", action=_EpochText, metavar="JD",
                    help="epoch of --state as a TDB Julian date (the older spelling of --epoch JD --scale tdb)")
    to = pr.add_mutually_exclusive_group(required=True)
    to.add_argument("--to", action=_EpochText, metavar="EPOCH",
                    help="epoch to propagate to: ISO date or Julian date, in --scale")
    to.add_argument("--to-tdb-jd", dest="to", action=_EpochText, metavar="JD",
                    help="epoch to propagate to as a TDB Julian date (the older spelling of --to JD --scale tdb)")
    pr.add_argument("--scale", choices=["utc", "tdb"], default=None,
                    help="time scale of --epoch and --to (default: UTC for an ISO date, TDB for a Julian date); "
                         "both must lie inside DE421 (neoflyby info prints its coverage)")
    pr.add_argument("--state", type=_finite, nargs=6, required=True, metavar=("X", "Y", "Z", "VX", "VY", "VZ"),
                    help="heliocentric ECLIPJ2000 position (km) and velocity (km/s) at --epoch; negative values "
                         "and scientific notation are fine (-2.6e7)")
    pr.add_argument("--bodies", nargs="*", default=list(DEFAULT_PERTURBERS), metavar="BODY",
                    help="perturbing bodies besides the Sun (DE421 names)")
    pr.add_argument("--no-gr", action="store_true", help="drop the 1PN solar term")
    pr.add_argument("--rtol", type=_positive, default=1e-12, help="relative tolerance of the DOP853 integrator")
    pr.add_argument("--stm", action="store_true", help="also print the 6x6 state-transition matrix")
    pr.add_argument("--json", action="store_true", help="JSON on stdout (the default and only output of this command)")
    pr.set_defaults(func=_cmd_propagate)

def _add_halo(sub) -> None:
    """The ``halo`` command's parser."""
    ha = sub.add_parser("halo", help="corrected halo orbit about Sun-EMB L1/L2 (JSON)")
    ha.add_argument("--lpoint", choices=["L1", "L2"], required=True, help="libration point of the Sun-EMB CR3BP")
    g = ha.add_mutually_exclusive_group()
    g.add_argument("--az-km", type=_positive, help="z range of the orbit (km)")
    g.add_argument("--extents-km", type=_positive, nargs=3, metavar=("X", "Y", "Z"),
                   help="x, y, z ranges (km), matched in the least-squares sense (default: halo.extents_km of "
                        "the config)")
    ha.add_argument("--family", choices=["northern", "southern"], default="northern", help="halo family")
    ha.add_argument("--config", default=None, help=CONFIG_HELP)
    ha.add_argument("--json", action="store_true", help="JSON on stdout (the default and only output of this command)")
    ha.set_defaults(func=_cmd_halo)

def _add_moid(sub) -> None:
    """The ``moid`` command's parser."""
    mo = sub.add_parser("moid", help="minimum orbit intersection distance of two orbits (au, JSON)")
    mo.add_argument("--elements", type=_finite, nargs=5, action="append", required=True,
                    metavar=("A_AU", "E", "I_DEG", "NODE_DEG", "PERI_DEG"),
                    help="semi-major axis (au), eccentricity, inclination, node, argument of perihelion (deg, "
                         "ecliptic J2000) of one orbit; give it twice")
    mo.add_argument("--json", action="store_true", help="JSON on stdout (the default and only output of this command)")
    mo.set_defaults(func=_cmd_moid)

def _add_design(sub) -> None:
    """The ``design`` command's parser."""
    de = sub.add_parser("design", help="impulsive flyby of one asteroid from one departure point (JSON)")
    de.add_argument("--asteroid", type=_name, required=True, help="designation, name or number")
    de.add_argument("--lpoint", choices=["L1", "L2"], required=True, help="libration point of departure")
    de.add_argument("--departure", type=_count(0), required=True, help="departure point index (0-based)")
    de.add_argument("--model", choices=["cr3bp", "ephemeris"], default="cr3bp", help="dynamical model of the design")
    de.add_argument("--encounter", default=None, help="UTC date prefix of the Earth encounter (default: the first)")
    de.add_argument("--config", default=None, help=CONFIG_HELP)
    de.add_argument("--json", action="store_true", help="JSON on stdout (the default and only output of this command)")
    de.set_defaults(func=_cmd_design)

def _add_diff(sub) -> None:
    """The ``diff`` command's parser."""
    di = sub.add_parser("diff", help="compare the artifacts of two runs table by table (exit 0 same, 1 differ, 2 error)")
    di.add_argument("run_a", help="results directory or summary JSON")
    di.add_argument("run_b", nargs="?", help="results directory or summary JSON")
    di.add_argument("--tolerances", default=None, help="YAML/JSON file: default/columns/artifacts/ignore_columns "
                                                        "(default: exact comparison, wall-clock columns ignored)")
    di.add_argument("--json", action="store_true", help="print the machine-readable report on stdout instead of text")
    di.add_argument("--report", default=None, metavar="FILE", help="also write the machine-readable report to FILE")
    di.add_argument("--strict-provenance", action="store_true", help="provenance differences fail the comparison")
    di.add_argument("--write-summary", default=None, metavar="FILE",
                    help="write RUN_A's summary JSON (schema, provenance, rows or statistics) and exit")
    di.set_defaults(func=_cmd_diff)

def _add_navigate(sub) -> None:
    """The ``navigate`` command's parser."""
    nv = sub.add_parser("navigate", help="Monte Carlo B-plane statistics of one flyby from a run's artifacts (JSON)")
    nv.add_argument("--asteroid", type=_name, required=True, help="designation, name or number")
    nv.add_argument("--lpoint", choices=["L1", "L2"], required=True, help="libration point of departure")
    nv.add_argument("--departure", type=_count(0), default=None, help="departure point (default: the cheapest)")
    nv.add_argument("--runs", type=_count(10), default=1000, help="Monte Carlo runs (at least 10)")
    nv.add_argument("--strategy", default="two-tcm",
                    choices=["two-tcm", "one-tcm", "no-tcm", "no-relnav", "tcm1-threshold", "tcm1-prescheduled"],
                    help="guidance strategy (study 02 section 4)")
    nv.add_argument("--vlim", type=_vlim, default=None,
                    help="camera limiting magnitude (default: navigation.vlim of the config)")
    nv.add_argument("--results", default="results", help="results directory of a pipeline run")
    nv.add_argument("--config", default=None, help=CONFIG_HELP)
    nv.add_argument("--json", action="store_true", help="JSON on stdout (the default and only output of this command)")
    nv.set_defaults(func=_cmd_navigate)

def _add_resume(sub) -> None:
    """The ``resume`` command's parser."""
    rs = sub.add_parser("resume", help="resume an interrupted or killed run: unlock, clean, rerun incomplete jobs")
    rs.add_argument("--directory", default=".", help="the run's working directory, holding the project's Snakefile")
    rs.add_argument("--snakefile", default=None, help="Snakefile (default: Snakemake's search in --directory)")
    rs.add_argument("--configfile", action="append", default=None, metavar="FILE",
                    help="configuration overlay of the run (repeatable)")
    rs.add_argument("snakemake_args", nargs=argparse.REMAINDER, help="passed on to snakemake (after --)")
    rs.set_defaults(func=_cmd_resume)

def _add_config_doc(sub) -> None:
    """The ``config-doc`` command's parser."""
    cd = sub.add_parser("config-doc", help="the configuration reference (every key, default, bounds, meaning) as Markdown")
    cd.add_argument("--write", default=None, metavar="FILE", help="write it here (e.g. config/README.md) instead of stdout")
    cd.set_defaults(func=_cmd_config_doc)

def _add_flybys(sub) -> None:
    """The ``flybys`` command's parser."""
    fl = sub.add_parser("flybys", help="feasible flybys of a finished run, filtered (table, --json or --csv)")
    fl.add_argument("--results", default="results", help="results directory of a pipeline run")
    fl.add_argument("--lpoint", choices=["L1", "L2"], default=None, help="only flybys from this libration point")
    fl.add_argument("--year", type=_count(1900), default=None, help="encounter year (UTC)")
    fl.add_argument("--dv-max", type=_positive, default=None,
                    help="largest total dV (m/s); above the run's budget, up to its search ceiling, answered from "
                         "the stored search rows without a rerun (default: the run's impulsive.dv_max_ms)")
    fl.add_argument("--tof-max", type=_positive, default=None,
                    help="longest TOF (days), answered at the longest searched TOF level not above it (default: "
                         "the run's impulsive.tof_max_days)")
    fl.add_argument("--model", choices=["cr3bp", "ephemeris"], default=None, help="only designs in this model")
    fl.add_argument("--asteroid", type=_name, default=None, help="designation, name or number")
    fl.add_argument("--sort", choices=["dv_ms", "tof_days", "v_flyby_kms", "ca_tdb_jd", "designation"], default=None,
                    help="sort by this column (default: the run's order)")
    fl.add_argument("--limit", type=_count(1), default=None, help="at most this many rows")
    fo = fl.add_mutually_exclusive_group()
    fo.add_argument("--json", action="store_true", help="JSON rows with their units on stdout")
    fo.add_argument("--csv", action="store_true", help="CSV rows on stdout")
    fl.set_defaults(func=_cmd_flybys)

def _add_show(sub) -> None:
    """The ``show`` command's parser."""
    sh = sub.add_parser("show", help="everything a finished run knows about one asteroid")
    sh.add_argument("asteroid", type=_name, help="designation, name or number")
    sh.add_argument("--results", default="results", help="results directory of a pipeline run")
    sh.add_argument("--json", action="store_true", help="JSON with units on stdout instead of text")
    sh.set_defaults(func=_cmd_show)

def _add_target(sub) -> None:
    """The ``target`` command's parser."""
    tg = sub.add_parser("target", help="a named asteroid (JPL SBDB answer, live or recorded) through the whole flyby "
                                       "chain: designs, refinements, navigation, report, and its options table")
    tg.add_argument("designations", nargs="+", type=_name, metavar="DESIGNATION",
                    help="designation, number or name (e.g. '2024 YR4')")
    tg.add_argument("--sbdb-file", action="append", default=[], metavar="FILE",
                    help="a recorded SBDB API answer (JSON) of one of the objects, read instead of the service")
    tg.add_argument("--window", nargs=2, metavar=("START", "END"), default=None,
                    help="UTC dates of the encounters searched (default: today to ten years ahead; inside DE421)")
    tg.add_argument("--lpoints", nargs="+", choices=["L1", "L2"], default=["L1", "L2"],
                    help="libration points of departure")
    tg.add_argument("--results", default=None, help="run directory (default: targets/<designation>)")
    tg.add_argument("--cores", type=_count(1), default=2, help="cores Snakemake may use")
    tg.add_argument("--overlay", action="append", default=[], metavar="FILE",
                    help="a configuration overlay over config/config.yaml applied before the target's own "
                         "(e.g. tests/config/config.yaml)")
    tg.set_defaults(func=_cmd_target)

def _add_diagnose(sub) -> None:
    """The ``diagnose`` command's parser."""
    dg = sub.add_parser("diagnose", help="list the diagnoses of differences from the studies, or run one",
                        description="Without NAME: the diagnoses (neoflyby.diagnostics) with their first line. With "
                                    "NAME: run it with the arguments after NAME ('neoflyby diagnose NAME --help' "
                                    "lists them).")
    dg.add_argument("name", nargs="?", default=None, metavar="NAME", help="diagnosis to run (default: list them)")
    dg.add_argument("args", nargs=argparse.REMAINDER, help="its arguments")
    dg.set_defaults(func=_cmd_diagnose)

def _add_info(sub) -> None:
    """The ``info`` command's parser."""
    inf = sub.add_parser("info", help="package versions, ephemeris file and coverage, data sources (JSON)")
    inf.add_argument("--config", default=None, help=CONFIG_HELP)
    inf.add_argument("--json", action="store_true", help="JSON on stdout (the default and only output of this command)")
    inf.set_defaults(func=_cmd_info)


def build_parser() -> argparse.ArgumentParser:
    from . import __version__

    p = _Parser(prog="neoflyby", description=__doc__.splitlines()[0])
    p.add_argument("--version", action="version", version=f"neoflyby {__version__}",
                   help="print the package version and exit")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    _add_propagate(sub)
    _add_halo(sub)
    _add_moid(sub)
    _add_design(sub)
    _add_diff(sub)
    _add_navigate(sub)
    _add_resume(sub)
    _add_config_doc(sub)
    _add_flybys(sub)
    _add_show(sub)
    _add_target(sub)
    _add_diagnose(sub)
    _add_info(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.command == "moid" and len(args.elements) != 2:
        print("neoflyby moid: give --elements exactly twice", file=sys.stderr)
        return 2
    if args.command in ("diff", "resume", "config-doc", "flybys", "show", "target", "diagnose"):
        try:
            return args.func(args)
        except BrokenPipeError:             # the reader stopped early (| head): not an error of this command
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
            return 0
    try:
        out = args.func(args)
    except (ValueError, KeyError, RuntimeError, OSError) as exc:
        msg = "; ".join(ln.strip() for ln in str(exc).strip("'\"").splitlines() if ln.strip())
        print(f"neoflyby {args.command}: {msg or type(exc).__name__}", file=sys.stderr)
        return 2
    except Exception as exc:  # noqa: BLE001 - the CLI's contract is one line and exit 2, never a traceback
        if os.environ.get("NEOFLYBY_DEBUG"):
            raise
        print(f"neoflyby {args.command}: unexpected {type(exc).__name__}: {exc} (NEOFLYBY_DEBUG=1 shows the "
              f"traceback)", file=sys.stderr)
        return 2
    if "units" not in out:
        out["units"] = units_by_suffix(out)
    dump_json(out, sys.stdout)
    return 0


if __name__ == "__main__":
    sys.exit(main())
