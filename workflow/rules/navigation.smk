# Navigation stage (02): ground campaign, Monte Carlo of the guidance strategies, sensitivity scenarios.

NAV_BATCHES = list(range(config["navigation"]["n_batches"]))


rule ground_campaign:
    input:
        impulsive="results/impulsive/ephemeris.parquet",
        catalog="results/ingest/catalog.parquet",
        covariances="results/ingest/covariances.parquet",
        ephemerides="results/ingest/ephemerides.parquet",
    output:
        "results/navigation/ground_campaign.parquet",
    params:
        settings=config["navigation"],
    conda:
        "../envs/neoflyby.yaml"
    log:
        "logs/navigation/ground_campaign.log",
    script:
        "../../scripts/nav_ground_campaign.py"


rule montecarlo_batch:
    input:
        impulsive="results/impulsive/ephemeris.parquet",
        ground="results/navigation/ground_campaign.parquet",
        catalog="results/ingest/catalog.parquet",
        ephemerides="results/ingest/ephemerides.parquet",
    output:
        temp("results/navigation/shards/montecarlo_{batch}.parquet"),
    params:
        batch=lambda wc: int(wc.batch),
        n_batches=config["navigation"]["n_batches"],
        settings=config["navigation"],
        mode="baseline",
    threads: 1
    conda:
        "../envs/neoflyby.yaml"
    log:
        "logs/navigation/montecarlo_{batch}.log",
    script:
        "../../scripts/nav_montecarlo.py"


rule montecarlo:
    input:
        expand("results/navigation/shards/montecarlo_{batch}.parquet", batch=NAV_BATCHES),
    output:
        "results/navigation/montecarlo.parquet",
    params:
        artifact="montecarlo",
        sort_by=["designation", "ca_tdb_jd", "lpoint", "case", "strategy"],
    conda:
        "../envs/neoflyby.yaml"
    log:
        "logs/navigation/montecarlo.log",
    script:
        "../../scripts/gather_shards.py"


rule nav_scenarios_batch:
    input:
        impulsive="results/impulsive/ephemeris.parquet",
        ground="results/navigation/ground_campaign.parquet",
        catalog="results/ingest/catalog.parquet",
        ephemerides="results/ingest/ephemerides.parquet",
    output:
        temp("results/navigation/shards/scenarios_{batch}.parquet"),
    params:
        batch=lambda wc: int(wc.batch),
        n_batches=config["navigation"]["n_batches"],
        settings=config["navigation"],
        mode="scenarios",
    threads: 1
    conda:
        "../envs/neoflyby.yaml"
    log:
        "logs/navigation/scenarios_{batch}.log",
    script:
        "../../scripts/nav_montecarlo.py"


rule nav_scenarios:
    input:
        expand("results/navigation/shards/scenarios_{batch}.parquet", batch=NAV_BATCHES),
    output:
        "results/navigation/scenarios.parquet",
    params:
        artifact="nav_scenarios",
        sort_by=["scenario", "designation", "ca_tdb_jd", "lpoint"],
    conda:
        "../envs/neoflyby.yaml"
    log:
        "logs/navigation/scenarios.log",
    script:
        "../../scripts/gather_shards.py"
