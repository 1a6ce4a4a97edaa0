"""Frozen best-known reference of the design stages (issue 32 point 1; study 01 section 4.1).

The design stages are judged against a reference computed once, with far more effort than the pipeline
spends, on a seeded, stratified sample of candidates of a finished run (``tests/benchmarks/
design_quality.py`` does the judging). The reference is searched to a ceiling - total dV 100 m/s, TOF 150
days - and keeps, per candidate, every verified design on its (dV, TOF) Pareto front, so that the best
design under any budget dv_max <= 100 m/s and TOF limit <= 150 days is read off by a filter.

Subcommands (run from the repository root; ``RESULTS_DIR`` is a finished run's ``results/`` folder or the
run directory holding it; artifacts are found through ``neoflyby.artifacts``):

    python tests/benchmarks/design_reference.py sample RESULTS_DIR --out tests/benchmarks/reference/sample.parquet
        [--seed 20261217] [--n-infeasible 150] [--min-total 200]
    python tests/benchmarks/design_reference.py cr3bp tests/benchmarks/reference/sample.parquet --results RESULTS_DIR
        --out DIR [--chunk K] [--of N] [--budget 10]
    python tests/benchmarks/design_reference.py cr3bp-grid tests/benchmarks/reference/sample.parquet --results RESULTS_DIR
        --out DIR [--chunk K] [--of N] [--grid-directions 400] [--grid-best 24]
    python tests/benchmarks/design_reference.py ephemeris DIR_OR_CR3BP_PARQUET_OR_SAMPLE --results RESULTS_DIR
        --out DIR [--chunk K] [--of N] [--budget 10] [--tof-limits 120 150]
    python tests/benchmarks/design_reference.py findings RESULTS_DIR --reference FROZEN_DIR --out DIR --reason "..."
        [--models cr3bp ephemeris] [--tol-ms 0.01]
    python tests/benchmarks/design_reference.py freeze DIR --out tests/benchmarks/reference/
    python tests/benchmarks/design_reference.py inputs RESULTS_DIR [--sample S] [--out tests/benchmarks/reference/inputs]
    python tests/benchmarks/design_reference.py low-thrust {cr3bp,ephemeris} DIR_OR_PARQUET --results RESULTS_DIR
        --out DIR [--chunk K] [--of N] [--levels 1 2 4] [--mesh-tol-ms 0.05] [--enc-step-days 0.5]
        [--per-band 8 --sample-seed 20261224]

``inputs`` copies what the other subcommands read from a run - the departure points, the sampled
asteroids' ephemeris blocks, the design and low-thrust rows of the sampled candidates with their
provenance (the stage settings), and the run's config - into a small run directory (a few MB, committed),
so that ``--results tests/benchmarks/reference/inputs`` resumes the build on a fresh clone without a
pipeline run first. Its ``MANIFEST.json`` names the source files and their sha256.

``cr3bp`` and ``ephemeris`` write one Parquet per chunk (``DIR/cr3bp_chunk_KKK_of_NNN.parquet``), atomically
(temporary file + rename); a chunk already written is skipped, so an interrupted build resumes where it
stopped. Without ``--chunk`` every chunk of ``--of`` is run in turn.

Columns of the design tables: the candidate key (``neoflyby.impulsive.stage.KEY``), ``found`` (False: a
single row, nothing converged and verified within the ceiling), dv_total_ms, dv1_ms, dv2_ms (m/s),
n_impulses, t_dv2_days (days after departure), tof_days (days), departure_tdb_jd, encounter_tdb_jd (TDB
Julian dates), miss_km (km, independent re-propagation), source (which search produced it), the impulse
vectors (m/s; ``dv*_syn_*``: synodic axes, ``dv*_in_*``: ECLIPJ2000 axes at the impulse epoch), and per
candidate (repeated on its rows): corrector_calls, polish_runs, n_converged, n_rejected_reprop,
n_outside_window, wall_s, cpu_s (seconds of the candidate's whole search). The ephemeris table adds
cr3bp_tof_days, cr3bp_dv_total_ms and cr3bp_source (the CR3BP design that fixed the departure epoch).

The low-thrust tables (study 01 section 5) start from each candidate's cheapest reference impulsive
design (ephemeris model: of the problem of the cheapest CR3BP design), run the stage's suboptimal guess
and then the stage's collocation (``refine.collocation.optimise`` + ``validate_and_trim``, validated by
``low_thrust_stage._evaluate``) at ``low_thrust.collocation_intervals`` x 1, 2, 4, each level started from
the previous one, until the validated dV moves < 0.05 m/s (``mesh_dv_ms``: the dV per level,
``mesh_converged``, ``intervals``). The encounter is the guess's; ``--enc-step-days`` adds a pattern
search of the encounter epoch with the departure epoch held (a TOF change). Not built: an encounter epoch
free as an NLP variable of the collocation (the stage's ``optimise`` fixes it; on 2011 GA L1 departure 3
the held-departure search found every shifted epoch 16-36 m/s dearer at 0.06-0.125 d: the epoch is pinned
by the geometry there).

Cost measured at 9840f71 + work in progress, on the 2-core machine beside a full pipeline run (so the
figures are upper bounds): CR3BP 27-35 s of CPU for a candidate where nothing converges, 55-95 s where
designs exist (about 5,500 corrector calls and up to 155 polishes; the stage spends 1-6 s), so about 8
CPU-hours for the 551 candidates of the 2019 sample; ephemeris model 71 s per problem (GA 50 s of it);
low thrust 6-8 s per row at the guess's encounter (x 1, 2 mesh levels), about 35 s more with the
encounter search on.

Units: m/s for dV, days for durations, TDB Julian dates for epochs; CR3BP non-dimensional synodic and
ephemeris-model km, km/s, s past J2000 TDB inside.
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
if str(REPO / "workflow") not in sys.path:      # this checkout's package, not the one installed elsewhere
    sys.path.insert(0, str(REPO / "workflow"))

import neoflyby                    # noqa: E402,F401  before numpy: it pins the BLAS/SIMD kernels (_cpu_kernels)
import numpy as np                 # noqa: E402
import pandas as pd                # noqa: E402
import pyarrow as pa               # noqa: E402
import pyarrow.parquet as pq       # noqa: E402

from neoflyby import artifacts     # noqa: E402
from neoflyby.impulsive.stage import KEY   # noqa: E402
from neoflyby.io import file_sha256   # noqa: E402

DV_CEILING_MS = 100.0              # m/s: the reference's search ceiling of the total dV
TOF_CEILING_DAYS = 150.0           # days: the reference's search ceiling of the TOF
TOF_LIMITS_DAYS = (100.0, 110.0, 120.0, 130.0, 140.0, 150.0)   # TOF limits at which the CR3BP front is polished
META_KEY = b"design_reference"
PAIR = ["designation", "lpoint"]
DV_TOL_MS = 1e-9                   # the stage's tolerance on dV <= dv_max (m/s)
TOF_TOL_DAYS = 1e-6                # the stage's tolerance on TOF <= tof_max (days)
FRONT_TOL_MS = 1e-3                # a front point must be cheaper than every faster one by more than this (m/s)
ROW_COLS = ["dv_total_ms", "dv1_ms", "dv2_ms", "n_impulses", "t_dv2_days", "tof_days", "departure_tdb_jd",
            "encounter_tdb_jd", "miss_km", "source"]
VEC_COLS = [f"dv{k}_{ax}_{c}_ms" for ax in ("syn", "in") for k in (1, 2) for c in "xyz"]
STAT_COLS = ["corrector_calls", "polish_runs", "n_converged", "n_rejected_reprop", "n_outside_window", "wall_s",
             "cpu_s"]


# ------------------------------------------------------------------------------------------------- files
# the judge's input helpers serve the builder too (one definition of a run directory and of a bad input)
if str(Path(__file__).resolve().parent) not in sys.path:
    sys.path.insert(0, str(Path(__file__).resolve().parent))
from design_quality import InputError, run_dir  # noqa: E402


def artifact_file(results: str | Path, name: str) -> Path:
    """Path of the artifact ``name`` (``neoflyby.artifacts`` registry) of the run at ``results``."""
    return run_dir(results) / artifacts.path(name)


def read_table(path: str | Path, what: str = "", **kw) -> pd.DataFrame:
    """``pd.read_parquet(path)`` with an error that names the file (and what it should hold)."""
    path = Path(path)
    if not path.exists():
        raise InputError(f"{path}: missing{' (' + what + ')' if what else ''}")
    try:
        return pd.read_parquet(path, **kw)
    except Exception as e:      # noqa: BLE001 - any reader failure is reported with the file's name
        raise InputError(f"{path}: unreadable Parquet ({type(e).__name__}: {e})") from e


def read_artifact_meta(path: str | Path) -> dict:
    """The neoflyby provenance document of an artifact (``neoflyby.io.read_meta``), {} when absent."""
    from neoflyby.io import read_meta

    try:
        return read_meta(path)
    except Exception as e:      # noqa: BLE001
        raise InputError(f"{path}: unreadable Parquet metadata ({type(e).__name__}: {e})") from e


def write_atomic(df: pd.DataFrame, path: Path, meta: dict) -> None:
    """Write ``df`` to ``path`` (Parquet, ``meta`` as JSON under :data:`META_KEY`) via a temporary file in the
    same directory and a rename, so that a chunk file either exists complete or not at all."""
    path.parent.mkdir(parents=True, exist_ok=True)
    table = pa.Table.from_pandas(df.reset_index(drop=True), preserve_index=False)
    md = dict(table.schema.metadata or {})
    md[META_KEY] = json.dumps(meta, sort_keys=True, default=str).encode()
    table = table.replace_schema_metadata(md)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        pq.write_table(table, tmp, compression="zstd")
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def read_meta(path: str | Path) -> dict:
    """The :data:`META_KEY` document of a file this script wrote ({} when absent)."""
    md = pq.read_schema(path).metadata or {}
    raw = md.get(META_KEY)
    return json.loads(raw) if raw else {}


def code_identity() -> dict:
    """Git commit of this checkout, the package files modified against it (read-only git calls), and which
    ``neoflyby`` package was imported."""
    import neoflyby

    def git(*a):
        try:
            return subprocess.run(["git", "-C", str(REPO), *a], capture_output=True, text=True, timeout=30,
                                  check=False).stdout
        except (OSError, subprocess.SubprocessError):
            return ""

    dirty = [ln[3:] for ln in git("status", "--porcelain", "--", "workflow/neoflyby").splitlines() if ln.strip()]
    diff = git("diff", "HEAD", "--", "workflow/neoflyby")
    return {"commit": git("rev-parse", "HEAD").strip(), "modified_package_files": dirty,
            "package_diff_sha256": hashlib.sha256(diff.encode()).hexdigest() if diff else "",
            "neoflyby": str(Path(neoflyby.__file__).resolve().parent),
            "package_version": getattr(neoflyby, "__version__", "")}


# ------------------------------------------------------------------------------------------------ sample
def feasible_pairs(cr: pd.DataFrame) -> pd.DataFrame:
    """The (designation, lpoint) pairs with at least one feasible CR3BP row."""
    return cr.loc[cr["feasible"].astype(bool), PAIR].drop_duplicates().reset_index(drop=True)


def _allocate(sizes: list[int], n: int) -> list[int]:
    """Equal shares of ``n`` draws over strata of ``sizes``, each capped by its size, the remainder handed on
    to the strata that still have rows (so small strata - the screened ones of one L-point - are fully
    represented)."""
    take = [0] * len(sizes)
    left = min(n, sum(sizes))
    while left > 0:
        open_ = [i for i, s in enumerate(sizes) if take[i] < s]
        share = max(1, left // len(open_))
        for i in open_:
            d = min(share, sizes[i] - take[i], left)
            take[i] += d
            left -= d
            if left == 0:
                break
    return take


def build_sample(cands: pd.DataFrame, cr: pd.DataFrame, reach: pd.DataFrame, seed: int, n_infeasible: int = 150,
                 min_total: int = 200) -> pd.DataFrame:
    """The reference's candidates (study 01 section 4.1 candidates; issue 32 point 1).

    Every candidate (all encounters and departure indices) of every (designation, lpoint) pair that has a
    feasible CR3BP row in the run, plus a seeded random sample of the other candidates, stratified by
    L-point and by whether the run's reach screen skipped them (equal shares per stratum, capped by its
    size), at least ``n_infeasible`` of them and enough to make ``min_total`` in all. Columns: the key,
    ``stratum``, ``run_feasible``, ``run_dv_total_ms`` (m/s), ``run_tof_days`` (days), ``screened``,
    ``reach_ratio``, sorted by key."""
    c = cands[KEY].drop_duplicates().merge(
        reach[KEY + ["screened", "reach_ratio"]], on=KEY, how="left", validate="one_to_one")
    c = c.merge(cr[KEY + ["feasible", "dv_total_ms", "tof_days"]], on=KEY, how="left", validate="one_to_one")
    c["screened"] = c["screened"].fillna(False).astype(bool)
    c["feasible"] = c["feasible"].fillna(False).astype(bool)
    pairs = feasible_pairs(cr).assign(_pair=True)
    c = c.merge(pairs, on=PAIR, how="left")
    in_pair = c["_pair"].fillna(False).astype(bool).to_numpy()
    c = c.drop(columns="_pair")
    first = c[in_pair].assign(stratum="feasible pair")
    rest = c[~in_pair].sort_values(KEY).reset_index(drop=True)
    strata = [(lp, scr) for lp in sorted(rest["lpoint"].unique()) for scr in (False, True)]
    groups = [rest[(rest["lpoint"] == lp) & (rest["screened"] == scr)] for lp, scr in strata]
    n = max(int(n_infeasible), int(min_total) - len(first))
    take = _allocate([len(g) for g in groups], n)
    rng = np.random.default_rng(int(seed))
    picked = []
    for (lp, scr), g, k in zip(strata, groups, take):
        if k:
            idx = np.sort(rng.choice(len(g), size=k, replace=False))
            picked.append(g.iloc[idx].assign(stratum=f"infeasible {lp} {'screened' if scr else 'searched'}"))
    out = pd.concat([first] + picked, ignore_index=True)
    out = out.rename(columns={"feasible": "run_feasible", "dv_total_ms": "run_dv_total_ms",
                              "tof_days": "run_tof_days"})
    out.loc[~out["run_feasible"], ["run_dv_total_ms", "run_tof_days"]] = np.nan
    cols = KEY + ["stratum", "run_feasible", "run_dv_total_ms", "run_tof_days", "screened", "reach_ratio"]
    return out[cols].sort_values(KEY).reset_index(drop=True)


def cmd_sample(a) -> int:
    files = {n: artifact_file(a.results, n) for n in ("candidates", "impulsive_cr3bp", "impulsive_reach")}
    cands = read_table(files["candidates"], "prune candidates")
    cr = read_table(files["impulsive_cr3bp"], "impulsive CR3BP rows")
    reach = read_table(files["impulsive_reach"], "reach screen rows")
    s = build_sample(cands, cr, reach, a.seed, a.n_infeasible, a.min_total)
    counts = s["stratum"].value_counts().sort_index()
    meta = {"what": "design reference sample (issue 32 point 1)", "command": sys.argv, "seed": a.seed,
            "n_infeasible": a.n_infeasible, "min_total": a.min_total,
            "source_run": str(run_dir(a.results)), "inputs": {n: {"file": str(f), "sha256": file_sha256(f)}
                                                              for n, f in files.items()},
            "counts": {str(k): int(v) for k, v in counts.items()}, "code": code_identity()}
    write_atomic(s, Path(a.out), meta)
    print(f"sample of {len(s)} candidates from {run_dir(a.results)} (seed {a.seed}):")
    for k, v in counts.items():
        print(f"  {k}: {v}")
    print(f"  (designation, lpoint) pairs: {s[PAIR].drop_duplicates().shape[0]}, of them feasible in the run: "
          f"{s.loc[s['run_feasible'], PAIR].drop_duplicates().shape[0]}; feasible rows {int(s['run_feasible'].sum())}")
    print(f"wrote {a.out}")
    return 0


# ------------------------------------------------------------------------------------ run settings
def run_settings(results) -> dict:
    """The CR3BP impulsive stage's configuration of the run (provenance of impulsive/cr3bp.parquet):
    ``settings`` (the ``impulsive`` section), ``mu``, ``length_unit_km``, ``window`` [start_utc, end_utc],
    and ``model`` (the ``ephemeris_model`` section, from impulsive/ephemeris.parquet when it exists, else
    from config/config.yaml)."""
    f = artifact_file(results, "impulsive_cr3bp")
    if not f.exists():
        raise InputError(f"{f}: missing (impulsive CR3BP rows: their provenance holds the stage's settings)")
    cfg = read_artifact_meta(f).get("config") or {}
    if "settings" not in cfg and isinstance(cfg.get("search"), dict):   # a table selected from the search rows
        cfg = cfg["search"]
    need = ("settings", "mu", "length_unit_km", "window")
    if any(k not in cfg for k in need):
        raise InputError(f"{f}: provenance config lacks {[k for k in need if k not in cfg]}")
    out = {k: cfg[k] for k in need}
    fe = artifact_file(results, "impulsive_ephemeris")
    ce = (read_artifact_meta(fe).get("config") or {}) if fe.exists() else {}
    model = ce.get("model") or (ce.get("search") or {}).get("model")
    if model is None:
        import yaml

        from neoflyby.config import validate_config

        cfg_file = run_dir(results) / "config" / "config.yaml"
        if not cfg_file.exists():
            cfg_file = REPO / "config" / "config.yaml"
        model = validate_config(yaml.safe_load(cfg_file.read_text()))["ephemeris_model"]
        out["model_from"] = str(cfg_file)
    else:
        out["model_from"] = str(fe)
    out["model"] = model
    return out


def window_tdb_jd(window) -> tuple[float, float]:
    """The configured window (UTC strings) as TDB Julian dates."""
    from neoflyby.ingest.rulectx import window_tdb_jd as w

    return w(window[0], window[1])


def problem_inputs(results, designations) -> tuple[pd.DataFrame, dict]:
    """(departures indexed by (lpoint, departure_index), ephemeris blocks by (designation, ca_tdb_jd)) of the
    run, the ephemerides read only for ``designations``."""
    fd, fe = artifact_file(results, "departures"), artifact_file(results, "ephemerides")
    dep = read_table(fd, "halo departure points").set_index(["lpoint", "departure_index"])
    eph = read_table(fe, "asteroid ephemerides", filters=[("designation", "in", sorted(set(designations)))])
    return dep, dict(tuple(eph.groupby(["designation", "ca_tdb_jd"], sort=False)))


def departure_row(dep: pd.DataFrame, c) -> pd.Series:
    d = dep.loc[(c["lpoint"], int(c["departure_index"]))]
    return pd.Series(d, index=d.index)


# --------------------------------------------------------------------------------------- search parts
class Counter:
    """Corrector calls, polish runs and CPU seconds per search phase of one candidate's search."""

    def __init__(self):
        self.calls = 0
        self.polish = 0
        self.phase_s: dict[str, float] = {}
        self._t = None

    def phase(self, name: str) -> None:
        """Close the running phase and start ``name`` (CPU seconds, ``time.process_time``)."""
        now = time.process_time()
        if self._t is not None:
            self.phase_s[self._t[0]] = self.phase_s.get(self._t[0], 0.0) + now - self._t[1]
        self._t = (name, now) if name else None

    def stats(self) -> dict:
        self.phase("")
        return {f"cpu_{k}_s": v for k, v in self.phase_s.items()}


