"""The artifact registry: one entry per file the pipeline writes, read by every place that needs its facts.

An :class:`Artifact` says where a table lives (``path``, relative to the run
directory, with ``{model}`` for the two refinement models), which columns
identify a row (``keys``, unique in every run) and in which order rows are
stored (``sort_by``, the gather step's order), the units of its columns (the
provenance ``units`` of every write: a unit named for ``x`` / ``x_km`` stands
for its axis siblings ``y``, ``z``, ``vx`` ...), the columns every run has
(``required``: checked when the table is written), its stage and a one-line
description. Sharded artifacts also name their shard pattern and batch
wildcard; their ``<name>_batch`` + gather rule pairs are generated from here
(``workflow/rules/common.smk``).

Readers: the Snakemake rules (paths through :func:`path`), ``scripts/
gather_shards.py`` (sort order), :mod:`neoflyby.io` (units, required columns,
key uniqueness at write), :mod:`neoflyby.diff` (row keys) and the contract
tests. Nothing else writes these facts down.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

MODELS = ("cr3bp", "ephemeris")
PLAN_KEYS = ("designation", "ca_tdb_jd", "lpoint", "departure_index")   # one flyby candidate
PLAN_SORT = ("lpoint", "ca_tdb_jd", "designation", "departure_index")
STATE_UNITS_SYN = "CR3BP synodic, non-dimensional"


@dataclass(frozen=True)
class Artifact:
    name: str                       # provenance "artifact" field; may hold {model}
    path: str                       # relative to the run directory; may hold {model}
    stage: str                      # the pipeline stage (rule file) that writes it
    description: str
    keys: tuple = ()                # row identity, unique; () = rows compared in stored order
    sort_by: tuple = ()             # stored order (gather step); () = the stage's own order
    units: dict = field(default_factory=dict)
    required: tuple = ()            # columns every run has (besides the keys)
    shards: str | None = None       # shard file pattern ({batch} or {slot}) of a sharded artifact
    batch_wildcard: str = "batch"
    n_shards: tuple = ()            # config keys whose product is the number of shards
    rule: str = ""                  # name of the rule that writes it (sharded: the gather rule); default name

    @property
    def is_table(self) -> bool:
        return self.path.endswith(".parquet")

    @property
    def rule_name(self) -> str:
        return self.rule or self.name

    @property
    def log(self) -> str:
        """Log file of the writing (gather) rule: logs/<stage>/<file stem>.log."""
        stem = self.path.rsplit("/", 1)[-1].split(".", 1)[0]
        return f"logs/{self.stage}/{stem}.log"

    @property
    def benchmark(self) -> str:
        """Benchmark record (Snakemake ``benchmark:``) of the writing rule: benchmarks/<stage>/<file stem>.tsv."""
        return "benchmarks/" + self.log[len("logs/"):-len(".log")] + ".tsv"

    def shard_count(self, config: dict) -> int:
        n = 1
        for key in self.n_shards:
            v = config
            for part in key.split("."):
                v = v[part]
            n *= int(v)
        return n

    def columns_required(self) -> tuple:
        return tuple(dict.fromkeys(self.keys + self.required))

    def format(self, **wc) -> str:
        return self.path.format(**wc)


_COV = tuple(f"cov_{i}{j}" for i in range(6) for j in range(6))
_STATE = ("x", "y", "z", "vx", "vy", "vz")
_KM = {"tdb_jd": "TDB Julian date", "x_km": "km (heliocentric ECLIPJ2000)", "vx_kms": "km/s"}
_CA = {"ca_dist_au": "au", "ca_dist_km": "km", "ca_tdb_jd": "TDB Julian date", "diameter_m": "m", "v_rel_kms": "km/s",
       "vx_kms": "km/s", "x_km": "km (heliocentric ECLIPJ2000)"}
_CA_COLS = ("ca_utc", "ca_dist_au", "v_rel_kms", "H", "diameter_m")
_PRUNE = {"ast_x": STATE_UNITS_SYN, "closest_tdb_jd": "TDB Julian date", "departure_tdb_jd": "TDB Julian date",
          "min_dist_au": "au", "moid_earth_au": "au, against the geocentre's osculating orbit (NAIF 399)",
          "tau_days": "day since departure"}
_LIDAR = {"energy_uj": "uJ", "isr_sigma_mm": "mm", "range_err_sigma_m": "m", "range_km": "km"}
_NAV = {"bplane_sma_3sigma_km": "km", "miss_p997_km": "km", "tcm1_dv_median_ms": "m/s"}
_MASS = {"est_mass_kg": "kg", "flyby_km": "km", "model_dev_mm": "mm", "signal_mm": "mm", "true_mass_kg": "kg",
         "v_rel_kms": "km/s"}
_SENS = {"flyby_km": "km", "most_likely_km": "km", "true_mass_kg": "kg"}
_APPROACH = {"days_before": "day", "distance_km": "km", "high_axis_min_km": "km", "signal_hz_px": "photons/s/pixel"}
_IO = {"argp_deg": "deg (longitude of perihelion, i = 0)", "moid_au": "au", "ra_au": "au", "rp_au": "au"}
_IMP_UNITS = {"departure_tdb_jd": "TDB Julian date", "dv1_in_x_ms": "m/s, ECLIPJ2000 axes",
              "dv1_syn_x_ms": "m/s, synodic axes", "dv_total_ms": "m/s", "miss_km": "km", "tof_days": "day",
              "v_flyby_kms": "km/s"}
_EPH_UNITS = {"dep_x_km": "km, heliocentric ECLIPJ2000", "dv1_in_x_ms": "m/s, ECLIPJ2000 axes",
              "dv_total_ms": "m/s", "miss_km": "km", "tof_days": "day", "v_flyby_kms": "km/s"}
_ELEM = ("epoch_tdb_jd", "a_au", "e", "i_deg", "node_deg", "peri_deg", "M_deg", "H")

REGISTRY: tuple[Artifact, ...] = (
    # ingest (01 section 2; DESIGN data spine)
    Artifact("catalog", "results/ingest/catalog.parquet", "ingest",
             "MPC NEA catalogue, one row per object (osculating elements at the file's epoch, TDB)",
             keys=("designation",),
             units={"a_au": "au", "arc_days": "day", "epoch_tdb_jd": "TDB Julian date", "i_deg": "deg",
                    "rms_arcsec": "arcsec"},
             required=("packed", "number", "G", "U", "n_obs", "n_opp", "arc_days", "rms_arcsec") + _ELEM),
    Artifact("close_approaches", "results/ingest/close_approaches.parquet", "ingest",
             "Earth close approaches in the window below close_approaches.dist_max_au",
             keys=("designation", "ca_tdb_jd"), sort_by=("ca_tdb_jd", "designation"), units=_CA, required=_CA_COLS,
             shards="results/ingest/shards/close_approaches_{batch}.parquet", n_shards=("ingest.n_batches",)),
    Artifact("cad_crosscheck", "results/ingest/cad_crosscheck.parquet", "ingest",
             "live mode: every CNEOS close approach of the catalogue paired with the pipeline's own (propagated) one",
             keys=("match_key", "cad_tdb_jd"), sort_by=("cad_tdb_jd", "match_key"),
             units={"cad_tdb_jd": "TDB Julian date", "own_tdb_jd": "TDB Julian date", "cad_dist_km": "km",
                    "own_dist_km": "km", "dt_min": "min", "ddist_km": "km (own - CNEOS)"},
             required=("cad_dist_km", "found"),
             shards="results/ingest/shards/cad_crosscheck_{batch}.parquet", n_shards=("ingest.n_batches",)),
    Artifact("targets", "results/ingest/targets.parquet", "ingest",
             "close approaches of objects with H <= targets.h_max, with diameters",
             keys=("designation", "ca_tdb_jd"), units={**_CA, "albedo": "geometric albedo"}, required=_CA_COLS),
    Artifact("ephemerides", "results/ingest/ephemerides.parquet", "ingest",
             "heliocentric ECLIPJ2000 states of every target around its encounter (TDB grid)",
             keys=("designation", "ca_tdb_jd", "tdb_jd"), sort_by=("designation", "ca_tdb_jd", "tdb_jd"), units=_KM,
             required=("x_km", "y_km", "z_km", "vx_kms", "vy_kms", "vz_kms"),
             shards="results/ingest/shards/ephemerides_{batch}.parquet", n_shards=("ingest.n_batches",)),
    Artifact("covariances", "results/ingest/covariances.parquet", "ingest",
             "a priori 6x6 heliocentric ECLIPJ2000 Cartesian covariance of every target",
             keys=("designation", "ca_tdb_jd"), sort_by=("designation", "ca_tdb_jd"),
             units={"cov_00": "km^2 (rows/cols x,y,z km; vx,vy,vz km/s; ECLIPJ2000)",
                    "epoch_tdb_jd": "TDB Julian date", "sigma3_pos_km": "km"},
             required=("epoch_tdb_jd",) + _COV + ("sigma3_pos_km", "source"),
             shards="results/ingest/shards/covariances_{batch}.parquet", n_shards=("ingest.n_batches",)),
    # cr3bp (01 section 3)
    Artifact("halo", "results/cr3bp/halo.parquet", "cr3bp", "halo orbits about Sun-EMB L1/L2 (CR3BP)",
             keys=("lpoint", "family"),
             units={"extent_x_km": "km", "jacobi": "non-dimensional", "period_days": "day", "x0": STATE_UNITS_SYN},
             required=("period_days", "extent_x_km", "extent_y_km", "extent_z_km", "jacobi", "stability_index",
                       "closure_err")),
    Artifact("halo_samples", "results/cr3bp/halo_samples.parquet", "cr3bp",
             "states along each halo orbit over one period",
             keys=("lpoint", "family", "t_days"),
             units={"t_days": "day", "x": "non-dimensional", "x_emb_au": "au"}, required=_STATE),
    Artifact("departures", "results/cr3bp/departures.parquet", "cr3bp",
             "departure points on the halo (equally spaced in time) with their unstable directions",
             keys=("lpoint", "departure_index"), units={"phase": "fraction of period", "x": STATE_UNITS_SYN},
             required=("phase",) + _STATE + tuple(f"unstable_dir_{c}" for c in _STATE)),
    Artifact("manifolds", "results/cr3bp/manifolds.parquet", "cr3bp",
             "approximated unstable manifolds: dv along the unstable direction, then natural motion",
             keys=("lpoint", "departure_index", "t_days"),
             units={"in_x": "CR3BP inertial (aligned at departure), non-dimensional", "t_days": "day since departure",
                    "x": STATE_UNITS_SYN, "x_emb_au": "au from the EMB", "x_km": "km (synodic axes)"},
             required=_STATE),
    Artifact("manifolds_png", "results/cr3bp/manifolds_xy.png", "cr3bp", "figure: halos and manifolds, x-y"),
    # prune (01 section 4.1, first step)
    Artifact("candidates", "results/prune/candidates.parquet", "prune",
             "(asteroid encounter, L-point, departure point) within prune.threshold_au of the manifold",
             keys=PLAN_KEYS, units=_PRUNE, required=("min_dist_au", "closest_tdb_jd", "moid_earth_au", "moid_flag")),
    Artifact("prune_all_pairs", "results/prune/all_pairs.parquet", "prune",
             "closest manifold distance of every (target, departure point)", keys=PLAN_KEYS, units=_PRUNE,
             required=("min_dist_au",)),
    # impulsive (01 section 4.1)
    Artifact("impulsive_reach", "results/impulsive/reach.parquet", "impulsive",
             "reach distance of every candidate: its asteroid track from the sampled reachable region of its "
             "departure point, and whether the screen skips its search", keys=PLAN_KEYS,
             units={"reach_km": "km", "reach_gap_km": "km", "reach_ratio": "dimensionless"},
             required=("reach_km", "reach_gap_km", "reach_ratio", "screened")),
    Artifact("impulsive_cr3bp_search", "results/impulsive/cr3bp_search.parquet", "impulsive",
             "CR3BP search to the ceiling (impulsive.search_dv_ceiling_ms, search_tof_ceiling_days): per candidate "
             "and TOF level the cheapest design; feasible = converged, re-propagated and departing in the window",
             keys=PLAN_KEYS + ("tof_level_days",), sort_by=PLAN_SORT + ("tof_level_days",),
             units={**_IMP_UNITS, "tof_level_days": "day"},
             required=("feasible", "reason", "dv_total_ms", "tof_days", "miss_km", "v_flyby_kms"),
             shards="results/impulsive/shards/cr3bp_search_{batch}.parquet",
             n_shards=("impulsive.n_batches",)),
    Artifact("impulsive_cr3bp", "results/impulsive/cr3bp.parquet", "impulsive",
             "impulsive flyby design per candidate, CR3BP: the search rows under impulsive.dv_max_ms and "
             "tof_max_days", keys=PLAN_KEYS, sort_by=PLAN_SORT, units={**_IMP_UNITS, "tof_level_days": "day"},
             required=("feasible", "reason", "ceiling_feasible", "dv_total_ms", "tof_days", "miss_km",
                       "v_flyby_kms")),
    Artifact("impulsive_ephemeris_search", "results/impulsive/ephemeris_search.parquet", "impulsive",
             "ephemeris-model search to the ceiling per CR3BP row feasible there (at the TOF limit's level)",
             keys=PLAN_KEYS, sort_by=PLAN_SORT, units=_EPH_UNITS,
             required=("feasible", "reason", "dv_total_ms", "tof_days", "miss_km", "v_flyby_kms"),
             shards="results/impulsive/shards/ephemeris_search_{batch}.parquet",
             n_shards=("impulsive.n_batches",)),
    Artifact("impulsive_ephemeris", "results/impulsive/ephemeris.parquet", "impulsive",
             "impulsive flyby design per CR3BP-feasible row, ephemeris model, under impulsive.dv_max_ms and "
             "tof_max_days", keys=PLAN_KEYS, sort_by=PLAN_SORT, units=_EPH_UNITS,
             required=("feasible", "reason", "ceiling_feasible", "dv_total_ms", "tof_days", "miss_km",
                       "v_flyby_kms")),
    # flyby catalogue (01 section 4.2)
    Artifact("flyby_catalogue", "results/flyby_catalogue/per_asteroid.parquet", "flyby_catalogue",
             "per (model, asteroid encounter, L-point): cheapest and fastest flyby over the departure points",
             keys=("model", "designation", "ca_tdb_jd", "lpoint"),
             units={"dv_min_ms": "m/s", "tof_min_days": "day", "v_flyby_min_kms": "km/s"},
             required=("dv_min_ms", "tof_min_days", "v_flyby_min_kms")),
    Artifact("flyby_catalogue_csv", "results/flyby_catalogue/per_asteroid.csv", "flyby_catalogue",
             "the flyby catalogue as CSV"),
    Artifact("per_year_csv", "results/flyby_catalogue/per_year.csv", "flyby_catalogue", "reachable asteroids per year"),
    Artifact("cumulative_csv", "results/flyby_catalogue/cumulative.csv", "flyby_catalogue",
             "cumulative reachable asteroids versus dV and TOF"),
    Artifact("likelihood_csv", "results/flyby_catalogue/likelihood.csv", "flyby_catalogue", "flyby likelihood"),
    Artifact("agreement_json", "results/flyby_catalogue/agreement.json", "flyby_catalogue",
             "CR3BP versus ephemeris-model agreement"),
    Artifact("phasing_csv", "results/flyby_catalogue/phasing.csv", "flyby_catalogue", "flyby phasing"),
    Artifact("per_year_png", "results/flyby_catalogue/reachable_per_year.png", "flyby_catalogue",
             "figure: reachable asteroids per year"),
    Artifact("cum_dv_png", "results/flyby_catalogue/cumulative_vs_dv_ms.png", "flyby_catalogue",
             "figure: cumulative reachable versus dV"),
    Artifact("cum_tof_png", "results/flyby_catalogue/cumulative_vs_tof_days.png", "flyby_catalogue",
             "figure: cumulative reachable versus TOF"),
    Artifact("dv_diff_png", "results/flyby_catalogue/dv_difference.png", "flyby_catalogue",
             "figure: ephemeris minus CR3BP dV"),
    Artifact("polar", "results/flyby_catalogue/polar", "flyby_catalogue", "folder: polar maps per L-point"),
    # refine (01 sections 4.2 and 5)
    Artifact("multi_impulse_{model}", "results/refine/multi_impulse_{model}.parquet", "refine",
             "duty-cycled intermediate (multi-impulse) design per impulsive row", keys=PLAN_KEYS,
             units={"dv_total_ms": "m/s", "imp_dv_x_ms": "m/s, propagation-frame axes",
                    "imp_t_days": "day after departure"}, required=("dv_total_ms",)),
    Artifact("quasi_impulsive_{model}", "results/refine/quasi_impulsive_{model}.parquet", "refine",
             "quasi-impulsive (finite arcs) design per impulsive row", keys=PLAN_KEYS,
             units={"arc_T_x_mN": "mN, propagation-frame axes", "arc_dur_min": "min",
                    "arc_t_days": "day after departure", "dv_total_ms": "m/s (rocket equation on the mass used)",
                    "m_final_kg": "kg"}, required=("dv_total_ms",)),
    Artifact("low_thrust_{model}", "results/refine/low_thrust_{model}.parquet", "refine",
             "optimal (the cheaper of collocation and validated guess) and suboptimal low-thrust designs per "
             "impulsive row", keys=PLAN_KEYS,
             sort_by=PLAN_SORT,
             units={"dv_total_ms": "m/s (rocket equation on the propellant used)", "m_final_kg": "kg",
                    "opt_seg_T0_x_uN": "uN, propagation-frame axes (synodic CR3BP / ECLIPJ2000)",
                    "opt_seg_t0_days": "day after departure", "solve_wall_s": "s (IPOPT, wall clock)",
                    "thrust_on_days": "day"},
             shards="results/refine/shards/low_thrust_{model}_{batch}.parquet",
             n_shards=("low_thrust.n_batches",), rule="low_thrust"),
    Artifact("refine_comparisons", "results/refine/comparisons.parquet", "refine",
             "thrusting models against impulsive: shares and dV/TOF difference statistics",
             keys=("model", "comparison"), units={"dv_diff_median_ms": "m/s", "tof_diff_median_days": "day"}),
    Artifact("comparisons_csv", "results/refine/comparisons.csv", "refine", "the comparisons as CSV"),
    Artifact("lt_facts", "results/refine/low_thrust_facts.json", "refine", "low-thrust summary facts"),
    Artifact("per_departure_csv", "results/refine/per_departure.csv", "refine", "per departure point summary"),
    Artifact("refine_figures", "results/refine/figures", "refine", "folder: thrusting-model figures"),
    # navigation (02)
    Artifact("ground_campaign", "results/navigation/ground_campaign.parquet", "navigation",
             "ground observation campaign per analysed (asteroid, L-point): visibility and post-campaign covariance",
             keys=("designation", "ca_tdb_jd", "lpoint"),
             units={"post_cov_00": "km^2, ECLIPJ2000 at post_epoch_tdb_jd",
                    "sigma3_before_km": "km (3-sigma, largest position semi-axis)"},
             required=("observable", "sigma3_before_km", "sigma3_after_km")),
    Artifact("navigation_baseline", "results/navigation/montecarlo.parquet", "navigation",
             "Monte Carlo of the guidance strategies per analysed case",
             keys=("designation", "ca_tdb_jd", "lpoint", "case", "strategy"),
             sort_by=("designation", "ca_tdb_jd", "lpoint", "case", "strategy"), units=_NAV,
             required=("bplane_sma_3sigma_km",), shards="results/navigation/shards/montecarlo_{batch}.parquet",
             n_shards=("navigation.n_batches",), rule="montecarlo"),
    Artifact("navigation_scenarios", "results/navigation/scenarios.parquet", "navigation",
             "Monte Carlo of the sensitivity scenarios (Vlim, budget, ranging)",
             keys=("scenario", "designation", "ca_tdb_jd", "lpoint"),
             sort_by=("scenario", "designation", "ca_tdb_jd", "lpoint"), units=_NAV,
             shards="results/navigation/shards/scenarios_{batch}.parquet",
             n_shards=("navigation.n_batches",), rule="nav_scenarios"),
    # tours (03 sections 2-4)
    Artifact("tours_catalog", "results/tours/catalog.parquet", "tours",
             "tour population: catalogue objects below tours.diameter_max_m",
             keys=("designation",), units={"a_au": "au", "diameter_m": "m", "epoch_tdb_jd": "TDB Julian date",
                                           "i_deg": "deg"}, required=("diameter_m",) + _ELEM),
    Artifact("initial_orbits", "results/tours/initial_orbits.parquet", "tours",
             "initial-orbit grid with MOID census counts", keys=("initial_orbit_id",), units=_IO,
             required=("rp_au", "ra_au", "argp_deg")),
    Artifact("moid_pairs", "results/tours/moid_pairs.parquet", "tours",
             "(initial orbit, asteroid) pairs below the MOID threshold", keys=("initial_orbit_id", "designation"),
             units=_IO, required=("moid_au",)),
    Artifact("sequences", "results/tours/sequences.parquet", "tours", "tour sequences found by the beam search",
             sort_by=("start_tdb_jd", "initial_orbit_id", "n_asteroids", "dv_total_kms"),
             units={"dv_total_kms": "km/s", "lambert_err_km_max": "km", "m0_deg": "deg",
                    "start_tdb_jd": "TDB Julian date", "vflyby_max_kms": "km/s"},
             required=("start_tdb_jd", "initial_orbit_id", "n_asteroids", "dv_total_kms", "members"),
             shards="results/tours/shards/sequences_{slot}.parquet", batch_wildcard="slot",
             n_shards=("tours.initial_orbits.n_top_pairs", "tours.sequences.argp_per_pair")),
    Artifact("acquisition", "results/tours/acquisition.parquet", "tours",
             "optical acquisition of the reference tour's asteroids before each flyby",
             keys=("designation", "days_before"), units=_APPROACH),
    Artifact("reachable", "results/tours/reachable.parquet", "tours", "approach reach per reference-tour asteroid",
             keys=("designation", "days_before"), units=_APPROACH),
    Artifact("tour_covariances", "results/tours/covariances.parquet", "tours",
             "a priori covariances of the reference tour's asteroids", keys=("designation", "ca_tdb_jd"),
             units={"cov_00": "km^2 (rows/cols x,y,z km; vx,vy,vz km/s; ECLIPJ2000)",
                    "epoch_tdb_jd": "TDB Julian date"}, required=_COV),
    Artifact("reference_tour", "results/tours/reference_tour.parquet", "tours",
             "the closed low-thrust reference tour, heliocentric ecliptic plane states (no row when none validated: facts "
             "validated false)", keys=("t_tdb_jd",),
             units={"mass_kg": "kg", "thrust_mn": "mN", "vx_kms": "km/s", "x_km": "km"},
             required=("x_km", "y_km", "vx_kms", "vy_kms", "mass_kg", "thrust_mn")),
    # mass (03 section 5)
    Artifact("lidar_isr", "results/mass/lidar.parquet", "mass", "ISR single-measurement noise of the SPAD LIDAR",
             keys=("energy_uj", "range_km"), units=_LIDAR, required=("isr_sigma_mm",)),
    Artifact("lidar_ranging", "results/mass/ranging.parquet", "mass", "direct-ranging error of the SPAD LIDAR",
             keys=("energy_uj", "range_km"), units=_LIDAR, required=("range_err_sigma_m",)),
    Artifact("lidar_max_range", "results/mass/lidar_max_range.parquet", "mass",
             "LIDAR reach per pulse energy and detection level", keys=("energy_uj", "p_detect_level"),
             units={**_LIDAR, "max_range_km": "km"}, required=("max_range_km",)),
    Artifact("mass_sensitivity_runs", "results/mass/sensitivity_runs.parquet", "mass",
             "flyby-distance Monte Carlo runs", keys=("designation", "true_mass_kg", "run"), units=_SENS,
             required=("flyby_km",)),
    Artifact("mass_sensitivity", "results/mass/sensitivity.parquet", "mass",
             "flyby-distance Monte Carlo summary (most likely distance)", keys=("designation", "true_mass_kg"),
             units=_SENS, required=("most_likely_km",)),
    Artifact("mass_estimates", "results/mass/estimates.parquet", "mass", "grid-search mass estimates per run",
             keys=("designation", "case", "model_side", "true_mass_kg", "run"), units=_MASS,
             required=("est_mass_kg",)),
    Artifact("mass_summary", "results/mass/summary.parquet", "mass", "mass estimate accuracy per case",
             keys=("designation", "case", "model_side", "true_mass_kg"), units=_MASS),
    # report
    Artifact("report", "results/report", "report", "folder: the self-contained HTML report"),
)

BY_NAME = {a.name: a for a in REGISTRY}
if len(BY_NAME) != len(REGISTRY):
    raise RuntimeError("artifact registry: duplicate names")


class UnknownArtifact(KeyError):
    pass


def get(name: str) -> Artifact:
    """The entry named ``name``; a concrete model name (``low_thrust_cr3bp``) finds its ``{model}`` template."""
    if name in BY_NAME:
        return BY_NAME[name]
    for m in MODELS:
        if name.endswith("_" + m) and name[: -len(m)] + "{model}" in BY_NAME:
            return BY_NAME[name[: -len(m)] + "{model}"]
    raise UnknownArtifact(f"no artifact named {name!r} in neoflyby.artifacts.REGISTRY")


def path(name: str, **wc) -> str:
    """The run-relative path of an artifact; ``{model}`` is kept for Snakemake unless ``model=`` is given.

    A concrete model name (``low_thrust_cr3bp``) gives that model's path; a ``{model}`` name with no template
    entry (``impulsive_{model}``: two entries, one per model) gives the pattern their paths share.
    """
    if "{model}" in name and name not in BY_NAME:
        per = {m: get(name.format(model=m)).path for m in MODELS}
        pats = {p.replace(m, "{model}") for m, p in per.items()}
        if len(pats) != 1 or any(p.count(m) != 1 for m, p in per.items()):
            raise UnknownArtifact(f"{name!r}: the per-model paths {sorted(per.values())} share no pattern")
        pat = pats.pop()
        return pat.format(**wc) if wc else pat
    a = get(name)
    if a.name != name:          # a concrete model of a template
        wc = {"model": name[len(a.name) - len("{model}"):], **wc}
    return a.path.format(**wc) if wc else a.path


def locate(results, name: str, **wc):
    """Path of the artifact ``name`` (``model=`` for a per-model one) of the run at ``results``: its run
    directory (holding ``results/``) or its ``results/`` folder itself (a folder that holds no ``results/``
    subfolder is taken as the latter). The one way the package (CLI, ``neoflyby target``, the flyby-catalogue
    view, the diagnostics) finds a run's files."""
    root = Path(results)
    rel = path(name, **wc)
    return root / rel if (root / "results").is_dir() else root / rel[len("results/"):]


