# Impulsive flyby design in the CR3BP and in the ephemeris model, sharded by candidate batches.


rule impulsive_reach:
    input:
        candidates=A("candidates"),
        departures=A("departures"),
        ephemerides=A("ephemerides"),
    output:
        A("impulsive_reach"),
    params:
        settings=config["impulsive"],
        mu=config["cr3bp"]["mu"],
        length_unit_km=config["cr3bp"]["length_unit_km"],
    # on the critical path: every CR3BP batch waits for it
    threads: config["resources"]["parallel_threads"]
    conda:
        "../envs/neoflyby.yaml"
    priority: RULE_PRIORITY["impulsive_reach"]
    log:
        "logs/impulsive/reach.log",
    benchmark:
        "benchmarks/impulsive/reach.tsv",
    script:
        "../../scripts/impulsive_reach.py"


rule impulsive_cr3bp_batch:
    input:
        candidates=A("candidates"),
        departures=A("departures"),
        ephemerides=A("ephemerides"),
        reach=A("impulsive_reach"),
    output:
        shard("impulsive_cr3bp"),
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
    priority: RULE_PRIORITY["impulsive_cr3bp_batch"]
    log:
        "logs/impulsive/cr3bp_{batch}.log",
    benchmark:
        "benchmarks/impulsive/cr3bp_{batch}.tsv",
    script:
        "../../scripts/impulsive_cr3bp.py"


rule impulsive_ephemeris_batch:
    input:
        cr3bp=A("impulsive_cr3bp"),
        departures=A("departures"),
        ephemerides=A("ephemerides"),
    output:
        shard("impulsive_ephemeris"),
    params:
        batch=lambda wc: int(wc.batch),
        n_batches=config["impulsive"]["n_batches"],
        settings=config["impulsive"],
        model=config["ephemeris_model"],
    threads: 1
    conda:
        "../envs/neoflyby.yaml"
    priority: RULE_PRIORITY["impulsive_ephemeris_batch"]
    log:
        "logs/impulsive/ephemeris_{batch}.log",
    benchmark:
        "benchmarks/impulsive/ephemeris_{batch}.tsv",
    script:
        "../../scripts/impulsive_ephemeris.py"

