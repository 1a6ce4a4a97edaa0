# Tours stage (03): tour population -> MOID census of initial orbits -> sequences -> approach, reference tour.
# The sequence search is sharded by selected initial orbit (wildcard "slot").

TOUR_SLOTS = list(range(config["tours"]["initial_orbits"]["n_top_pairs"]
                        * config["tours"]["sequences"]["argp_per_pair"]))


rule tours_catalog:
    input:
        catalog_input,
    output:
        "results/tours/catalog.parquet",
    params:
        source=config["ingest"]["source"],
        catalog_path=config["data"]["catalog_path"],
        max_bad_fraction=config["catalog"]["max_bad_fraction"],
        cache_dir=config["ingest"]["cache_dir"],
        timeout_s=config["ingest"]["timeout_s"],
        catalog_stride=config["tours"]["catalog_stride"],
        diameter_max_m=config["tours"]["diameter_max_m"],
        albedo_default=config["targets"]["albedo_default"],
    conda:
        "../envs/neoflyby.yaml"
    log:
        "logs/tours/catalog.log",
    script:
        "../../scripts/tours_catalog.py"


rule initial_orbits:
    input:
        catalog="results/tours/catalog.parquet",
    output:
        orbits="results/tours/initial_orbits.parquet",
        pairs="results/tours/moid_pairs.parquet",
    params:
        grid=config["tours"]["initial_orbits"],
        diameter_max_m=config["tours"]["diameter_max_m"],
    threads: workflow.cores
    conda:
        "../envs/neoflyby.yaml"
    log:
        "logs/tours/initial_orbits.log",
    script:
        "../../scripts/tours_initial_orbits.py"


rule sequences_batch:
    input:
        orbits="results/tours/initial_orbits.parquet",
        pairs="results/tours/moid_pairs.parquet",
        catalog="results/tours/catalog.parquet",
    output:
        temp("results/tours/shards/sequences_{slot}.parquet"),
    params:
        slot=lambda wc: int(wc.slot),
        seq=config["tours"]["sequences"],
        n_top_pairs=config["tours"]["initial_orbits"]["n_top_pairs"],
    threads: 1
    conda:
        "../envs/neoflyby.yaml"
    log:
        "logs/tours/sequences_{slot}.log",
    script:
        "../../scripts/tours_sequences.py"


rule sequences:
    input:
        expand("results/tours/shards/sequences_{slot}.parquet", slot=TOUR_SLOTS),
    output:
        "results/tours/sequences.parquet",
    params:
        artifact="sequences",
        sort_by=["start_tdb_jd", "initial_orbit_id", "n_asteroids", "dv_total_kms"],
    conda:
        "../envs/neoflyby.yaml"
    log:
        "logs/tours/sequences.log",
    script:
        "../../scripts/gather_shards.py"


rule approach:
    input:
        sequences="results/tours/sequences.parquet",
        catalog="results/tours/catalog.parquet",
        reference="results/tours/reference_tour.parquet",
    output:
        acquisition="results/tours/acquisition.parquet",
        reachable="results/tours/reachable.parquet",
        covariances="results/tours/covariances.parquet",
    params:
        camera=config["tours"]["approach"]["camera"],
        reach=config["tours"]["approach"]["reach"],
        propagator=propagator_params(),
        covariances=config["covariances"],
    conda:
        "../envs/neoflyby.yaml"
    log:
        "logs/tours/approach.log",
    script:
        "../../scripts/tours_approach.py"


rule reference_tour:
    input:
        sequences="results/tours/sequences.parquet",
        catalog="results/tours/catalog.parquet",
        orbits="results/tours/initial_orbits.parquet",
    output:
        "results/tours/reference_tour.parquet",
    params:
        settings=config["tours"]["reference_tour"],
    conda:
        "../envs/neoflyby.yaml"
    log:
        "logs/tours/reference_tour.log",
    script:
        "../../scripts/tours_reference_tour.py"