def by_relpath(rel: str) -> Artifact | None:
    """The entry of a path relative to the run directory or to its ``results/`` folder (any model)."""
    rel = rel if rel.startswith("results/") else "results/" + rel
    for a in REGISTRY:
        if "{model}" in a.path:
            pat = re.escape(a.path).replace(re.escape("{model}"), "(" + "|".join(MODELS) + ")")
            if re.fullmatch(pat, rel):
                return a
        elif a.path == rel:
            return a
    return None


def sharded() -> list[Artifact]:
    return [a for a in REGISTRY if a.shards]


def units(name: str) -> dict:
    try:
        return dict(get(name).units)
    except UnknownArtifact:
        return {}


# the project's column-name convention (DESIGN.md): a suffix names the unit
_SUFFIX_UNITS = (("_tdb_jd", "TDB Julian date"), ("_tt_jd", "TT Julian date"), ("_utc", "UTC ISO 8601"),
                 ("_kms", "km/s"), ("_ms", "m/s"), ("_mms", "mm/s"), ("_km", "km"), ("_au", "au"), ("_m", "m"),
                 ("_days", "day"), ("_h", "hour"), ("_s", "s"), ("_deg", "deg"), ("_rad", "rad"), ("_kg", "kg"),
                 ("_mag", "mag"))
_NAMED_UNITS = {"H": "mag (absolute magnitude)", "G": "slope parameter (dimensionless)", "year": "UTC year",
                "vlim": "mag (limiting)", "visible_h": "hour"}


def units_by_suffix(columns) -> dict:
    """{column: unit} for the columns whose name carries a unit by the project's suffix convention (``_ms``
    m/s, ``_kms`` km/s, ``_km``, ``_au``, ``_days``, ``_tdb_jd`` ...) or is a known dimensioned name (``H``);
    columns without one (counts, flags, names) are left out. For rows that are not one registered artifact
    (the CLI's joined flyby rows), where :func:`units` has no entry."""
    out = {}
    for c in columns:
        c = str(c)
        if c in _NAMED_UNITS:
            out[c] = _NAMED_UNITS[c]
            continue
        for suf, unit in _SUFFIX_UNITS:
            if c.endswith(suf):
                out[c] = unit
                break
    return out
