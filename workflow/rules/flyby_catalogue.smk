# Stage "flyby catalogue" (study 01 section 4.2): reachable asteroids per year, cumulative curves, polar maps,
# CR3BP-vs-ephemeris agreement, flyby likelihood and phasing, from both impulsive tables.


rule flyby_catalogue:
    input:
        cr3bp=A("impulsive_cr3bp"),
        ephemeris=A("impulsive_ephemeris"),
        targets=A("targets"),
        halo=A("halo"),
    output:
        per_asteroid=A("flyby_catalogue"),
        per_asteroid_csv=A("flyby_catalogue_csv"),
        per_year=A("per_year_csv"),
        cumulative=A("cumulative_csv"),
        likelihood=A("likelihood_csv"),
        agreement=A("agreement_json"),
        phasing=A("phasing_csv"),
        per_year_png=A("per_year_png"),
        cum_dv_png=A("cum_dv_png"),
        cum_tof_png=A("cum_tof_png"),
        dv_diff_png=A("dv_diff_png"),
        polar=directory(A("polar")),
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
    priority: RULE_PRIORITY["flyby_catalogue"]
    log:
        "logs/flyby_catalogue/flyby_catalogue.log",
    benchmark:
        "benchmarks/flyby_catalogue/flyby_catalogue.tsv",
    script:
        "../../scripts/flyby_catalogue.py"
