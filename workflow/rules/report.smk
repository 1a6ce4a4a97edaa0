# Report: one self-contained HTML page with every table and figure of the stages that exist.
import os



rule report:
    input:
        catalog="results/ingest/catalog.parquet",
        close_approaches="results/ingest/close_approaches.parquet",
        targets="results/ingest/targets.parquet",
        covariances="results/ingest/covariances.parquet",
        ephemerides="results/ingest/ephemerides.parquet",
        halo="results/cr3bp/halo.parquet",
        halo_samples="results/cr3bp/halo_samples.parquet",
        dep="results/cr3bp/departures.parquet",
        manifolds_png="results/cr3bp/manifolds_xy.png",
        candidates="results/prune/candidates.parquet",
        imp_cr3bp="results/impulsive/cr3bp.parquet",
        imp_ephemeris="results/impulsive/ephemeris.parquet",
        per_asteroid="results/flyby_catalogue/per_asteroid.csv",
        per_year_png="results/flyby_catalogue/reachable_per_year.png",
        cum_dv_png="results/flyby_catalogue/cumulative_vs_dv_ms.png",
        cum_tof_png="results/flyby_catalogue/cumulative_vs_tof_days.png",
        dv_diff_png="results/flyby_catalogue/dv_difference.png",
        likelihood="results/flyby_catalogue/likelihood.csv",
        agreement="results/flyby_catalogue/agreement.json",
        polar="results/flyby_catalogue/polar",
        comparisons="results/refine/comparisons.csv",
        per_departure="results/refine/per_departure.csv",
        reproduction_spec=os.path.join(workflow.basedir, "workflow", "report", "reproduction.yaml"),
        lt_facts="results/refine/low_thrust_facts.json",
        refine_figures="results/refine/figures",
        ground="results/navigation/ground_campaign.parquet",
        montecarlo="results/navigation/montecarlo.parquet",
        scenarios="results/navigation/scenarios.parquet",
        initial_orbits="results/tours/initial_orbits.parquet",
        sequences="results/tours/sequences.parquet",
        reference_tour="results/tours/reference_tour.parquet",
        acquisition="results/tours/acquisition.parquet",
        reachable="results/tours/reachable.parquet",
        isr="results/mass/lidar.parquet",
        max_range="results/mass/lidar_max_range.parquet",
        mass_summary="results/mass/summary.parquet",
        sensitivity="results/mass/sensitivity.parquet",
    output:
        directory("results/report"),
    params:
        cfg={k: config[k] for k in ("window", "close_approaches", "targets", "cr3bp", "halo", "departures",
                                    "manifolds", "prune", "impulsive", "ephemeris_model", "refine", "low_thrust",
                                    "navigation", "tours", "mass")},
    conda:
        "../envs/neoflyby.yaml"
    log:
        "logs/report/report.log",
    script:
        "../../scripts/report.py"
