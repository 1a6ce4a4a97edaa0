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


LT_BATCHES = list(range(config["low_thrust"]["n_batches"]))


rule low_thrust_batch:
    input:
        impulsive="results/impulsive/{model}.parquet",
        departures="results/cr3bp/departures.parquet",
        ephemerides="results/ingest/ephemerides.parquet",
    output:
        temp("results/refine/shards/low_thrust_{model}_{batch}.parquet"),
    params:
        batch=lambda wc: int(wc.batch),
        n_batches=config["low_thrust"]["n_batches"],
        settings=config["low_thrust"],
        ephemeris_model=config["ephemeris_model"],
        mu=config["cr3bp"]["mu"],
        length_unit_km=config["cr3bp"]["length_unit_km"],
    threads: 1
    conda:
        "../envs/neoflyby.yaml"
    log:
        "logs/refine/low_thrust_{model}_{batch}.log",
    script:
        "../../scripts/refine_low_thrust.py"


rule low_thrust:
    input:
        expand("results/refine/shards/low_thrust_{{model}}_{batch}.parquet", batch=LT_BATCHES),
    output:
        "results/refine/low_thrust_{model}.parquet",
    params:
        artifact="low_thrust",
        sort_by=["lpoint", "ca_tdb_jd", "designation", "departure_index"],
    conda:
        "../envs/neoflyby.yaml"
    log:
        "logs/refine/low_thrust_{model}.log",
    script:
        "../../scripts/gather_shards.py"


rule refine_summary:
    input:
        **{f"{k}_{m}": f"results/{d}/{f}{m}.parquet" for m in ("cr3bp", "ephemeris")
           for k, d, f in (("impulsive", "impulsive", ""), ("multi", "refine", "multi_impulse_"),
                           ("quasi", "refine", "quasi_impulsive_"), ("lt", "refine", "low_thrust_"))},
    output:
        comparisons="results/refine/comparisons.parquet",
        comparisons_csv=report("results/refine/comparisons.csv", caption="../report/refine_comparisons.rst",
                               category="Thrusting models"),
        facts="results/refine/low_thrust_facts.json",
        per_departure="results/refine/per_departure.csv",
        figures=directory("results/refine/figures"),
    conda:
        "../envs/neoflyby.yaml"
    log:
        "logs/refine/summary.log",
    script:
        "../../scripts/refine_summary.py"
