# Report: one self-contained HTML page with every table and figure of the stages that exist.
# the artifacts the report reads, by registry name (each section is skipped when its artifacts are absent)
REPORT_INPUTS = ["catalog", "close_approaches", "targets", "covariances", "ephemerides", "halo", "halo_samples",
                 "departures", "manifolds_png", "candidates", "impulsive_cr3bp", "impulsive_ephemeris",
                 "flyby_catalogue_csv", "per_year_png", "cum_dv_png", "cum_tof_png", "dv_diff_png", "likelihood_csv", "phasing_csv",
                 "agreement_json", "polar", "comparisons_csv", "per_departure_csv", "lt_facts", "refine_figures",
                 "ground_campaign", "navigation_baseline", "navigation_scenarios"] + \
                (["initial_orbits", "sequences", "reference_tour", "acquisition", "reachable"]
                 if config["scope"]["tours"] else []) + \
                (["lidar_isr", "lidar_max_range", "mass_summary", "mass_sensitivity"] if config["scope"]["mass"] else []) + \
                (["cad_crosscheck"] if LIVE else [])


rule report:
    input:
        **{name: A(name) for name in REPORT_INPUTS},
        # the flyby catalogue pages read the refinements of both models
        **{f"{kind}_{m}": A(f"{kind}_{{model}}", model=m) for kind in ("quasi_impulsive", "low_thrust")
           for m in ("cr3bp", "ephemeris")},
        reproduction_spec=str(REPRODUCTION_SPEC),
    output:
        directory(A("report")),
    params:
        cfg={k: config.get(k, {}) for k in ("window", "close_approaches", "targets", "cr3bp", "halo", "departures",
                                    "manifolds", "prune", "impulsive", "ephemeris_model", "refine", "low_thrust",
                                    "navigation", "tours", "mass", "report")},
    conda:
        "../envs/neoflyby.yaml"
    priority: RULE_PRIORITY["report"]
    log:
        "logs/report/report.log",
    benchmark:
        "benchmarks/report/report.tsv",
    script:
        "../../scripts/report.py"
