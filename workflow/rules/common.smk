# Shared helpers of the rule files - artifact paths from the registry (neoflyby/artifacts.py), the shard
# counts. The gather rules of the sharded artifacts are generated from the registry in gather.smk.
from neoflyby import artifacts as _artifacts

LIVE = config["ingest"]["source"] == "live"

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
