# Mass stage (03 §5): SPAD LIDAR model -> flyby-distance sensitivity -> grid-search mass estimates.


rule lidar:
    output:
        isr="results/mass/lidar.parquet",
        ranging="results/mass/ranging.parquet",
        max_range="results/mass/lidar_max_range.parquet",
    params:
        lidar=config["mass"]["lidar"],
        ranging=config["mass"]["ranging"],
        isr=config["mass"]["isr"],
        seed=config["mass"]["seed"],
    threads: workflow.cores
    conda:
        "../envs/neoflyby.yaml"
    log:
        "logs/mass/lidar.log",
    script:
        "../../scripts/mass_lidar.py"


rule mass_sensitivity:
    input:
        sequences="results/tours/sequences.parquet",
        catalog="results/tours/catalog.parquet",
        reference="results/tours/reference_tour.parquet",
    output:
        runs="results/mass/sensitivity_runs.parquet",
        summary="results/mass/sensitivity.parquet",
    params:
        flyby={k: config["mass"]["flyby"][k] for k in ("flyby_km", "before_days", "after_days", "cadence_s")},
        sensitivity=config["mass"]["sensitivity"],
        seed=config["mass"]["seed"],
    threads: workflow.cores
    conda:
        "../envs/neoflyby.yaml"
    log:
        "logs/mass/sensitivity.log",
    script:
        "../../scripts/mass_sensitivity.py"


rule mass_estimates:
    input:
        sequences="results/tours/sequences.parquet",
        catalog="results/tours/catalog.parquet",
        reference="results/tours/reference_tour.parquet",
        isr="results/mass/lidar.parquet",
        sensitivity="results/mass/sensitivity.parquet",
    output:
        estimates="results/mass/estimates.parquet",
        summary="results/mass/summary.parquet",
    params:
        flyby=config["mass"]["flyby"],
        seed=config["mass"]["seed"],
    threads: workflow.cores
    conda:
        "../envs/neoflyby.yaml"
    log:
        "logs/mass/estimates.log",
    script:
        "../../scripts/mass_estimates.py"
