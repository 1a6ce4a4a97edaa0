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


rule catalogue:
    input:
        cr3bp="results/impulsive/cr3bp.parquet",
        ephemeris="results/impulsive/ephemeris.parquet",
        targets="results/ingest/targets.parquet",
        halo="results/cr3bp/halo.parquet",
    output:
        per_asteroid="results/catalogue/per_asteroid.parquet",
        per_asteroid_csv="results/catalogue/per_asteroid.csv",
        per_year="results/catalogue/per_year.csv",
        cumulative="results/catalogue/cumulative.csv",
        likelihood="results/catalogue/likelihood.csv",
        agreement="results/catalogue/agreement.json",
        phasing="results/catalogue/phasing.csv",
        per_year_png=report("results/catalogue/reachable_per_year.png", caption="../report/reachable_per_year.rst",
                            category="Flyby catalogue"),
        cum_dv_png=report("results/catalogue/cumulative_vs_dv_ms.png", caption="../report/cumulative.rst",
                          category="Flyby catalogue"),
        cum_tof_png=report("results/catalogue/cumulative_vs_tof_days.png", caption="../report/cumulative.rst",
                           category="Flyby catalogue"),
        dv_diff_png=report("results/catalogue/dv_difference.png", caption="../report/dv_difference.rst",
                           category="Flyby catalogue"),
        polar=directory("results/catalogue/polar"),
    params:
        start_utc=config["window"]["start_utc"],
        end_utc=config["window"]["end_utc"],
        n_points=config["departures"]["n_points"],
        family=config["halo"]["family"],
        mu=config["cr3bp"]["mu"],
        length_unit_km=config["cr3bp"]["length_unit_km"],
        dv_max_ms=config["impulsive"]["dv_max_ms"],
        tof_max_days=config["impulsive"]["tof_max_days"],
    conda:
        "../envs/neoflyby.yaml"
    log:
        "logs/impulsive/catalogue.log",
    script:
        "../../scripts/impulsive_catalogue.py"
