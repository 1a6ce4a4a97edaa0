# Tours stage (03): tour population -> MOID census of initial orbits -> sequences -> approach, reference tour.
# The sequence search is sharded by selected initial orbit (wildcard "slot").


rule tours_catalog:
    input:
        catalog_input,
    output:
        A("tours_catalog"),
    params:
        source=config["ingest"]["source"],
        catalog_path=config["data"]["catalog_path"],
        max_bad_fraction=config["catalog"]["max_bad_fraction"],
        cache_dir=config["ingest"]["cache_dir"],
        timeout_s=config["ingest"]["timeout_s"],
        retries=config["ingest"]["retries"],
        catalog_stride=config["tours"]["catalog_stride"],
        diameter_max_m=config["tours"]["diameter_max_m"],
        albedo_default=config["targets"]["albedo_default"],
    conda:
        "../envs/neoflyby.yaml"
    priority: RULE_PRIORITY["tours_catalog"]
    log:
        "logs/tours/catalog.log",
    benchmark:
        "benchmarks/tours/catalog.tsv",
    script:
        "../../scripts/tours_catalog.py"


rule initial_orbits:
    input:
        catalog=A("tours_catalog"),
    output:
        orbits=A("initial_orbits"),
        pairs=A("moid_pairs"),
    params:
        grid=config["tours"]["initial_orbits"],
        diameter_max_m=config["tours"]["diameter_max_m"],
    threads: config["resources"]["parallel_threads"]
    conda:
        "../envs/neoflyby.yaml"
    priority: RULE_PRIORITY["initial_orbits"]
    log:
        "logs/tours/initial_orbits.log",
    benchmark:
        "benchmarks/tours/initial_orbits.tsv",
    script:
        "../../scripts/tours_initial_orbits.py"


rule sequences_batch:
    input:
        orbits=A("initial_orbits"),
        pairs=A("moid_pairs"),
        catalog=A("tours_catalog"),
    output:
        shard("sequences"),
    params:
        slot=lambda wc: int(wc.slot),
        seq=config["tours"]["sequences"],
        n_top_pairs=config["tours"]["initial_orbits"]["n_top_pairs"],
    threads: 1
    conda:
        "../envs/neoflyby.yaml"
    priority: RULE_PRIORITY["sequences_batch"]
    log:
        "logs/tours/sequences_{slot}.log",
    benchmark:
        "benchmarks/tours/sequences_{slot}.tsv",
    script:
        "../../scripts/tours_sequences.py"


rule approach:
    input:
        sequences=A("sequences"),
        catalog=A("tours_catalog"),
        reference=A("reference_tour"),
    output:
        acquisition=A("acquisition"),
        reachable=A("reachable"),
        covariances=A("tour_covariances"),
    params:
        camera=config["tours"]["approach"]["camera"],
        reach=config["tours"]["approach"]["reach"],
        propagator=propagator_params(),
        covariances=config["covariances"],
        cache_dir=config["ingest"]["cache_dir"],
        timeout_s=config["ingest"]["timeout_s"],
        retries=config["ingest"]["retries"],
    conda:
        "../envs/neoflyby.yaml"
    priority: RULE_PRIORITY["approach"]
    log:
        "logs/tours/approach.log",
    benchmark:
        "benchmarks/tours/approach.tsv",
    script:
        "../../scripts/tours_approach.py"


rule reference_tour:
    input:
        sequences=A("sequences"),
        catalog=A("tours_catalog"),
        orbits=A("initial_orbits"),
    output:
        A("reference_tour"),
    params:
        settings=config["tours"]["reference_tour"],
    conda:
        "../envs/neoflyby.yaml"
    priority: RULE_PRIORITY["reference_tour"]
    log:
        "logs/tours/reference_tour.log",
    benchmark:
        "benchmarks/tours/reference_tour.tsv",
    script:
        "../../scripts/tours_reference_tour.py"
