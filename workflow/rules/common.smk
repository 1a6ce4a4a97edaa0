# Shared helpers of the rule files - artifact paths from the registry (neoflyby/artifacts.py), the shard
# counts. The gather rules of the sharded artifacts are generated from the registry in gather.smk.
from neoflyby import artifacts as _artifacts
from neoflyby.data import path as _data_path

REPRODUCTION_SPEC = _data_path("reproduction.yaml")   # package data: the studies' headline numbers

LIVE = config["ingest"]["source"] == "live"

# Scheduling priority of each step (Snakemake starts the ready job of highest priority first): its bottom
# level, i.e. the seconds from its start to the end of the run along the longest chain of jobs that wait for it,
# from the benchmark records of the full run at 607052e on 2 cores with the background steps on one thread
# (cad_crosscheck, in live runs only, feeds the report alone). Regenerate after a change of the stages' cost with
#   python tests/benchmarks/schedule_sim.py RUN_DIR --priorities --single lidar mass_sensitivity mass_estimates
# (a test checks that every job outranks the jobs that wait for it). The replay of that run: 73.9 min with the
# former per-stage priorities, 69.5 min with these.
RULE_PRIORITY = {
    "catalog": 1009, "close_approaches_batch": 1006, "halo": 958, "close_approaches": 937, "targets": 936,
    "ephemerides_batch": 935, "departures": 928, "ephemerides": 925, "manifolds": 925, "prune": 923,
    "impulsive_reach": 820, "impulsive_cr3bp_batch": 703, "tours_catalog": 647, "initial_orbits": 644,
    "impulsive_cr3bp_search": 518, "impulsive_cr3bp": 518, "impulsive_ephemeris_batch": 518, "sequences_batch": 423, "sequences": 387,
    "reference_tour": 386, "impulsive_ephemeris_search": 322, "impulsive_ephemeris": 322, "low_thrust_batch": 321, "covariances_batch": 290,
    "covariances": 277, "ground_campaign": 276, "montecarlo_batch": 270, "multi_impulse": 269,
    "nav_scenarios_batch": 256, "lidar": 229, "mass_sensitivity": 210, "mass_estimates": 57,
    "quasi_impulsive": 47, "low_thrust": 38, "refine_summary": 37, "flyby_catalogue": 27, "approach": 19,
    "montecarlo": 12, "nav_scenarios": 12, "report": 11,
    "cad_crosscheck": 11,
}

def A(name, **wildcards):
    """Run-relative path of the registered artifact `name` (neoflyby.artifacts.REGISTRY)."""
    return _artifacts.path(name, **wildcards)

def shard(name):
    """Temporary shard file of the sharded artifact `name` (wildcard {batch} or {slot})."""
    return temp(_artifacts.get(name).shards)

def shard_indices(name):
    """0 .. number of shards - 1 of the sharded artifact `name`, from the config keys the registry names."""
    return list(range(_artifacts.get(name).shard_count(config)))

def search_settings():
    """The impulsive keys of the searches: all but the budget and the TOF limit that select their rows."""
    return {k: v for k, v in config["impulsive"].items() if k not in ("dv_max_ms", "tof_max_days")}

def memo_dir():
    """The row memo's directory (neoflyby.rowmemo), or "" when the memo is off."""
    return config["memo"]["dir"] if config["memo"]["enabled"] else ""

def propagator_params():
    p = config["propagator"]
    return {"bodies": list(p["bodies"]), "gr": p["gr"], "rtol": p["rtol"]}

NAMED = bool(config["catalog"]["sbdb_objects"])   # named targets: the catalogue is their SBDB solutions

def catalog_input(wildcards):
    """The files the catalogue is read from: the recorded SBDB answers of named targets, else the MPC file
    (none in live mode: the service's)."""
    if NAMED:
        return list(config["catalog"]["sbdb_answer_files"])
    return [] if LIVE else [config["data"]["catalog_path"]]
