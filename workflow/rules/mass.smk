# Mass stage (03 §5): SPAD LIDAR model -> flyby-distance sensitivity -> grid-search mass estimates.


rule lidar:
    output:
        isr=A("lidar_isr"),
        ranging=A("lidar_ranging"),
        max_range=A("lidar_max_range"),
    params:
        lidar=config["mass"]["lidar"],
        ranging=config["mass"]["ranging"],
        isr=config["mass"]["isr"],
        seed=config["mass"]["seed"],
    threads: config["resources"]["background_threads"]
    conda:
        "../envs/neoflyby.yaml"
    priority: RULE_PRIORITY["lidar"]
    log:
        "logs/mass/lidar.log",
    benchmark:
        "benchmarks/mass/lidar.tsv",
    script:
        "../../scripts/mass_lidar.py"


rule mass_sensitivity:
    input:
        sequences=A("sequences"),
        catalog=A("tours_catalog"),
        reference=A("reference_tour"),
    output:
        runs=A("mass_sensitivity_runs"),
        summary=A("mass_sensitivity"),
    params:
        flyby={k: config["mass"]["flyby"][k] for k in ("flyby_km", "before_days", "after_days", "cadence_s")},
        sensitivity=config["mass"]["sensitivity"],
        seed=config["mass"]["seed"],
    threads: config["resources"]["background_threads"]
    conda:
        "../envs/neoflyby.yaml"
    priority: RULE_PRIORITY["mass_sensitivity"]
    log:
        "logs/mass/sensitivity.log",
    benchmark:
        "benchmarks/mass/sensitivity.tsv",
    script:
        "../../scripts/mass_sensitivity.py"


rule mass_estimates:
    input:
        sequences=A("sequences"),
        catalog=A("tours_catalog"),
        reference=A("reference_tour"),
        isr=A("lidar_isr"),
        sensitivity=A("mass_sensitivity"),
    output:
        estimates=A("mass_estimates"),
        summary=A("mass_summary"),
    params:
        flyby=config["mass"]["flyby"],
        seed=config["mass"]["seed"],
    threads: config["resources"]["background_threads"]
    conda:
        "../envs/neoflyby.yaml"
    priority: RULE_PRIORITY["mass_estimates"]
    log:
        "logs/mass/estimates.log",
    benchmark:
        "benchmarks/mass/estimates.tsv",
    script:
        "../../scripts/mass_estimates.py"
