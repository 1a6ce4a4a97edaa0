# Ingest stage: catalogue -> close approaches -> targets -> ephemerides, covariances.
# Catalogue-wide work is sharded into ingest.n_batches batches (wildcard "batch").



rule catalog:
    input:
        catalog_input,
    output:
        "results/ingest/catalog.parquet",
    params:
        source=config["ingest"]["source"],
        catalog_path=config["data"]["catalog_path"],
        max_bad_fraction=config["catalog"]["max_bad_fraction"],
        select=config["catalog"]["select"],
        cache_dir=config["ingest"]["cache_dir"],
        timeout_s=config["ingest"]["timeout_s"],
    conda:
        "../envs/neoflyby.yaml"
    log:
        "logs/ingest/catalog.log",
    script:
        "../../scripts/ingest_catalog.py"


rule close_approaches_batch:
    input:
        catalog="results/ingest/catalog.parquet",
    output:
        temp("results/ingest/shards/close_approaches_{batch}.parquet"),
    params:
        source=config["ingest"]["source"],
        batch=lambda wc: int(wc.batch),
        n_batches=config["ingest"]["n_batches"],
        start_utc=config["window"]["start_utc"],
        end_utc=config["window"]["end_utc"],
        dist_max_au=config["close_approaches"]["dist_max_au"],
        albedo_default=config["targets"]["albedo_default"],
        propagator=propagator_params(),
        cache_dir=config["ingest"]["cache_dir"],
        timeout_s=config["ingest"]["timeout_s"],
    threads: 1
    conda:
        "../envs/neoflyby.yaml"
    log:
        "logs/ingest/close_approaches_{batch}.log",
    script:
        "../../scripts/ingest_close_approaches.py"


rule close_approaches:
    input:
        expand("results/ingest/shards/close_approaches_{batch}.parquet", batch=BATCHES),
    output:
        "results/ingest/close_approaches.parquet",
    params:
        artifact="close_approaches",
        sort_by=["ca_tdb_jd", "designation"],
    conda:
        "../envs/neoflyby.yaml"
    log:
        "logs/ingest/close_approaches.log",
    script:
        "../../scripts/gather_shards.py"


rule targets:
    input:
        close_approaches="results/ingest/close_approaches.parquet",
    output:
        "results/ingest/targets.parquet",
    params:
        h_max=config["targets"]["h_max"],
        albedo_default=config["targets"]["albedo_default"],
    conda:
        "../envs/neoflyby.yaml"
    log:
        "logs/ingest/targets.log",
    script:
        "../../scripts/ingest_targets.py"


rule ephemerides_batch:
    input:
        targets="results/ingest/targets.parquet",
        catalog="results/ingest/catalog.parquet",
    output:
        temp("results/ingest/shards/ephemerides_{batch}.parquet"),
    params:
        source=config["ingest"]["source"],
        batch=lambda wc: int(wc.batch),
        n_batches=config["ingest"]["n_batches"],
        half_window_days=config["ephemerides"]["half_window_days"],
        step_hours=config["ephemerides"]["step_hours"],
        propagator=propagator_params(),
        cache_dir=config["ingest"]["cache_dir"],
        timeout_s=config["ingest"]["timeout_s"],
    threads: 1
    conda:
        "../envs/neoflyby.yaml"
    log:
        "logs/ingest/ephemerides_{batch}.log",
    script:
        "../../scripts/ingest_ephemerides.py"


rule ephemerides:
    input:
        expand("results/ingest/shards/ephemerides_{batch}.parquet", batch=BATCHES),
    output:
        "results/ingest/ephemerides.parquet",
    params:
        artifact="ephemerides",
        sort_by=["designation", "ca_tdb_jd", "tdb_jd"],
    conda:
        "../envs/neoflyby.yaml"
    log:
        "logs/ingest/ephemerides.log",
    script:
        "../../scripts/gather_shards.py"


rule covariances_batch:
    input:
        targets="results/ingest/targets.parquet",
        catalog="results/ingest/catalog.parquet",
    output:
        temp("results/ingest/shards/covariances_{batch}.parquet"),
    params:
        source=config["ingest"]["source"],
        batch=lambda wc: int(wc.batch),
        n_batches=config["ingest"]["n_batches"],
        settings=config["covariances"],
        propagator=propagator_params(),
        cache_dir=config["ingest"]["cache_dir"],
        timeout_s=config["ingest"]["timeout_s"],
    threads: 1
    conda:
        "../envs/neoflyby.yaml"
    log:
        "logs/ingest/covariances_{batch}.log",
    script:
        "../../scripts/ingest_covariances.py"


rule covariances:
    input:
        expand("results/ingest/shards/covariances_{batch}.parquet", batch=BATCHES),
    output:
        "results/ingest/covariances.parquet",
    params:
        artifact="covariances",
        sort_by=["designation", "ca_tdb_jd"],
    conda:
        "../envs/neoflyby.yaml"
    log:
        "logs/ingest/covariances.log",
    script:
        "../../scripts/gather_shards.py"