def solve(cnt: Counter, st, m1, two, t2_rel, m2, guess=None):
    """``search.solve_fixed`` (one corrector run; magnitudes m/s, t2_rel model time after departure), counted."""
    from neoflyby.impulsive import search

    cnt.calls += 1
    return search.solve_fixed(st, float(m1), bool(two), float(t2_rel), float(m2), guess=guess)


def one_impulse_min(cnt: Counter, st, step_ms: float, tol_ms: float = 0.05):
    """The smallest |dv1| (m/s) with a converged one-impulse flyby from ``st.v_unstable``: the scan every
    ``step_ms`` then bisection of ``search.one_impulse_min``, with its corrector calls counted."""
    prev, found, m = 0.0, None, step_ms
    while m <= st.dv_max_ms + 1e-9:
        s = solve(cnt, st, m, False, 0.0, 0.0)
        if s.ok:
            found = s
            break
        prev, m = m, m + step_ms
    if found is None:
        return None
    lo, hi = prev, found.mag1_ms
    while hi - lo > tol_ms:
        mid = 0.5 * (lo + hi)
        s = solve(cnt, st, mid, False, 0.0, 0.0)
        if s.ok:
            found, hi = s, mid
        else:
            lo = mid
    return found


def tilted_starts(st, tilt_rad: float) -> list:
    """(elevation, azimuth) of the unstable direction and of it tilted by ``tilt_rad`` up, down, left, right."""
    from neoflyby.impulsive import corrector as dc

    e0, th0 = dc.angles_of(st.v_unstable)
    return [(e0, th0), (e0 + tilt_rad, th0), (e0 - tilt_rad, th0), (e0, th0 + tilt_rad), (e0, th0 - tilt_rad)]


def with_direction(st, e, th):
    """``st`` with its first-impulse start direction at elevation ``e``, azimuth ``th`` (rad)."""
    from neoflyby.impulsive import corrector as dc

    return dataclasses.replace(st, v_unstable=dc.dv_vector(1.0, e, th))


def capped(st, tof_cap_days: float, day: float):
    """``st`` with its TOF limit (corrector scan window and polish bound) at ``tof_cap_days`` days; ``day``:
    one day in model time units."""
    return dataclasses.replace(st, tof_max=tof_cap_days * day)


def polish_round(cnt: Counter, st, sol, max_iter: int, rounds: int = 3):
    """``search.polish`` from ``sol``; restarted from its own result (at most ``rounds`` runs in all) while
    SLSQP stopped on its iteration limit and the restart still gains > 1e-3 m/s. Returns the cheapest
    converged polish or None."""
    from neoflyby.impulsive import search

    best = None
    start = sol
    for _ in range(rounds):
        cnt.polish += 1
        p = search.polish(st, start, max_iter=max_iter)
        if p is None:
            break
        gain = best is None or p.total_ms < best.total_ms - 1e-3
        if best is None or p.total_ms < best.total_ms:
            best = p
        if not gain or p.iterations < max_iter:
            break
        start = p
    return best


def polish_starts(st, pool: list, n_basins: int) -> list:
    """The cheapest solution of each of the ``n_basins`` cheapest (TOF, encounter) basins (``search.basins``),
    one- and two-impulse solutions separately (a polish keeps the number of impulses)."""
    from neoflyby.impulsive import search

    out = []
    for two in (False, True):
        sols = [s for s in pool if s.two == two]
        if sols:
            out += search.basins(st, sols)[:n_basins]
    return out


