# Ingest stage: catalogue -> close approaches -> targets -> ephemerides, covariances.
# Catalogue-wide work is sharded into ingest.n_batches batches (wildcard "batch").


rule catalog:
    input:
        catalog_input,
    output:
        A("catalog"),
    params:
        source=config["ingest"]["source"],
        catalog_path=config["data"]["catalog_path"],
        max_bad_fraction=config["catalog"]["max_bad_fraction"],
        select=config["catalog"]["select"],
        stride=config["catalog"]["stride"],
        sbdb_objects=config["catalog"]["sbdb_objects"],
        sbdb_answer_files=config["catalog"]["sbdb_answer_files"],
        cache_dir=config["ingest"]["cache_dir"],
        timeout_s=config["ingest"]["timeout_s"],
        retries=config["ingest"]["retries"],
    conda:
        "../envs/neoflyby.yaml"
    priority: RULE_PRIORITY["catalog"]
    log:
        "logs/ingest/catalog.log",
    benchmark:
        "benchmarks/ingest/catalog.tsv",
    script:
        "../../scripts/ingest_catalog.py"


rule close_approaches_batch:
    input:
        catalog=A("catalog"),
    output:
        ca=shard("close_approaches"),
        # live mode: the CNEOS rows paired with the pipeline's own approaches of the same orbits
        **({"crosscheck": shard("cad_crosscheck")} if LIVE else {}),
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
        retries=config["ingest"]["retries"],
    threads: 1
    conda:
        "../envs/neoflyby.yaml"
    priority: RULE_PRIORITY["close_approaches_batch"]
    log:
        "logs/ingest/close_approaches_{batch}.log",
    benchmark:
        "benchmarks/ingest/close_approaches_{batch}.tsv",
    script:
        "../../scripts/ingest_close_approaches.py"


rule targets:
    input:
        close_approaches=A("close_approaches"),
        answers=config["catalog"]["sbdb_answer_files"],    # named targets: their published sizes
    output:
        A("targets"),
    params:
        h_max=config["targets"]["h_max"],
        named=NAMED,
        sbdb_answer_files=config["catalog"]["sbdb_answer_files"],
        albedo_default=config["targets"]["albedo_default"],
        source=config["ingest"]["source"],
        cache_dir=config["ingest"]["cache_dir"],
        timeout_s=config["ingest"]["timeout_s"],
        retries=config["ingest"]["retries"],
    conda:
        "../envs/neoflyby.yaml"
    priority: RULE_PRIORITY["targets"]
    log:
        "logs/ingest/targets.log",
    benchmark:
        "benchmarks/ingest/targets.tsv",
    script:
        "../../scripts/ingest_targets.py"


rule ephemerides_batch:
    input:
        targets=A("targets"),
        catalog=A("catalog"),
    output:
        shard("ephemerides"),
    params:
        source=config["ingest"]["source"],
        batch=lambda wc: int(wc.batch),
        n_batches=config["ingest"]["n_batches"],
        half_window_days=config["ephemerides"]["half_window_days"],
        step_hours=config["ephemerides"]["step_hours"],
        propagator=propagator_params(),
        cache_dir=config["ingest"]["cache_dir"],
        timeout_s=config["ingest"]["timeout_s"],
        retries=config["ingest"]["retries"],
    threads: 1
    conda:
        "../envs/neoflyby.yaml"
    priority: RULE_PRIORITY["ephemerides_batch"]
    log:
        "logs/ingest/ephemerides_{batch}.log",
    benchmark:
        "benchmarks/ingest/ephemerides_{batch}.tsv",
    script:
        "../../scripts/ingest_ephemerides.py"


rule covariances_batch:
    input:
        targets=A("targets"),
        catalog=A("catalog"),
        # recorded SBDB answers of named targets, when the covariance is SBDB's
        answers=lambda wc: list(config["catalog"]["sbdb_answer_files"]) if config["covariances"]["source"] == "sbdb" else [],
    output:
        shard("covariances"),
    params:
        source=config["ingest"]["source"],
        batch=lambda wc: int(wc.batch),
        n_batches=config["ingest"]["n_batches"],
        settings=config["covariances"],
        sbdb_answer_files=config["catalog"]["sbdb_answer_files"],
        propagator=propagator_params(),
        cache_dir=config["ingest"]["cache_dir"],
        timeout_s=config["ingest"]["timeout_s"],
        retries=config["ingest"]["retries"],
    threads: 1
    conda:
        "../envs/neoflyby.yaml"
    priority: RULE_PRIORITY["covariances_batch"]
    log:
        "logs/ingest/covariances_{batch}.log",
    benchmark:
        "benchmarks/ingest/covariances_{batch}.tsv",
    script:
        "../../scripts/ingest_covariances.py"

