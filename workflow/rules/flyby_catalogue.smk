# Stage "flyby catalogue" (study 01 section 4.2): reachable asteroids per year, cumulative curves, polar maps,
# CR3BP-vs-ephemeris agreement, flyby likelihood and phasing, from both impulsive tables.


rule flyby_catalogue:
    input:
        cr3bp="results/impulsive/cr3bp.parquet",
        ephemeris="results/impulsive/ephemeris.parquet",
        targets="results/ingest/targets.parquet",
        halo="results/cr3bp/halo.parquet",
    output:
        per_asteroid="results/flyby_catalogue/per_asteroid.parquet",
        per_asteroid_csv="results/flyby_catalogue/per_asteroid.csv",
        per_year="results/flyby_catalogue/per_year.csv",
        cumulative="results/flyby_catalogue/cumulative.csv",
        likelihood="results/flyby_catalogue/likelihood.csv",
        agreement="results/flyby_catalogue/agreement.json",
        phasing="results/flyby_catalogue/phasing.csv",
        per_year_png=report("results/flyby_catalogue/reachable_per_year.png", caption="../report/reachable_per_year.rst",
                            category="Flyby catalogue"),
        cum_dv_png=report("results/flyby_catalogue/cumulative_vs_dv_ms.png", caption="../report/cumulative.rst",
                          category="Flyby catalogue"),
        cum_tof_png=report("results/flyby_catalogue/cumulative_vs_tof_days.png", caption="../report/cumulative.rst",
                           category="Flyby catalogue"),
        dv_diff_png=report("results/flyby_catalogue/dv_difference.png", caption="../report/dv_difference.rst",
                           category="Flyby catalogue"),
        polar=directory("results/flyby_catalogue/polar"),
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
        "logs/flyby_catalogue/flyby_catalogue.log",
    script:
        "../../scripts/flyby_catalogue.py"
