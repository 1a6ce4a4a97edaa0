# Three-body stage: halo orbits, departure points, approximated unstable manifolds.


rule halo:
    output:
        halo=A("halo"),
        samples=A("halo_samples"),
    params:
        mu=config["cr3bp"]["mu"],
        length_unit_km=config["cr3bp"]["length_unit_km"],
        lpoints=config["halo"]["lpoints"],
        family=config["halo"]["family"],
        extents_km=config["halo"]["extents_km"],
        n_samples=config["halo"]["n_samples"],
    conda:
        "../envs/neoflyby.yaml"
    priority: RULE_PRIORITY["halo"]
    log:
        "logs/cr3bp/halo.log",
    benchmark:
        "benchmarks/cr3bp/halo.tsv",
    script:
        "../../scripts/cr3bp_halo.py"


rule departures:
    input:
        halo=A("halo"),
    output:
        A("departures"),
    params:
        family=config["halo"]["family"],
        n_points=config["departures"]["n_points"],
        length_unit_km=config["cr3bp"]["length_unit_km"],
    conda:
        "../envs/neoflyby.yaml"
    priority: RULE_PRIORITY["departures"]
    log:
        "logs/cr3bp/departures.log",
    benchmark:
        "benchmarks/cr3bp/departures.tsv",
    script:
        "../../scripts/cr3bp_departures.py"


rule manifolds:
    input:
        departures=A("departures"),
        halo_samples=A("halo_samples"),
    output:
        manifolds=A("manifolds"),
        plot=A("manifolds_png"),
    params:
        mu=config["cr3bp"]["mu"],
        length_unit_km=config["cr3bp"]["length_unit_km"],
        dv_ms=config["manifolds"]["dv_ms"],
        duration_days=config["manifolds"]["duration_days"],
        sample_days=config["manifolds"]["sample_days"],
    conda:
        "../envs/neoflyby.yaml"
    priority: RULE_PRIORITY["manifolds"]
    log:
        "logs/cr3bp/manifolds.log",
    benchmark:
        "benchmarks/cr3bp/manifolds.tsv",
    script:
        "../../scripts/cr3bp_manifolds.py"
