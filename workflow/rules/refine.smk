# Refinement stage: duty-cycled intermediate (multi-impulse) and quasi-impulsive trajectories, both models.


wildcard_constraints:
    model="cr3bp|ephemeris",


rule multi_impulse:
    input:
        impulsive="results/impulsive/{model}.parquet",
        departures="results/cr3bp/departures.parquet",
        ephemerides="results/ingest/ephemerides.parquet",
    output:
        "results/refine/multi_impulse_{model}.parquet",
    params:
        settings=config["refine"],
        ephemeris_model=config["ephemeris_model"],
        mu=config["cr3bp"]["mu"],
        length_unit_km=config["cr3bp"]["length_unit_km"],
    conda:
        "../envs/neoflyby.yaml"
    log:
        "logs/refine/multi_impulse_{model}.log",
    script:
        "../../scripts/refine_multi_impulse.py"


rule quasi_impulsive:
    input:
        multi="results/refine/multi_impulse_{model}.parquet",
        impulsive="results/impulsive/{model}.parquet",
        departures="results/cr3bp/departures.parquet",
        ephemerides="results/ingest/ephemerides.parquet",
    output:
        "results/refine/quasi_impulsive_{model}.parquet",
    params:
        settings=config["refine"],
        ephemeris_model=config["ephemeris_model"],
        mu=config["cr3bp"]["mu"],
        length_unit_km=config["cr3bp"]["length_unit_km"],
    conda:
        "../envs/neoflyby.yaml"
    log:
        "logs/refine/quasi_impulsive_{model}.log",
    script:
        "../../scripts/refine_quasi_impulsive.py"
