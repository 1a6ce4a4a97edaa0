# Prune stage: targets near the approximated unstable manifolds, with Earth MOIDs.


rule prune:
    input:
        targets="results/ingest/targets.parquet",
        ephemerides="results/ingest/ephemerides.parquet",
        manifolds="results/cr3bp/manifolds.parquet",
        catalog="results/ingest/catalog.parquet",
    output:
        candidates="results/prune/candidates.parquet",
        all_pairs="results/prune/all_pairs.parquet",
    params:
        threshold_au=config["prune"]["threshold_au"],
        moid_grid=config["prune"]["moid_grid"],
        length_unit_km=config["cr3bp"]["length_unit_km"],
        start_utc=config["window"]["start_utc"],
        end_utc=config["window"]["end_utc"],
    conda:
        "../envs/neoflyby.yaml"
    log:
        "logs/prune/prune.log",
    script:
        "../../scripts/prune_candidates.py"
