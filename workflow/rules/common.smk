# Shared helpers of the rule files - artifact paths from the registry (neoflyby/artifacts.py), the shard
# counts. The gather rules of the sharded artifacts are generated from the registry in gather.smk.
from neoflyby import artifacts as _artifacts

LIVE = config["ingest"]["source"] == "live"

# scheduling priority per stage: the design chain (ingest -> impulsive -> refine/navigation) is the run's
# critical path; tours and mass run in the cores it leaves free (Snakemake starts the highest ready first)
STAGE_PRIORITY = {"ingest": 60, "cr3bp": 55, "prune": 55, "impulsive": 50, "flyby_catalogue": 40, "refine": 30,
                  "navigation": 30, "tours": 10, "mass": 0, "report": 0}

def A(name, **wildcards):
    """Run-relative path of the registered artifact `name` (neoflyby.artifacts.REGISTRY)."""
    return _artifacts.path(name, **wildcards)

def shard(name):
    """Temporary shard file of the sharded artifact `name` (wildcard {batch} or {slot})."""
    return temp(_artifacts.get(name).shards)

def shard_indices(name):
    """0 .. number of shards - 1 of the sharded artifact `name`, from the config keys the registry names."""
    return list(range(_artifacts.get(name).shard_count(config)))

def propagator_params():
    p = config["propagator"]
    return {"bodies": list(p["bodies"]), "gr": p["gr"], "rtol": p["rtol"]}

def catalog_input(wildcards):
    return [] if LIVE else [config["data"]["catalog_path"]]
