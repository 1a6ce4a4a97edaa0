# Impulsive flyby design in the CR3BP and in the ephemeris model, sharded by candidate batches.

IMP_BATCHES = list(range(config["impulsive"]["n_batches"]))


rule impulsive_cr3bp_batch:
    input:
        candidates="results/prune/candidates.parquet",
        departures="results/cr3bp/departures.parquet",
        ephemerides="results/ingest/ephemerides.parquet",
    output:
        temp("results/impulsive/shards/cr3bp_{batch}.parquet"),
    params:
        batch=lambda wc: int(wc.batch),
        n_batches=config["impulsive"]["n_batches"],
        settings=config["impulsive"],
        mu=config["cr3bp"]["mu"],
        length_unit_km=config["cr3bp"]["length_unit_km"],
        start_utc=config["window"]["start_utc"],
        end_utc=config["window"]["end_utc"],
    threads: 1
    conda:
        "../envs/neoflyby.yaml"
    log:
        "logs/impulsive/cr3bp_{batch}.log",
    script:
        "../../scripts/impulsive_cr3bp.py"


rule impulsive_cr3bp:
    input:
        expand("results/impulsive/shards/cr3bp_{batch}.parquet", batch=IMP_BATCHES),
    output:
        "results/impulsive/cr3bp.parquet",
    params:
        artifact="impulsive_cr3bp",
        sort_by=["lpoint", "ca_tdb_jd", "designation", "departure_index"],
    conda:
        "../envs/neoflyby.yaml"
    log:
        "logs/impulsive/cr3bp.log",
    script:
        "../../scripts/gather_shards.py"


rule impulsive_ephemeris_batch:
    input:
        cr3bp="results/impulsive/cr3bp.parquet",
        departures="results/cr3bp/departures.parquet",
        ephemerides="results/ingest/ephemerides.parquet",
    output:
        temp("results/impulsive/shards/ephemeris_{batch}.parquet"),
    params:
        batch=lambda wc: int(wc.batch),
        n_batches=config["impulsive"]["n_batches"],
        settings=config["impulsive"],
        model=config["ephemeris_model"],
    threads: 1
    conda:
        "../envs/neoflyby.yaml"
    log:
        "logs/impulsive/ephemeris_{batch}.log",
    script:
        "../../scripts/impulsive_ephemeris.py"


rule impulsive_ephemeris:
    input:
        expand("results/impulsive/shards/ephemeris_{batch}.parquet", batch=IMP_BATCHES),
    output:
        "results/impulsive/ephemeris.parquet",
    params:
        artifact="impulsive_ephemeris",
        sort_by=["lpoint", "ca_tdb_jd", "designation", "departure_index"],
    conda:
        "../envs/neoflyby.yaml"
    log:
        "logs/impulsive/ephemeris.log",
    script:
        "../../scripts/gather_shards.py"
