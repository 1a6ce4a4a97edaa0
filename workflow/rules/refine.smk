# Refinement stage: duty-cycled intermediate (multi-impulse) and quasi-impulsive trajectories, both models.


wildcard_constraints:
    model="cr3bp|ephemeris",


rule multi_impulse:
    input:
        impulsive=A("impulsive_{model}"),
        departures=A("departures"),
        ephemerides=A("ephemerides"),
    output:
        A("multi_impulse_{model}"),
    params:
        settings=config["refine"],
        ephemeris_model=config["ephemeris_model"],
        mu=config["cr3bp"]["mu"],
        length_unit_km=config["cr3bp"]["length_unit_km"],
        memo_dir=memo_dir(),
    conda:
        "../envs/neoflyby.yaml"
    priority: RULE_PRIORITY["multi_impulse"]
    log:
        "logs/refine/multi_impulse_{model}.log",
    benchmark:
        "benchmarks/refine/multi_impulse_{model}.tsv",
    script:
        "../../scripts/refine_multi_impulse.py"


rule quasi_impulsive:
    input:
        multi=A("multi_impulse_{model}"),
        impulsive=A("impulsive_{model}"),
        departures=A("departures"),
        ephemerides=A("ephemerides"),
    output:
        A("quasi_impulsive_{model}"),
    params:
        settings=config["refine"],
        ephemeris_model=config["ephemeris_model"],
        mu=config["cr3bp"]["mu"],
        length_unit_km=config["cr3bp"]["length_unit_km"],
        memo_dir=memo_dir(),
    conda:
        "../envs/neoflyby.yaml"
    priority: RULE_PRIORITY["quasi_impulsive"]
    log:
        "logs/refine/quasi_impulsive_{model}.log",
    benchmark:
        "benchmarks/refine/quasi_impulsive_{model}.tsv",
    script:
        "../../scripts/refine_quasi_impulsive.py"


rule low_thrust_batch:
    input:
        impulsive=A("impulsive_{model}"),
        departures=A("departures"),
        ephemerides=A("ephemerides"),
    output:
        shard("low_thrust_{model}"),
    params:
        batch=lambda wc: int(wc.batch),
        n_batches=config["low_thrust"]["n_batches"],
        settings=config["low_thrust"],
        ephemeris_model=config["ephemeris_model"],
        mu=config["cr3bp"]["mu"],
        length_unit_km=config["cr3bp"]["length_unit_km"],
        memo_dir=memo_dir(),
    threads: 1
    conda:
        "../envs/neoflyby.yaml"
    priority: RULE_PRIORITY["low_thrust_batch"]
    log:
        "logs/refine/low_thrust_{model}_{batch}.log",
    benchmark:
        "benchmarks/refine/low_thrust_{model}_{batch}.tsv",
    script:
        "../../scripts/refine_low_thrust.py"


rule refine_summary:
    input:
        **{f"{k}_{m}": A(f"{n}_{m}") for m in ("cr3bp", "ephemeris")
           for k, n in (("impulsive", "impulsive"), ("multi", "multi_impulse"), ("quasi", "quasi_impulsive"),
                        ("lt", "low_thrust"))},
    output:
        comparisons=A("refine_comparisons"),
        comparisons_csv=A("comparisons_csv"),
        facts=A("lt_facts"),
        per_departure=A("per_departure_csv"),
        figures=directory(A("refine_figures")),
    conda:
        "../envs/neoflyby.yaml"
    priority: RULE_PRIORITY["refine_summary"]
    log:
        "logs/refine/summary.log",
    benchmark:
        "benchmarks/refine/summary.tsv",
    script:
        "../../scripts/refine_summary.py"