# --------------------------------------------------------------------------------------- Pareto front
def pareto_mask(dv: np.ndarray, tof: np.ndarray, tol_ms: float = FRONT_TOL_MS) -> np.ndarray:
    """Designs on the (dV, TOF) Pareto front (both minimised): sorted by TOF (then dV), a design is kept
    when it is cheaper by more than ``tol_ms`` (m/s) than every design at most as long. The best design
    under any (dv_max, tof_max) is then the cheapest front design with tof <= tof_max, to ``tol_ms``."""
    dv, tof = np.asarray(dv, float), np.asarray(tof, float)
    keep = np.zeros(dv.size, bool)
    best = np.inf
    for i in np.lexsort((dv, tof)):
        if dv[i] < best - tol_ms:
            keep[i] = True
            best = dv[i]
    return keep


def verified_front(recs: list[dict], verify, miss_max_km: float) -> tuple[list[dict], int]:
    """The Pareto front of ``recs`` (dicts with dv_total_ms, tof_days) whose every design passed ``verify``
    (rec -> re-propagated miss, km) below ``miss_max_km``: designs are re-propagated lazily, front
    candidates only, and a failure is dropped and the front recomputed. Returns (front, rejected count)."""
    alive = list(recs)
    rejected = 0
    while alive:
        m = pareto_mask([r["dv_total_ms"] for r in alive], [r["tof_days"] for r in alive])
        front = [r for r, k in zip(alive, m) if k]
        bad = []
        for r in front:
            if "miss_km" not in r:
                r["miss_km"] = float(verify(r))
            if not (r["miss_km"] < miss_max_km):
                bad.append(id(r))
        if not bad:
            return sorted(front, key=lambda r: r["tof_days"]), rejected
        rejected += len(bad)
        alive = [r for r in alive if id(r) not in bad]
    return [], rejected


def best_under(front: pd.DataFrame, dv_max_ms: float, tof_max_days: float) -> pd.DataFrame:
    """Per candidate the cheapest found design with dV <= ``dv_max_ms`` (m/s) and TOF <= ``tof_max_days``
    (days), within the stage's tolerances."""
    f = front[front["found"].astype(bool)]
    f = f[(f["dv_total_ms"] <= dv_max_ms + DV_TOL_MS) & (f["tof_days"] <= tof_max_days + TOF_TOL_DAYS)]
    return f.sort_values(KEY + ["dv_total_ms", "tof_days"]).drop_duplicates(KEY).reset_index(drop=True)


# ------------------------------------------------------------------------------------------ CR3BP
def cr3bp_record(st, sol, source: str, u: dict):
    """A design dict of a CR3BP solution (study 01 section 4.1), after ``stage.as_flown``: magnitudes m/s,
    durations days, epochs TDB JD, impulse vectors m/s (synodic and ECLIPJ2000 axes); ``_sol`` keeps it."""
    from neoflyby.impulsive.stage import as_flown

    s = as_flown(sol, st.t0)
    tof_days = float(s.tof * u["T_days"])
    two = s.mag2_ms > 0
    t2_days = float((s.t2 - st.t0) * u["T_days"]) if two else np.nan
    rec = {"dv_total_ms": float(s.total_ms), "dv1_ms": float(s.mag1_ms), "dv2_ms": float(s.mag2_ms),
           "n_impulses": 2 if two else 1, "t_dv2_days": t2_days, "tof_days": tof_days,
           "departure_tdb_jd": float(s.t_enc) - tof_days, "encounter_tdb_jd": float(s.t_enc), "source": source,
           "_sol": s}
    dv1, dv2 = s.dv1 / st.dv_unit, s.dv2 / st.dv_unit
    for k, v in ((1, dv1), (2, dv2)):
        for c, x in zip("xyz", v):
            rec[f"dv{k}_syn_{c}_ms"] = float(x)
    return rec, dv1, dv2


def add_inertial(rec: dict, dv1, dv2) -> None:
    """The impulse vectors of ``rec`` in ECLIPJ2000 axes at their epochs (m/s), as the stage stores them."""
    from neoflyby.flyby_problem import synodic_vector_to_inertial

    t2 = rec["departure_tdb_jd"] + (rec["t_dv2_days"] if rec["n_impulses"] == 2 else 0.0)
    for k, v, t in ((1, dv1, rec["departure_tdb_jd"]), (2, dv2, t2)):
        for c, x in zip("xyz", synodic_vector_to_inertial(v, t)):
            rec[f"dv{k}_in_{c}_ms"] = float(x)


