# Shared helpers for the rule files.

BATCHES = list(range(config["ingest"]["n_batches"]))
LIVE = config["ingest"]["source"] == "live"


def propagator_params():
    p = config["propagator"]
    return {"bodies": list(p["bodies"]), "gr": p["gr"], "rtol": p["rtol"]}


def catalog_input(wildcards):
    return [] if LIVE else [config["data"]["catalog_path"]]