def cr3bp_search(st, p: dict, budget: int, seed: int, tilt: float, tof_caps, n_basins: int, day: float,
                 polish_iter: int, cnt: Counter, stage_seed: int) -> list[tuple]:
    """Every converged solution of the high-effort CR3BP search of one candidate (study 01 section 4.1),
    as (Solution, source) pairs; ``st`` is the Setup at the ceiling (100 m/s, 150 days).

    0. The stage's own search (``search.design`` with the stage's sizes and seed ``stage_seed``) at the
       ceiling, so that the reference is never worse than the stage's path at the same seed.
    1. NSGA-II (``search.ga_search``) with ``budget`` times the stage's evaluations (population x2,
       generations x budget/2), seed ``seed``; every converged individual is kept.
    2. One impulse, multi-start: |dv1| every 2 m/s up to the ceiling from the unstable direction and four
       directions tilted by ``tilt`` rad, and the scan + bisection minimum from each of the five.
    3. Two impulses on a grid: t_dv2 in {0.1, 0.3, 0.5, 0.7, 0.9} x TOF limit, |dv1| in {5, 20, 40, 60, 80},
       |dv2| in {5, 15, 30, 50} m/s (sum <= ceiling), from the unstable direction.
    Steps 2-3 run for the TOF ceiling and again with each TOF limit of ``tof_caps`` (days) as the
    corrector's window, which reaches the shorter-TOF families of the front.
    4. Polish (``search.polish``, ``polish_iter`` SLSQP iterations, repeated while it gains) from the cheapest
       solution of each of the ``n_basins`` cheapest basins (``search.basins``, one and two impulses
       separately), with the ceiling's TOF bound; and with each cap's, from the basins inside it and the
       ``n_basins // 2`` cheapest beyond it (started at the bound), so that the front is polished at every
       TOF limit of ``tof_caps``, not only at the ceiling."""
    from neoflyby.impulsive import search

    pool = []

    def keep(sol, source):
        if sol is not None and sol.ok and sol.total_ms <= st.dv_max_ms + DV_TOL_MS:
            pool.append((sol, source))

    cnt.phase("stage")
    effort = search.Effort(p["ga_pop_size"], p["ga_n_gen"], p["one_impulse_step_ms"], p.get("polish", True),
                           p.get("polish_basins", 1), p.get("polish_tilt_rad", 0.0),
                           (p.get("grid_directions", 0), p.get("grid_magnitudes_ms", [1.0]), p.get("grid_best", 1)))
    best, info = search.design(st, effort, stage_seed)   # a run's settings of any age: absent keys are off
    cnt.calls += int(info.get("n_eval") or 0)
    cnt.polish += int(info.get("polish_starts") or 0)
    keep(best, "stage search")
    cnt.phase("ga")
    ga, n, conv = search.ga_search(st, 2 * p["ga_pop_size"], max(1, p["ga_n_gen"] * budget // 2), seed)
    cnt.calls += n
    pool += [(s, "ga") for s in conv]
    setups = [(TOF_CEILING_DAYS, st)] + [(c, capped(st, c, day)) for c in tof_caps if c < TOF_CEILING_DAYS]
    for cap, sc in setups:
        tag = "" if cap >= TOF_CEILING_DAYS else f" tof<={cap:g}"
        cnt.phase("one_impulse")
        for j, (e, th) in enumerate(tilted_starts(sc, tilt)):
            how = "one-impulse" if j == 0 else "one-impulse tilted"
            for m in np.arange(2.0, sc.dv_max_ms + 1e-9, 2.0):
                keep(solve(cnt, sc, m, False, 0.0, 0.0, guess=(e, th, 0.0, 0.0, sc.tof_max)), how + " scan" + tag)
            keep(one_impulse_min(cnt, with_direction(sc, e, th), p["one_impulse_step_ms"]), how + " min" + tag)
        cnt.phase("grid")
        for f in (0.1, 0.3, 0.5, 0.7, 0.9):
            for m1 in (5.0, 20.0, 40.0, 60.0, 80.0):
                for m2 in (5.0, 15.0, 30.0, 50.0):
                    if m1 + m2 <= sc.dv_max_ms:
                        keep(solve(cnt, sc, m1, True, f * sc.tof_max, m2), "two-impulse grid" + tag)
    cnt.phase("polish")
    found = [s for s, _ in pool]
    for cap, sc in setups:
        tag = "" if cap >= TOF_CEILING_DAYS else f" tof<={cap:g}"
        # under a cap: the basins inside it first, then those beyond it (SLSQP starts them clipped to the bound)
        inside = [s for s in found if s.tof <= sc.tof_max * (1 + 1e-9)]
        starts = polish_starts(sc, inside, n_basins)
        if cap < TOF_CEILING_DAYS:
            starts += polish_starts(sc, [s for s in found if s.tof > sc.tof_max * (1 + 1e-9)], max(1, n_basins // 2))
        for s in starts:
            keep(polish_round(cnt, sc, s, polish_iter), "polish" + tag)
    cnt.phase("")
    return pool


def cr3bp_grid_search(st, p: dict, a, tof_caps, n_basins: int, day: float, polish_iter: int, cnt: Counter) -> list:
    """The grid-start supplement of the reference (issue 33: the stage's unstable-direction starts missed whole
    flyby families - 2010 XC15 and 1999 AN10 from L1 - that an independent search found): the one-impulse
    corrector from the ``a.grid_best`` trajectories closest to the track of a grid of ``a.grid_directions``
    directions x ``a.grid_magnitudes`` (m/s) (``search.grid_one_impulse_caps``, four times the stage's default
    directions and twice its magnitudes), at the TOF ceiling and at each cap of ``tof_caps`` (each grid
    trajectory flown once, to the ceiling, and ranked over its prefix up to each cap: chunk 0 was built with
    a fresh flight per cap, ``search.grid_one_impulse`` per setup: on 1999 AN10 L2 departure 2 the grid
    starts took 19 s of CPU that way, 6.5 s this way, the whole candidate 32 s and 22 s), then the polish of
    :func:`cr3bp_search` (step 4) from their basins. (Solution, source) pairs."""
    from neoflyby.impulsive import search

    pool = []

    def keep(sol, source):
        if sol is not None and sol.ok and sol.total_ms <= st.dv_max_ms + DV_TOL_MS:
            pool.append((sol, source))

    setups = [(TOF_CEILING_DAYS, st)] + [(c, capped(st, c, day)) for c in tof_caps if c < TOF_CEILING_DAYS]
    cnt.phase("grid starts")
    per_cap, n = search.grid_one_impulse_caps([sc for _, sc in setups], a.grid_directions, a.grid_magnitudes,
                                              a.grid_best)
    cnt.calls += n          # grid trajectories ranked (flown once per process and departure point since 19c2e2a)
    for (cap, _), sols in zip(setups, per_cap):
        tag = "" if cap >= TOF_CEILING_DAYS else f" tof<={cap:g}"
        for sol in sols:
            keep(sol, "grid start" + tag)
    cnt.phase("polish")
    found = [s for s, _ in pool]
    for cap, sc in setups:
        tag = "" if cap >= TOF_CEILING_DAYS else f" tof<={cap:g}"
        for s in polish_starts(sc, [s for s in found if s.tof <= sc.tof_max * (1 + 1e-9)], n_basins):
            keep(polish_round(cnt, sc, s, polish_iter), "grid polish" + tag)
    cnt.phase("")
    return pool


def cr3bp_candidate(c, dep: pd.DataFrame, groups: dict, cfg: dict, a, grid: bool = False) -> list[dict]:
    """The reference rows of one sampled candidate ``c``: its verified (dV, TOF) Pareto front within the
    ceiling, or one ``found=False`` row; the Setup is built exactly as ``stage.design_cr3bp`` builds it."""
    from neoflyby.cr3bp.stage import units
    from neoflyby.flyby_problem import FlybyProblem
    from neoflyby.flyby_problem import reprop_miss_cr3bp
    from neoflyby.impulsive import search
    from neoflyby.interpolation import hermite
    from neoflyby.seeds import candidate_seed

    t_wall, t_cpu = time.perf_counter(), time.process_time()
    p, mu, L = cfg["settings"], float(cfg["mu"]), float(cfg["length_unit_km"])
    u = units(L)
    w0, w1 = window_tdb_jd(cfg["window"])
    key = (c["designation"], c["ca_tdb_jd"])
    if key not in groups:
        raise InputError(f"no ephemeris block for {key[0]} at TDB JD {key[1]} in the run's ephemerides")
    pr = FlybyProblem.cr3bp(departure_row(dep, c), groups[key], mu, L)
    st = search.Setup.from_problem(pr, DV_CEILING_MS, TOF_CEILING_DAYS)
    cnt = Counter()
    seed = candidate_seed(a.seed, c)
    tilt = a.tilt_rad if a.tilt_rad is not None else (p.get("polish_tilt_rad") or 0.2)
    if grid:
        pool = cr3bp_grid_search(st, p, a, a.tof_caps, a.polish_basins, pr.day, a.polish_iter, cnt)
    else:
        pool = cr3bp_search(st, p, a.budget, seed, tilt, a.tof_caps, a.polish_basins, pr.day, a.polish_iter, cnt,
                            candidate_seed(p["seed"], c))
    recs, outside = [], 0
    for sol, src in pool:
        rec, dv1, dv2 = cr3bp_record(st, sol, src, u)
        if rec["tof_days"] > TOF_CEILING_DAYS + TOF_TOL_DAYS or rec["dv_total_ms"] > DV_CEILING_MS + DV_TOL_MS:
            continue
        if not (w0 <= rec["departure_tdb_jd"] <= w1):
            outside += 1
            continue
        rec["_dv"] = (dv1, dv2)
        recs.append(rec)

    def verify(rec):
        s = rec["_sol"]
        P, _ = hermite(st.ast_t, st.ast_X, st.ast_V, s.t_enc)
        _, miss_nd = reprop_miss_cr3bp(st.s0, s.dv1, s.t2, s.dv2, s.tof, mu, P)
        return miss_nd * L

    front, rejected = verified_front(recs, verify, float(p["miss_max_km"]))
    for r in front:
        add_inertial(r, *r["_dv"])
    stats = {"corrector_calls": cnt.calls, "polish_runs": cnt.polish, "n_converged": len(pool),
             "n_rejected_reprop": rejected, "n_outside_window": outside,
             "wall_s": time.perf_counter() - t_wall, "cpu_s": time.process_time() - t_cpu, **cnt.stats()}
    return finish_rows(c, front, stats)


def finish_rows(c, front: list[dict], stats: dict, extra: dict | None = None) -> list[dict]:
    """Rows of one candidate: its front designs (private ``_`` fields dropped) or a single ``found=False``
    row, each with the key, ``extra`` and the search statistics."""
    base = {k: c[k] for k in KEY}
    base.update(extra or {})
    if not front:
        return [{**base, "found": False, **stats}]
    return [{**base, "found": True, **{k: v for k, v in r.items() if not k.startswith("_")}, **stats} for r in front]


def rows_frame(rows: list[dict], extra_cols=()) -> pd.DataFrame:
    """The rows as a table with every design column present (NaN where a row has none; the impulse vectors
    only in the impulsive tables)."""
    df = pd.DataFrame(rows)
    vec = VEC_COLS if any(c in df.columns for c in VEC_COLS) else []
    for col in ["found"] + ROW_COLS + vec + list(extra_cols) + STAT_COLS:
        if col not in df.columns:
            df[col] = np.nan
    df["found"] = df["found"].astype(bool)
    df["source"] = df["source"].astype(object).where(df["source"].notna(), "").astype(str)
    lead = KEY + list(extra_cols) + ["found"] + ROW_COLS
    return df[lead + [c for c in df.columns if c not in lead]]


# --------------------------------------------------------------------------------------- chunking
def chunk_path(out: Path, model: str, k: int, n: int) -> Path:
    return out / f"{model}_chunk_{k:03d}_of_{n:03d}.parquet"


def chunk_rows(todo: pd.DataFrame, k: int, n: int) -> pd.DataFrame:
    """Chunk ``k`` of ``n``: rows k, k + n, ... of ``todo`` in key order (every row in exactly one chunk; a
    chunk takes a share of every asteroid's candidates, whose costs are alike)."""
    if not 0 <= k < n:
        raise InputError(f"--chunk {k} outside 0..{n - 1}")
    by = KEY + [c for c in ("departure_tdb_jd",) if c in todo.columns]   # ephemeris: several epochs per key
    return todo.sort_values(by, kind="mergesort").reset_index(drop=True).iloc[k::n]


def run_chunks(model: str, todo: pd.DataFrame, a, one, extra_cols=(), meta_extra=None) -> int:
    """Run ``one(row) -> rows`` over the chunk(s) of ``todo`` asked for, one Parquet per chunk, skipping
    chunks already written."""
    out = Path(a.out)
    ks = [a.chunk] if a.chunk is not None else range(a.of)
    ident = code_identity()
    for k in ks:
        path = chunk_path(out, model, k, a.of)
        if path.exists():
            print(f"{path}: already written, skipped", flush=True)
            continue
        part = chunk_rows(todo, k, a.of)
        rows, t0, c0 = [], time.perf_counter(), time.process_time()
        for i, (_, c) in enumerate(part.iterrows()):
            r = one(c)
            rows += r
            best = min((x["dv_total_ms"] for x in r if x["found"]), default=None)
            print(f"[chunk {k}/{a.of} {i + 1}/{len(part)} {time.perf_counter() - t0:.0f} s] {c['designation']} "
                  f"{c['lpoint']} dep {int(c['departure_index'])}: "
                  f"{'%d front designs, cheapest %.3f m/s' % (len(r), best) if best is not None else 'nothing found'}"
                  f" ({r[0]['corrector_calls']} corrector calls, {r[0]['polish_runs']} polishes, "
                  f"{r[0]['cpu_s']:.1f} s CPU)", flush=True)
        df = rows_frame(rows, extra_cols) if rows else pd.DataFrame(columns=KEY + ["found"] + ROW_COLS)
        meta = {"what": f"design reference, {model} (issue 32 point 1)", "command": sys.argv, "chunk": k,
                "of": a.of, "candidates": len(part), "dv_ceiling_ms": DV_CEILING_MS,
                "tof_ceiling_days": TOF_CEILING_DAYS, "code": ident, "chunk_wall_s": time.perf_counter() - t0,
                "chunk_cpu_s": time.process_time() - c0, "args": {k_: v for k_, v in vars(a).items() if k_ != "func"},
                **(meta_extra or {})}
        write_atomic(df, path, meta)
        print(f"wrote {path}: {len(part)} candidates, {len(df)} rows", flush=True)
    return 0


def read_sample(path) -> pd.DataFrame:
    s = read_table(path, "design reference sample")
    miss = [k for k in KEY if k not in s.columns]
    if miss:
        raise InputError(f"{path}: no key column(s) {miss}")
    return s


def cmd_cr3bp(a) -> int:
    sample = read_sample(a.sample)
    cfg = run_settings(a.results)
    dep, groups = problem_inputs(a.results, sample["designation"])
    grid = a.func is cmd_cr3bp_grid
    meta = {"settings": cfg, "sample": {"file": str(a.sample), "sha256": file_sha256(a.sample)}}
    if grid:
        meta["grid"] = {"directions": a.grid_directions, "magnitudes_ms": list(a.grid_magnitudes), "best": a.grid_best}
    return run_chunks("cr3bp_grid" if grid else "cr3bp", sample, a,
                      lambda c: cr3bp_candidate(c, dep, groups, cfg, a, grid=grid), meta_extra=meta)


def cmd_cr3bp_grid(a) -> int:
    return cmd_cr3bp(a)


# -------------------------------------------------------------------------------------- ephemeris
def read_designs(path) -> pd.DataFrame:
    """CR3BP reference designs: a frozen ``cr3bp.parquet`` or a directory of ``cr3bp_chunk_*`` files."""
    p = Path(path)
    if p.is_dir():
        files = sorted(p.glob("cr3bp_chunk_*.parquet")) + sorted(p.glob("cr3bp_grid_chunk_*.parquet"))
        if not files:
            raise InputError(f"{p}: no cr3bp_chunk_*.parquet files")
        return pd.concat([read_table(f) for f in files], ignore_index=True)
    df = read_table(p, "CR3BP reference designs or sample")
    grid = p.with_name("cr3bp_grid.parquet")
    if p.name == "cr3bp.parquet" and grid.exists():      # a frozen reference: its grid-start supplement too
        df = pd.concat([df, read_table(grid, "CR3BP reference, grid-start supplement")], ignore_index=True)
    return df


def ephemeris_problems(src: pd.DataFrame, results, tof_limits=(120.0, TOF_CEILING_DAYS)) -> pd.DataFrame:
    """The CR3BP designs whose departure epochs define the ephemeris-model problems (study 01 section 4.1:
    t_dep = t_enc - TOF_CR3BP). From a CR3BP reference: per candidate the best design within the dV
    ceiling under each TOF limit of ``tof_limits`` (days), distinct designs only (``cr3bp_source``
    "reference"). From a bare sample (no ``found`` column): the run's feasible CR3BP rows of its
    candidates (``cr3bp_source`` "run")."""
    if "found" not in src.columns:
        cr = read_table(artifact_file(results, "impulsive_cr3bp"), "impulsive CR3BP rows")
        d = cr[cr["feasible"].astype(bool)].merge(src[KEY], on=KEY, how="inner")
        return d.assign(cr3bp_source="run").reset_index(drop=True)
    picks = [best_under(src, DV_CEILING_MS, t).assign(_lim=t) for t in tof_limits]
    d = pd.concat(picks, ignore_index=True)
    d = d.sort_values(KEY + ["departure_tdb_jd", "_lim"]).drop_duplicates(KEY + ["departure_tdb_jd"])
    return d.drop(columns="_lim").assign(cr3bp_source="reference").reset_index(drop=True)


def eph_record(st, sol, source: str, t_dep_jd: float) -> dict:
    """A design dict of an ephemeris-model solution after ``stage.as_flown`` (m/s, days, TDB JD)."""
    from neoflyby import timescales as ts
    from neoflyby.impulsive.stage import as_flown

    s = as_flown(sol, st.t0)
    two = s.mag2_ms > 0
    rec = {"dv_total_ms": float(s.total_ms), "dv1_ms": float(s.mag1_ms), "dv2_ms": float(s.mag2_ms),
           "n_impulses": 2 if two else 1, "t_dv2_days": float((s.t2 - st.t0) / 86400.0) if two else np.nan,
           "tof_days": float(s.tof / 86400.0), "departure_tdb_jd": float(t_dep_jd),
           "encounter_tdb_jd": float(ts.et_to_jd(s.t_enc)), "source": source, "_sol": s}
    for k, v in ((1, s.dv1), (2, s.dv2)):
        for c, x in zip("xyz", v * 1e3):
            rec[f"dv{k}_in_{c}_ms"] = float(x)
    return rec


def ephemeris_search(st, c, p: dict, pe: dict, budget: int, seed: int, tilt: float, n_basins: int,
                     polish_iter: int, cnt: Counter) -> list[tuple]:
    """Every converged solution of the high-effort ephemeris-model search of one problem (study 01 section
    4.1, departure epoch fixed), as (Solution, source) pairs; ``c``: the CR3BP design (m/s, days).

    1. The CR3BP solution continued by the polish (``stage.warm_design``).
    2. NSGA-II with ``budget`` times the stage's evaluations (ephemeris_model ga_pop_size x ga_n_gen:
       population x2, generations x budget/2), seeded with the CR3BP design's (t_dv2, |dv1|, |dv2|).
    3. One-impulse minima (scan + bisection) from the CR3BP design's direction and four tilted by ``tilt``.
    4. Two impulses on a grid: t_dv2 in {0.25, 0.5, 0.75} x TOF_CR3BP, |dv1| in {5, 20, 40, 60}, |dv2| in
       {5, 20} m/s.
    5. Polish (``search.polish``, repeated while it gains) from the cheapest solution of each of the
       ``n_basins`` cheapest basins, one and two impulses separately."""
    from neoflyby.impulsive import search
    from neoflyby.impulsive.stage import warm_design

    pool = []

    def keep(sol, source):
        if sol is not None and sol.ok and sol.total_ms <= st.dv_max_ms + DV_TOL_MS:
            pool.append((sol, source))

    cnt.phase("warm")
    cnt.polish += 1
    warm, _ = warm_design(st, c, p)
    keep(warm, "warm")
    two = bool(c["n_impulses"] == 2 and c["dv2_ms"] > 0)
    t2_guess = (c["t_dv2_days"] if two else 0.5 * c["tof_days"]) * 86400.0
    cnt.phase("ga")
    ga, n, conv = search.ga_search(st, 2 * pe["ga_pop_size"], max(1, pe["ga_n_gen"] * budget // 2), seed,
                                   seeds=[[t2_guess, c["dv1_ms"], c["dv2_ms"]]])
    cnt.calls += n
    pool += [(s, "ga") for s in conv]
    cnt.phase("one_impulse")
    for j, (e, th) in enumerate(tilted_starts(st, tilt)):
        keep(one_impulse_min(cnt, with_direction(st, e, th), p["one_impulse_step_ms"]),
             "one-impulse min" if j == 0 else "one-impulse tilted min")
    tof_cr = float(c["tof_days"]) * 86400.0
    cnt.phase("grid")
    for f in (0.25, 0.5, 0.75):
        for m1 in (5.0, 20.0, 40.0, 60.0):
            for m2 in (5.0, 20.0):
                keep(solve(cnt, st, m1, True, f * tof_cr, m2), "two-impulse grid")
    cnt.phase("polish")
    for s in polish_starts(st, [s for s, _ in pool], n_basins):
        keep(polish_round(cnt, st, s, polish_iter), "polish")
    cnt.phase("")
    return pool


def ephemeris_candidate(c, dep: pd.DataFrame, groups: dict, cfg: dict, a) -> list[dict]:
    """The ephemeris-model reference rows of one CR3BP design ``c``: the verified (dV, TOF) Pareto front from
    its departure epoch, or one ``found=False`` row; the Setup as ``stage.design_ephemeris`` builds it."""
    from neoflyby.dynamics import nbody
    from neoflyby.flyby_problem import FlybyProblem
    from neoflyby.flyby_problem import reprop_miss_nbody
    from neoflyby.impulsive import search
    from neoflyby.interpolation import hermite
    from neoflyby.seeds import candidate_seed

    t_wall, t_cpu = time.perf_counter(), time.process_time()
    p, pe = cfg["settings"], cfg["model"]
    key = (c["designation"], c["ca_tdb_jd"])
    if key not in groups:
        raise InputError(f"no ephemeris block for {key[0]} at TDB JD {key[1]} in the run's ephemerides")
    t_dep = float(c["departure_tdb_jd"])
    dv1_dir = np.array([c["dv1_syn_x_ms"], c["dv1_syn_y_ms"], c["dv1_syn_z_ms"]])
    pr = FlybyProblem.ephemeris(departure_row(dep, c), groups[key], t_dep, pe["bodies"], pe["gr"],
                                dv1_dir_syn=dv1_dir)
    st = search.Setup.from_problem(pr, DV_CEILING_MS, TOF_CEILING_DAYS,
                                   reselect_iters=pe.get("encounter_reselect_iters", 4))
    ctx = nbody.make_context(bodies=pe["bodies"], gr=pe["gr"])
    cnt = Counter()
    tilt = a.tilt_rad if a.tilt_rad is not None else (pe.get("polish_tilt_rad") or p.get("polish_tilt_rad") or 0.2)
    seed = candidate_seed(a.seed + 1, c)
    pool = ephemeris_search(st, c, p, pe, a.budget, seed, tilt, a.polish_basins, a.polish_iter, cnt)
    recs = []
    for sol, src in pool:
        rec = eph_record(st, sol, src, t_dep)
        if rec["tof_days"] <= TOF_CEILING_DAYS + TOF_TOL_DAYS and rec["dv_total_ms"] <= DV_CEILING_MS + DV_TOL_MS:
            recs.append(rec)

    def verify(rec):
        s = rec["_sol"]
        P, _ = hermite(st.ast_t, st.ast_X, st.ast_V, s.t_enc)
        _, miss_km = reprop_miss_nbody(ctx, st.t0, st.s0, s.dv1, s.t2, s.dv2, s.tof, P)
        return miss_km

    front, rejected = verified_front(recs, verify, float(p["miss_max_km"]))
    stats = {"corrector_calls": cnt.calls, "polish_runs": cnt.polish, "n_converged": len(pool),
             "n_rejected_reprop": rejected, "n_outside_window": 0,
             "wall_s": time.perf_counter() - t_wall, "cpu_s": time.process_time() - t_cpu, **cnt.stats()}
    extra = {"cr3bp_departure_tdb_jd": t_dep, "cr3bp_tof_days": float(c["tof_days"]),
             "cr3bp_dv_total_ms": float(c["dv_total_ms"]), "cr3bp_source": c["cr3bp_source"]}
    from neoflyby.constants import STATE_COLS

    extra.update({f"dep_{k}": float(v) for k, v in zip(STATE_COLS, st.s0)})   # km, km/s: the low-thrust start
    rows = finish_rows(c, front, stats, extra)
    for r in rows:
        r["departure_tdb_jd"] = t_dep
    return rows


EPH_EXTRA = ("cr3bp_departure_tdb_jd", "cr3bp_tof_days", "cr3bp_dv_total_ms", "cr3bp_source")


def cmd_ephemeris(a) -> int:
    src = read_designs(a.source)
    todo = ephemeris_problems(src, a.results, a.tof_limits)
    print(f"{len(todo)} ephemeris-model problems (CR3BP designs of {todo[KEY].drop_duplicates().shape[0]} "
          f"candidates) from {a.source}", flush=True)
    cfg = run_settings(a.results)
    dep, groups = problem_inputs(a.results, todo["designation"])
    todo = todo.sort_values(KEY + ["departure_tdb_jd"]).reset_index(drop=True)
    return run_chunks("ephemeris", todo, a, lambda c: ephemeris_candidate(c, dep, groups, cfg, a),
                      extra_cols=EPH_EXTRA, meta_extra={"settings": cfg, "designs": str(a.source)})


# ------------------------------------------------------------------------------------------ freeze
def gather(d: Path, model: str) -> tuple[pd.DataFrame | None, list[dict], list[str]]:
    """(concatenated chunk rows or None, chunk metadata, problems found) of ``model`` in ``d``."""
    files = sorted(d.glob(f"{model}_chunk_*_of_*.parquet"))
    if not files:
        return None, [], []
    metas = [read_meta(f) for f in files]
    ns = {m.get("of") for m in metas}
    probs = []
    if len(ns) != 1:
        probs.append(f"{model}: chunks of different splits {sorted(ns)} in {d}")
    else:
        n = ns.pop()
        have = {m.get("chunk") for m in metas}
        lost = sorted(set(range(n)) - have)
        if lost:
            probs.append(f"{model}: chunks {lost[:10]}{' ...' if len(lost) > 10 else ''} of {n} not written yet")
    frames = [read_table(f) for f in files]
    frames = [f for f in frames if len(f)]
    df = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()
    if len(df):
        df = df.sort_values(KEY + (["departure_tdb_jd"] if model == "ephemeris" else []) + ["tof_days"]) \
            .reset_index(drop=True)
    return df, metas, probs


def cmd_freeze(a) -> int:
    d, out = Path(a.dir), Path(a.out)
    manifest = {"what": "frozen best-known design reference (issue 32 point 1; study 01 section 4.1)",
                "frozen_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
                "dv_ceiling_ms": DV_CEILING_MS, "tof_ceiling_days": TOF_CEILING_DAYS,
                "freeze_command": sys.argv, "files": {}, "build": {}}
    problems = []
    sample = out / "sample.parquet"
    if sample.exists():
        sm = read_meta(sample)
        manifest["sample_command"] = sm.get("command")
        manifest["sample_code"] = sm.get("code")
        keys = read_table(sample)[KEY]
    else:
        keys = None
        problems.append(f"{sample}: no sample beside the reference")
    for model in ("cr3bp", "cr3bp_grid", "ephemeris", "low_thrust_cr3bp", "low_thrust_ephemeris"):
        df, metas, probs = gather(d, model)
        if df is None:
            continue
        problems += probs
        adopted = sorted(d.glob(f"{model}_findings_*.parquet"))     # cmd_findings: run designs that beat it
        if adopted:
            df = pd.concat([df] + [read_table(f) for f in adopted], ignore_index=True)
        if model == "cr3bp" and keys is not None and len(df):
            lost = len(keys.merge(df[KEY].drop_duplicates(), on=KEY, how="left", indicator=True)
                       .query("_merge == 'left_only'"))
            if lost:
                problems.append(f"cr3bp: {lost} sampled candidates have no rows")
        path = out / f"{model}.parquet"
        per = df.drop_duplicates(KEY + (["cr3bp_departure_tdb_jd"] if "cr3bp_departure_tdb_jd" in df else [])) \
            if len(df) else df
        build = {"commands": sorted({" ".join(map(str, m.get("command", []))) for m in metas}),
                 "commits": sorted({(m.get("code") or {}).get("commit", "") for m in metas}),
                 "modified_package_files": sorted({f for m in metas for f in (m.get("code") or {})
                                                   .get("modified_package_files", [])}),
                 "chunks": len(metas), "problems": int(len(per)),
                 "found": int(per["found"].sum()) if len(per) else 0, "rows": int(len(df)),
                 "cpu_s": float(sum(m.get("chunk_cpu_s", 0.0) for m in metas)),
                 "wall_s": float(sum(m.get("chunk_wall_s", 0.0) for m in metas)),
                 "cpu_s_per_problem_median": float(per["cpu_s"].median()) if len(per) else None,
                 "corrector_calls": int(per["corrector_calls"].sum()) if len(per) else 0,
                 "findings": [{"file": f.name, "rows": int(pq.read_metadata(f).num_rows),
                               "reason": read_meta(f).get("reason")} for f in adopted]}
        manifest["build"][model] = build
        write_atomic(df, path, {"what": manifest["what"], "model": model, "build": build})
        print(f"{path}: {len(df)} rows, {build['problems']} problems ({build['found']} found), "
              f"{build['cpu_s']:.0f} s CPU, {build['wall_s']:.0f} s wall")
    for f in sorted(out.glob("*.parquet")):
        manifest["files"][f.name] = {"sha256": file_sha256(f), "rows": int(pq.read_metadata(f).num_rows)}
    manifest["total_cpu_s"] = float(sum(b["cpu_s"] for b in manifest["build"].values()))
    manifest["total_wall_s"] = float(sum(b["wall_s"] for b in manifest["build"].values()))
    manifest["problems"] = problems
    (out / "MANIFEST.json.tmp").write_text(json.dumps(manifest, indent=1, sort_keys=True, default=str) + "\n")
    os.replace(out / "MANIFEST.json.tmp", out / "MANIFEST.json")
    for pr_ in problems:
        print("WARNING:", pr_)
    print(f"wrote {out / 'MANIFEST.json'}")
    return 0


# -------------------------------------------------------------------------------------------- findings
FINDING_MODELS = {"cr3bp": "impulsive_cr3bp", "ephemeris": "impulsive_ephemeris",
                  "low_thrust_cr3bp": "low_thrust_cr3bp", "low_thrust_ephemeris": "low_thrust_ephemeris"}
LT_FINDING_BASE = {"low_thrust_cr3bp": "cr3bp", "low_thrust_ephemeris": "ephemeris"}


def dominated(dv_ms: float, tof_days: float, front: pd.DataFrame, tol_ms: float) -> bool:
    """Whether a design (m/s, days) is matched by a front design at most ``tol_ms`` dearer and no longer."""
    return bool(((front["dv_total_ms"] <= dv_ms + tol_ms) & (front["tof_days"] <= tof_days + TOF_TOL_DAYS)).any())


def finding_rows(run: pd.DataFrame, ref: pd.DataFrame, model: str, tol_ms: float) -> tuple[pd.DataFrame, int]:
    """The run's feasible rows (within the ceiling) that no reference design of the same problem matches
    (:func:`dominated` with ``tol_ms``; for the low-thrust models by dV alone, whatever the TOF): the same
    candidate key, and in the ephemeris model the same
    departure epoch as one of the reference's problems (``cr3bp_departure_tdb_jd`` within 1e-6 d), whose
    CR3BP columns the row then takes. Returns (rows, count of cheaper rows of the candidate at a departure
    epoch the reference did not solve - another problem, not adopted)."""
    # a stage that searches to a ceiling marks its designs above the budget ceiling_feasible (feasible is the
    # budget's filter): every design up to the reference's ceiling is a candidate finding
    ok = run["ceiling_feasible"] if "ceiling_feasible" in run.columns else run["feasible"]
    f = run[ok.fillna(False).astype(bool) & (run["dv_total_ms"] <= DV_CEILING_MS + DV_TOL_MS)
            & (run["tof_days"] <= TOF_CEILING_DAYS + TOF_TOL_DAYS)]
    found = ref[ref["found"].astype(bool)]
    out, other = [], 0
    for _, r in f.iterrows():
        same = found
        for k in KEY:
            same = same[same[k] == r[k]]
        if model == "ephemeris":
            probs = ref[(ref[KEY] == r[KEY]).all(axis=1)]
            probs = probs[(probs["cr3bp_departure_tdb_jd"] - r["departure_tdb_jd"]).abs() <= 1e-6]
            if probs.empty:
                if not same.empty and not dominated(r["dv_total_ms"], r["tof_days"], same, tol_ms):
                    other += 1
                continue
            same = same[(same["cr3bp_departure_tdb_jd"] - r["departure_tdb_jd"]).abs() <= 1e-6]
            r = r.copy()
            for c in EPH_EXTRA:
                r[c] = probs.iloc[0][c]
        elif model == "low_thrust_ephemeris":
            # a fixed-epoch problem: the reference's rows depart at its impulsive design's epoch; a run row
            # from another epoch (the run's own impulsive design) is another problem, counted, not adopted
            if not (ref[KEY] == r[KEY]).all(axis=1).any():
                continue
            at = same[(same["departure_tdb_jd"] - r["departure_tdb_jd"]).abs() <= 1e-6]
            if at.empty:
                if not same.empty and not dominated(r["dv_total_ms"], np.inf, same, tol_ms):
                    other += 1
                continue
            same = at
        elif not (ref[KEY] == r[KEY]).all(axis=1).any():
            continue                                     # not a sampled candidate
        # low thrust: the TOF is the guess's, not a searched axis (one design per problem), so only the dV counts
        tof = np.inf if model in LT_FINDING_BASE else r["tof_days"]
        if same.empty or not dominated(r["dv_total_ms"], tof, same, tol_ms):
            out.append(r)
    return pd.DataFrame(out), other


def reflown_miss_km(row, model: str, dep: pd.DataFrame, groups: dict, cfg: dict) -> float:
    """The re-propagated miss (km) of a stored run row: its impulses flown from its departure state by the
    propagation wrappers (``FlybyProblem.final_state``: the CR3BP or the n-body model of the run's
    ephemeris_model settings), against the asteroid's track at the encounter. The same propagators as the
    stage (a consistency check of the stored design, not an independent one)."""
    from neoflyby.flyby_problem import FlybyProblem
    from neoflyby.interpolation import hermite

    key = (row["designation"], row["ca_tdb_jd"])
    if key not in groups:
        raise InputError(f"no ephemeris block for {key[0]} at TDB JD {key[1]} in the run's ephemerides")
    pe = cfg["model"]
    pr = FlybyProblem.from_row(row, model, departure_row(dep, row), groups[key], float(cfg["mu"]),
                               float(cfg["length_unit_km"]), pe.get("bodies", ()), pe.get("gr", False))
    P, _ = hermite(pr.ast_t, pr.ast_X, pr.ast_V, pr.reference()["t_enc"])     # track time (CR3BP: TDB JD)
    return float(np.linalg.norm(pr.final_state()[:3] - P)) * float(pr.L)


def reflown_low_thrust(row, base: str, imp: pd.DataFrame, dep: pd.DataFrame, groups: dict, mu: float, L: float,
                       p: dict, pe: dict, prefix: str = "opt") -> dict:
    """A stored low-thrust run row re-flown: its thrust profile (the ``opt_seg_*`` list columns: the row's
    design, the guess's profile where the row kept its guess; ``prefix`` "sub": the suboptimal guess's
    ``sub_seg_*``) integrated from the departure state of the run's
    impulsive row of the same candidate (``low_thrust_stage.build_problem``: the CR3BP or the n-body model
    of ``pe``) to its TOF, against the asteroid's track at its encounter epoch (``_evaluate``), and judged by
    the stage's bounds (``_bound_fault``: miss, dry mass, peak thrust). Returns miss_km, dv_ms (from the
    final mass), m_final_kg, v_flyby_kms and fault ("" when within the bounds). The stage's propagator and
    checks: a consistency check of the stored design, not an independent one."""
    from neoflyby import timescales as ts
    from neoflyby.flyby_problem import DesignModel
    from neoflyby.refine.low_thrust_stage import _bound_fault, _evaluate, build_problem, segments_from_row

    key = (row["designation"], row["ca_tdb_jd"])
    if key not in groups:
        raise InputError(f"no ephemeris block for {key[0]} at TDB JD {key[1]} in the run's ephemerides")
    same = imp
    for k in KEY:
        same = same[same[k] == row[k]]
    if same.empty:
        raise InputError(f"no impulsive row of {row['designation']} {row['lpoint']} dep {int(row['departure_index'])} "
                         f"in the run's impulsive_{base} table: the low-thrust row cannot be re-flown")
    pr, ref = build_problem(same.iloc[0], DesignModel.of(base, mu, L, pe), dep, groups[key], p)
    seg = segments_from_row(row, prefix, pr, ref["time_unit_s"])
    tof = row["subopt_tof_days"] if prefix == "sub" else row["tof_days"]
    tf = pr.t0 + float(tof) * 86400.0 / ref["time_unit_s"]
    t_enc = float(row["encounter_tdb_jd"]) if pr.cr3bp else float(ts.jd_to_et(float(row["encounter_tdb_jd"])))
    miss, v, m_f, dv = _evaluate(pr, seg, tf, t_enc, ref, p)
    return {"miss_km": miss, "dv_ms": dv, "m_final_kg": m_f, "v_flyby_kms": v,
            "fault": _bound_fault(pr, seg, miss, m_f, p)}


def cmd_findings(a) -> int:
    """Adopt a run's designs that beat the frozen reference (issue 32 point 1: such rows are findings, and
    the reference gets updated with the reason): for each ``--models`` stage, the run's feasible rows that no
    reference design of the same problem matches within ``--tol-ms``, each re-flown from its stored
    impulses (:func:`reflown_miss_km`) and kept when its miss is below the run's ``miss_max_km``, written
    to ``OUT/{model}_findings_{run file sha256[:12]}.parquet`` with the reference's columns, ``source``
    "finding: ..." and the ``--reason`` in its metadata. ``freeze`` appends these files to the model's
    table. Rows at a departure epoch the reference did not solve are counted, not adopted. Low-thrust rows
    (``low_thrust_cr3bp``, ``low_thrust_ephemeris``) are re-flown from their stored thrust profile
    (:func:`reflown_low_thrust`) and kept when within the stage's bounds with the stored dV."""
    ref_dir, out = Path(a.reference), Path(a.out)
    cfg = run_settings(a.results)
    for model in a.models:
        rf = ref_dir / f"{model}.parquet"
        ref = read_table(rf, f"{model} reference")
        if model == "cr3bp" and (ref_dir / "cr3bp_grid.parquet").exists():
            ref = pd.concat([ref, read_table(ref_dir / "cr3bp_grid.parquet")], ignore_index=True)
        f = artifact_file(a.results, FINDING_MODELS[model])
        run = read_table(f, f"the run's {model} rows")
        rows, other = finding_rows(run, ref, model, a.tol_ms)
        print(f"{model}: {len(rows)} run rows beat the reference by more than {a.tol_ms} m/s; {other} more at a "
              f"departure epoch the reference did not solve (not adopted)")
        if rows.empty:
            continue
        dep, groups = problem_inputs(a.results, rows["designation"])
        keep, tag = [], file_sha256(f)[:12]
        base = LT_FINDING_BASE.get(model)
        if base:
            p, pe, _ = low_thrust_settings(a.results, base)
            imp = read_table(artifact_file(a.results, f"impulsive_{base}"), f"the run's impulsive {base} rows")
        for _, r in rows.iterrows():
            if base:
                fl = reflown_low_thrust(r, base, imp, dep, groups, float(cfg["mu"]), float(cfg["length_unit_km"]),
                                        p, pe)
                # the stored dV is the re-flown one (the stage validates the same way): a moved dV is a fault
                miss, ok = fl["miss_km"], not fl["fault"] and abs(fl["dv_ms"] - r["dv_total_ms"]) <= 1e-3
                why = fl["fault"] or (f"re-flown dV {fl['dv_ms']:.3f} m/s" if not ok else "")
            else:
                miss = reflown_miss_km(r, model, dep, groups, cfg)
                ok, why = miss < float(cfg["settings"]["miss_max_km"]), ""
            print(f"  {r['designation']} {r['lpoint']} dep {int(r['departure_index'])}: {r['dv_total_ms']:.3f} m/s, "
                  f"{r['tof_days']:.2f} d, re-flown miss {miss:.3g} km {'adopted' if ok else 'REJECTED ' + why}")
            if ok:
                rec = {k: r[k] for k in KEY + ROW_COLS + [c for c in VEC_COLS if c in r.index]}
                rec.update(found=True, miss_km=miss, source=f"finding: {FINDING_MODELS[model]} {tag}")
                if model == "ephemeris":
                    rec.update({c: r[c] for c in EPH_EXTRA})
                    rec.update({c: r[c] for c in r.index if c.startswith("dep_")})
                if base:
                    rec.update(m_final_kg=fl["m_final_kg"], v_flyby_kms=fl["v_flyby_kms"],
                               bangbang_share=r.get("bangbang_share", np.nan),
                               impulsive_dv_total_ms=r.get("dv_impulsive_ms", np.nan),
                               impulsive_tof_days=r.get("tof_impulsive_days", np.nan))
                keep.append(rec)
        if keep:
            df = rows_frame(keep, EPH_EXTRA if model == "ephemeris" else LT_EXTRA if base else ())
            path = out / f"{model}_findings_{tag}.parquet"
            write_atomic(df, path, {"what": "run designs that beat the reference", "model": model,
                                    "reason": a.reason, "run_file": str(f), "run_file_sha256": file_sha256(f),
                                    "command": sys.argv, "code": code_identity()})
            print(f"wrote {path}: {len(df)} rows")
    return 0


def low_thrust_settings(results, model: str) -> tuple[dict, dict, str]:
    """(low_thrust settings, ephemeris_model settings, where from) of the run: the provenance of its
    refine/low_thrust_{model}.parquet when it exists, else config/config.yaml validated (derived keys:
    mass_kg, isp_s, thrust_max_un from ``spacecraft``)."""
    f = artifact_file(results, f"low_thrust_{model}")
    cfg = (read_artifact_meta(f).get("config") or {}) if f.exists() else {}
    if "settings" in cfg and "ephemeris_model" in cfg:
        return cfg["settings"], cfg["ephemeris_model"], str(f)
    import yaml

    from neoflyby.config import validate_config

    cfg_file = run_dir(results) / "config" / "config.yaml"
    if not cfg_file.exists():
        cfg_file = REPO / "config" / "config.yaml"
    full = validate_config(yaml.safe_load(cfg_file.read_text()))
    return full["low_thrust"], full["ephemeris_model"], str(cfg_file)


def impulsive_starts(src: pd.DataFrame, model: str) -> pd.DataFrame:
    """The impulsive designs the low-thrust reference starts from: per candidate the reference's cheapest
    design within the ceiling (100 m/s, 150 days; ephemeris model: from the departure epoch of the CR3BP
    reference's cheapest design, the first of its problems), with the columns the stage's
    ``low_thrust_stage.build_problem`` reads."""
    if "found" not in src.columns:
        raise InputError(f"the low-thrust reference starts from a {model} design reference (found column), "
                         f"not from a sample")
    if model == "ephemeris" and "dep_x_km" not in src.columns:
        raise InputError("the ephemeris design reference has no dep_* departure states (rebuild it with this "
                         "script's ephemeris subcommand)")
    if model == "ephemeris":     # the problem of the CR3BP reference's cheapest design of each candidate
        first = src.sort_values(KEY + ["cr3bp_dv_total_ms"]).drop_duplicates(KEY)[KEY + ["cr3bp_departure_tdb_jd"]]
        src = src.merge(first, on=KEY + ["cr3bp_departure_tdb_jd"], how="inner")
    return best_under(src, DV_CEILING_MS, TOF_CEILING_DAYS).assign(feasible=True).reset_index(drop=True)


def mesh_refined(pr, seg, tf, t_enc, ref, p, levels, tol_ms, cnt):
    """Collocation (``collocation.optimise``) at ``collocation_intervals`` x each of ``levels``, each level
    started from the previous level's validated solution, until the validated dV (``_evaluate``: forward
    propagation of the interpolated controls, m/s) moves by less than ``tol_ms`` between two levels.
    Returns (best validated dict or None, [dV per level, NaN where a level failed], converged)."""
    from neoflyby.refine import collocation as col
    from neoflyby.refine.low_thrust_stage import _bound_fault, _evaluate

    P, _ = pr.target(t_enc)
    dvs, last, best, guess = [], None, None, seg
    for k in levels:
        n = int(round(p["collocation_intervals"] * k))
        cnt.polish += 1
        res = col.optimise(pr, guess, tf, P, n_intervals=n, max_iter=p["ipopt_max_iter"], tol=p["ipopt_tol"],
                           arc_share=p["arc_mesh_share"])
        if not res.ok:
            dvs.append(np.nan)
            continue
        trim = col.validate_and_trim(pr, res.segments, tf, P, tol=pr.tol)
        if not trim.ok:
            dvs.append(np.nan)
            continue
        miss, v, m_f, dv = _evaluate(pr, trim.segments, tf, t_enc, ref, p)
        dvs.append(dv)
        seg_ = trim.segments
        cur = {"dv": dv, "miss_km": miss, "v_flyby_kms": v, "m_final_kg": m_f, "intervals": n,
               "ok": not _bound_fault(pr, seg_, miss, m_f, p), "bangbang_share": res.bangbang_share}
        if best is None or (cur["ok"], -dv) > (best["ok"], -best["dv"]):
            best = cur
        guess = seg_
        if last is not None and abs(dv - last) < tol_ms:
            return best, dvs, True
        last = dv
    return best, dvs, False


def encounter_search(pr, sol, ref, p, a, cnt) -> float:
    """The encounter offset (days from the suboptimal guess's encounter, departure epoch held) that
    minimises the validated low-thrust dV at the first mesh level: a pattern search with steps from
    ``a.enc_step_days`` halved down to ``a.enc_min_step_days``, at most ``a.enc_max_evals`` collocations
    (study 01 section 5 holds the encounter of the guess; the reference lets it move inside the TOF limit
    and the asteroid track)."""
    track_day = 1.0 if pr.cr3bp else 86400.0
    memo = {}

    def dv_at(off):
        if off not in memo:
            tf, t_enc = pr.t0 + sol.tof + off * pr.day, sol.t_enc + off * track_day
            ok = pr.t0 < tf <= pr.t0 + pr.tof_max * (1 + 1e-12) and pr.ast_t[0] <= t_enc <= pr.ast_t[-1]
            best = mesh_refined(pr, sol.segments, tf, t_enc, ref, p, a.levels[:1], a.mesh_tol_ms, cnt)[0] \
                if ok else None
            memo[off] = best["dv"] if best is not None and best["ok"] else np.inf
        return memo[off]

    x, h = 0.0, float(a.enc_step_days)
    fx = dv_at(x)
    while h >= a.enc_min_step_days and h > 0 and len(memo) < a.enc_max_evals:
        for d in (h, -h):
            if dv_at(x + d) < fx - 1e-3:
                x, fx = x + d, dv_at(x + d)
                break
        else:
            h /= 2.0
    return x if np.isfinite(fx) else 0.0


def low_thrust_candidate(r, model: str, dep, groups, mu, L, p, pe, a) -> list[dict]:
    """The low-thrust reference rows of one impulsive reference design ``r`` (study 01 section 5): the
    stage's suboptimal guess (``low_thrust.suboptimal``, ``--budget`` x its generations), then the
    collocation refined over ``--levels`` until the optimum moves < ``--mesh-tol-ms`` (m/s), at the guess's
    encounter and at the encounter epoch of :func:`encounter_search` (departure epoch held); the verified
    designs on the (dV, TOF) Pareto front, or one ``found=False`` row."""
    from neoflyby import timescales as ts
    from neoflyby.refine import low_thrust as lt
    from neoflyby.flyby_problem import DesignModel
    from neoflyby.refine.low_thrust_stage import build_problem
    from neoflyby.seeds import row_seed

    t_wall, t_cpu = time.perf_counter(), time.process_time()
    key = (r["designation"], r["ca_tdb_jd"])
    if key not in groups:
        raise InputError(f"no ephemeris block for {key[0]} at TDB JD {key[1]} in the run's ephemerides")
    # full effort: the corrector of the guess runs all its iterations (no stall limit), whatever the run's setting
    pr, ref = build_problem(r, DesignModel.of(model, mu, L, pe), dep, groups[key], {**p, "corrector_stall_iters": 0})
    cnt = Counter()
    cnt.phase("suboptimal")
    seeds = lt.seeds_from_impulsive(pr, ref["dv1_ms"], ref["dv2_ms"], ref["t_dv2_days"])
    sol, info = lt.suboptimal(pr, lt.Start(ref["dirs"], ref["tof0"], ref["t_enc0"]), seeds, p["ga_pop"],
                              max(1, int(a.ga_gen) * a.budget), row_seed(a.seed, r), allow_linear=p["linear_direction"])
    # (--budget x --ga-gen in both models, 8 as in the chunks built at 4da429a and e44d93d/affc260, which read the
    # config's ga_gen then: the stage's generation counts are judged against this, so the reference does not
    # follow them - a config change must not change the rows of a part half built)
    cnt.calls += info["evaluations_fixed"] + info["evaluations_linear"]
    day_s = ref["time_unit_s"] / 86400.0
    track_day = 1.0 if pr.cr3bp else 86400.0
    recs = []
    if sol is not None:
        cnt.phase("encounter_search")
        offs = [0.0]
        if a.enc_step_days > 0:
            x = encounter_search(pr, sol, ref, p, a, cnt)
            offs += [x] if x != 0.0 else []
        cnt.phase("collocation")
        for off in offs:
            tf = pr.t0 + sol.tof + off * pr.day
            t_enc = sol.t_enc + off * track_day
            best, dvs, conv = mesh_refined(pr, sol.segments, tf, t_enc, ref, p, a.levels, a.mesh_tol_ms, cnt)
            if best is None or not best["ok"]:
                continue
            enc_jd = t_enc if pr.cr3bp else float(ts.et_to_jd(t_enc))
            tof_days = (tf - pr.t0) * day_s
            recs.append({"dv_total_ms": best["dv"], "tof_days": tof_days, "encounter_tdb_jd": enc_jd,
                         "departure_tdb_jd": enc_jd - tof_days if pr.cr3bp else float(r["departure_tdb_jd"]),
                         "miss_km": best["miss_km"], "m_final_kg": best["m_final_kg"],
                         "v_flyby_kms": best["v_flyby_kms"], "intervals": best["intervals"],
                         "mesh_dv_ms": [float(x) for x in dvs], "mesh_converged": conv, "enc_offset_days": off,
                         "bangbang_share": best["bangbang_share"],
                         "source": "collocation" + (f", encounter {off:+.4g} d" if off else "")})
    m = pareto_mask([x["dv_total_ms"] for x in recs], [x["tof_days"] for x in recs])
    front = sorted([x for x, k in zip(recs, m) if k], key=lambda x: x["tof_days"])
    stats = {"corrector_calls": cnt.calls, "polish_runs": cnt.polish, "n_converged": len(recs),
             "n_rejected_reprop": 0, "n_outside_window": 0, "wall_s": time.perf_counter() - t_wall,
             "cpu_s": time.process_time() - t_cpu, **cnt.stats(),
             "subopt_feasible": sol is not None, "subopt_m_final_kg": float(sol.m_final_kg) if sol else np.nan}
    extra = {"impulsive_dv_total_ms": float(r["dv_total_ms"]), "impulsive_tof_days": float(r["tof_days"])}
    return finish_rows(r, front, stats, extra)


LT_EXTRA = ("impulsive_dv_total_ms", "impulsive_tof_days")
DV_BANDS_MS = (0, 10, 20, 40, 60, 80, 100)     # impulsive-dV bands of a stratified low-thrust sample (m/s)


def stratified(todo: pd.DataFrame, per_band: int, seed: int) -> pd.DataFrame:
    """``per_band`` problems of each impulsive-dV band of :data:`DV_BANDS_MS` (right-closed, m/s), drawn
    without replacement by ``numpy.random.default_rng(seed)`` band after band in ascending order, each band's
    draw in its rows' order; all of a band with fewer (issue 33: the refinement table on a stratified sample
    when the whole low-thrust part is not built)."""
    edges = list(DV_BANDS_MS[:-1]) + [DV_BANDS_MS[-1] + DV_TOL_MS]     # best_under's ceiling tolerance
    band = pd.cut(todo["dv_total_ms"], edges)
    rng = np.random.default_rng(seed)
    pick = []
    for _, g in todo.groupby(band, observed=True, sort=True):
        idx = rng.choice(len(g), size=min(per_band, len(g)), replace=False)
        pick.append(g.iloc[np.sort(idx)])
    return pd.concat(pick).reset_index(drop=True) if pick else todo.iloc[:0]


def cmd_low_thrust(a) -> int:
    src = read_designs(a.source) if a.model == "cr3bp" or Path(a.source).is_file() else None
    if src is None:
        files = sorted(Path(a.source).glob("ephemeris_chunk_*.parquet"))
        if not files:
            raise InputError(f"{a.source}: no ephemeris_chunk_*.parquet files")
        src = pd.concat([read_table(f) for f in files], ignore_index=True)
    todo = impulsive_starts(src, a.model)
    if a.per_band:
        todo = stratified(todo, a.per_band, a.sample_seed)
    cfg = run_settings(a.results)
    p, pe, where = low_thrust_settings(a.results, a.model)
    print(f"{len(todo)} low-thrust {a.model} problems from {a.source}; settings from {where}", flush=True)
    dep, groups = problem_inputs(a.results, todo["designation"])
    mu, L = float(cfg["mu"]), float(cfg["length_unit_km"])
    return run_chunks(f"low_thrust_{a.model}", todo, a,
                      lambda r: low_thrust_candidate(r, a.model, dep, groups, mu, L, p, pe, a),
                      extra_cols=LT_EXTRA, meta_extra={"low_thrust": p, "designs": str(a.source)})


# ------------------------------------------------------------------------------------------ inputs
INPUT_ARTIFACTS = ("departures", "ephemerides", "impulsive_cr3bp", "impulsive_ephemeris", "low_thrust_cr3bp",
                   "low_thrust_ephemeris")


def cmd_inputs(a) -> int:
    """Write the run's inputs of the reference build, restricted to the sample, as a run directory."""
    from neoflyby.io import write_parquet

    src, out = run_dir(a.results), Path(a.out)
    sample = read_table(a.sample, "design reference sample")
    keys, names = sample[KEY].drop_duplicates(), set(sample["designation"])
    manifest = {"what": "inputs of the design reference build (issue 32 point 1)", "command": sys.argv,
                "source_run": str(src), "sample": {"file": str(a.sample), "sha256": file_sha256(a.sample)},
                "code": code_identity(), "files": {}}
    for name in INPUT_ARTIFACTS:
        f = artifact_file(src, name)
        if not f.exists():
            if name.startswith("low_thrust") or name == "impulsive_ephemeris":
                print(f"  {name}: not in the run, skipped (its settings then come from the config)")
                continue
            raise InputError(f"{f}: missing ({name})")
        df, meta = read_table(f, name), read_artifact_meta(f)
        if name == "ephemerides":
            df = df[df["designation"].isin(names)]
        elif name != "departures":
            df = df.merge(keys, on=KEY, how="inner")
        dst = out / artifacts.path(name)
        dst.parent.mkdir(parents=True, exist_ok=True)
        write_parquet(df.reset_index(drop=True), dst, meta)
        manifest["files"][name] = {"file": str(artifacts.path(name)), "rows": len(df), "source_sha256":
                                   file_sha256(f), "sha256": file_sha256(dst)}
        print(f"  {name}: {len(df)} rows -> {dst}")
    cfg = src / "config" / "config.yaml"
    (out / "config").mkdir(parents=True, exist_ok=True)
    (out / "config" / "config.yaml").write_bytes(cfg.read_bytes())
    manifest["files"]["config"] = {"file": "config/config.yaml", "sha256": file_sha256(cfg)}
    (out / "MANIFEST.json").write_text(json.dumps(manifest, indent=1, sort_keys=True, default=str) + "\n")
    print(f"wrote {out}")
    return 0


# --------------------------------------------------------------------------------------------- CLI
def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    s = sub.add_parser("sample", help="seeded stratified sample of a finished run's candidates")
    s.add_argument("results", help="a finished run's results/ folder (or its run directory)")
    s.add_argument("--out", default=str(HERE / "reference" / "sample.parquet"))
    s.add_argument("--seed", type=int, default=20261217)
    s.add_argument("--n-infeasible", type=int, default=150)
    s.add_argument("--min-total", type=int, default=200)
    s.set_defaults(func=cmd_sample)

    def design_args(q, default_basins):
        q.add_argument("--results", required=True, help="the run whose departures, ephemerides and settings are used")
        q.add_argument("--out", required=True, help="directory of the chunk files")
        q.add_argument("--chunk", type=int, default=None, help="chunk index (default: every chunk in turn)")
        q.add_argument("--of", type=int, default=50, help="number of chunks")
        q.add_argument("--budget", type=int, default=10, help="GA evaluations as a multiple of the stage's")
        q.add_argument("--seed", type=int, default=20261217, help="base of the per-candidate GA seeds")
        q.add_argument("--tilt-rad", type=float, default=None, help="tilt of the multi-start directions (rad)")
        q.add_argument("--polish-basins", type=int, default=default_basins, help="basins polished per family")
        q.add_argument("--polish-iter", type=int, default=100, help="SLSQP iterations per polish")

    c = sub.add_parser("cr3bp", help="high-effort CR3BP search of the sampled candidates")
    c.add_argument("sample")
    design_args(c, 8)
    c.add_argument("--tof-caps", type=float, nargs="*", default=list(TOF_LIMITS_DAYS[:-1]),
                   help="TOF limits (days) of the extra multi-starts and polishes (front below the ceiling)")
    c.set_defaults(func=cmd_cr3bp)
    g = sub.add_parser("cr3bp-grid", help="grid-start supplement of the CR3BP reference (cr3bp_grid_chunk_* files)")
    g.add_argument("sample")
    design_args(g, 8)
    g.add_argument("--tof-caps", type=float, nargs="*", default=list(TOF_LIMITS_DAYS[:-1]),
                   help="TOF limits (days) of the extra grid starts and polishes")
    g.add_argument("--grid-directions", type=int, default=400, help="impulse directions of the grid")
    g.add_argument("--grid-magnitudes", type=float, nargs="+",
                   default=[2, 5, 10, 15, 20, 30, 40, 55, 70, 85, 100], help="impulse magnitudes (m/s)")
    g.add_argument("--grid-best", type=int, default=24, help="closest grid trajectories that start the corrector")
    g.set_defaults(func=cmd_cr3bp_grid)
    e = sub.add_parser("ephemeris", help="high-effort ephemeris-model search from the CR3BP reference designs")
    e.add_argument("source", help="CR3BP reference (chunk directory or cr3bp.parquet), or the sample")
    design_args(e, 4)
    e.add_argument("--tof-limits", type=float, nargs="*", default=[120.0, TOF_CEILING_DAYS],
                   help="TOF limits (days) whose best CR3BP reference design gets an ephemeris-model problem")
    e.set_defaults(func=cmd_ephemeris)
    fi = sub.add_parser("findings", help="adopt a run's designs that beat the frozen reference (re-flown first)")
    fi.add_argument("results", help="a finished run's results/ folder (or its run directory)")
    fi.add_argument("--reference", default=str(HERE / "reference"), help="the frozen reference directory")
    fi.add_argument("--out", default=str(HERE / "reference" / "build"), help="where the findings file goes")
    fi.add_argument("--models", nargs="+", default=["cr3bp", "ephemeris"], choices=sorted(FINDING_MODELS))
    fi.add_argument("--tol-ms", type=float, default=0.01, help="a run row cheaper by more than this is a finding")
    fi.add_argument("--reason", required=True, help="why the reference is updated (kept in the file)")
    fi.set_defaults(func=cmd_findings)
    f = sub.add_parser("freeze", help="concatenate the chunks and write MANIFEST.json")
    f.add_argument("dir")
    f.add_argument("--out", default=str(HERE / "reference"))
    f.set_defaults(func=cmd_freeze)
    i = sub.add_parser("inputs", help="the run's inputs of the build, restricted to the sample (a small run dir)")
    i.add_argument("results", help="a finished run's results/ folder (or its run directory)")
    i.add_argument("--sample", default=str(HERE / "reference" / "sample.parquet"))
    i.add_argument("--out", default=str(HERE / "reference" / "inputs"))
    i.set_defaults(func=cmd_inputs)
    lt = sub.add_parser("low-thrust", help="low-thrust reference: collocation refined until the optimum settles")
    lt.add_argument("model", choices=["cr3bp", "ephemeris"])
    lt.add_argument("source", help="the model's design reference (chunk directory or frozen parquet)")
    design_args(lt, 0)
    lt.add_argument("--levels", type=float, nargs="*", default=[1.0, 2.0, 4.0],
                    help="collocation intervals as multiples of low_thrust.collocation_intervals")
    lt.add_argument("--mesh-tol-ms", type=float, default=0.05, help="stop when the dV moves less (m/s)")
    lt.add_argument("--enc-step-days", type=float, default=0.0,
                    help="first step of the encounter-epoch search (days, e.g. 0.5; 0: the guess's encounter only)")
    lt.add_argument("--enc-min-step-days", type=float, default=0.0625, help="last step of that search (days)")
    lt.add_argument("--enc-max-evals", type=int, default=16, help="collocations of that search at most")
    lt.add_argument("--per-band", type=int, default=0,
                    help="only this many problems per impulsive-dV band (0-10-20-40-60-80-100 m/s; 0: all)")
    lt.add_argument("--sample-seed", type=int, default=20261224, help="seed of that stratified draw")
    lt.add_argument("--ga-gen", type=int, default=8,
                    help="NSGA-II generations of the guess, times --budget (the frozen parts: 8, the config's ga_gen "
                         "when they were built; the stage's own counts, 16 since 2026-12-25, are judged against them)")
    lt.set_defaults(func=cmd_low_thrust, budget=1)
    return ap


def main(argv=None) -> int:
    a = parser().parse_args(argv)
    try:
        return a.func(a)
    except InputError as e:
        print(f"design_reference.py {a.cmd}: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
