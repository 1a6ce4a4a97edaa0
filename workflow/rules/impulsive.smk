# Impulsive flyby design in the CR3BP and in the ephemeris model, sharded by candidate batches.
# The searches run once to the ceiling (impulsive.search_dv_ceiling_ms, search_tof_ceiling_days, at the TOF levels
# tof_levels_days) and take neither the dV budget nor the TOF limit: the rules impulsive_cr3bp and
# impulsive_ephemeris select their rows by impulsive.dv_max_ms and tof_max_days (issue 32 point 2), so a budget
# change reruns no search, and a TOF change only the ephemeris batches (bounded by the new level, so their rows
# are recomputed; every row downstream whose design did not change is served by the row memo).


rule impulsive_reach:
    input:
        candidates=A("candidates"),
        departures=A("departures"),
        ephemerides=A("ephemerides"),
    output:
        A("impulsive_reach"),
    params:
        settings={k: config["impulsive"][k] for k in ("reach", "search_dv_ceiling_ms", "search_tof_ceiling_days", "seed")},
        mu=config["cr3bp"]["mu"],
        length_unit_km=config["cr3bp"]["length_unit_km"],
    # on the critical path: every CR3BP batch waits for it
    threads: config["resources"]["parallel_threads"]
    conda:
        "../envs/neoflyby.yaml"
    priority: RULE_PRIORITY["impulsive_reach"]
    log:
        "logs/impulsive/reach.log",
    benchmark:
        "benchmarks/impulsive/reach.tsv",
    script:
        "../../scripts/impulsive_reach.py"


rule impulsive_cr3bp_batch:
    input:
        candidates=A("candidates"),
        departures=A("departures"),
        ephemerides=A("ephemerides"),
        reach=A("impulsive_reach"),
    output:
        shard("impulsive_cr3bp_search"),
    params:
        batch=lambda wc: int(wc.batch),
        n_batches=config["impulsive"]["n_batches"],
        settings=search_settings(),
        mu=config["cr3bp"]["mu"],
        length_unit_km=config["cr3bp"]["length_unit_km"],
        start_utc=config["window"]["start_utc"],
        end_utc=config["window"]["end_utc"],
        memo_dir=memo_dir(),
    threads: 1
    conda:
        "../envs/neoflyby.yaml"
    priority: RULE_PRIORITY["impulsive_cr3bp_batch"]
    log:
        "logs/impulsive/cr3bp_{batch}.log",
    benchmark:
        "benchmarks/impulsive/cr3bp_{batch}.tsv",
    script:
        "../../scripts/impulsive_cr3bp.py"


rule impulsive_ephemeris_batch:
    input:
        cr3bp=A("impulsive_cr3bp_search"),
        departures=A("departures"),
        ephemerides=A("ephemerides"),
    output:
        shard("impulsive_ephemeris_search"),
    params:
        batch=lambda wc: int(wc.batch),
        n_batches=config["impulsive"]["n_batches"],
        settings=search_settings(),
        tof_max_days=config["impulsive"]["tof_max_days"],
        model=config["ephemeris_model"],
        memo_dir=memo_dir(),
    threads: 1
    conda:
        "../envs/neoflyby.yaml"
    priority: RULE_PRIORITY["impulsive_ephemeris_batch"]
    log:
        "logs/impulsive/ephemeris_{batch}.log",
    benchmark:
        "benchmarks/impulsive/ephemeris_{batch}.tsv",
    script:
        "../../scripts/impulsive_ephemeris.py"



rule impulsive_cr3bp:
    input:
        search=A("impulsive_cr3bp_search"),
    output:
        A("impulsive_cr3bp"),
    params:
        dv_max_ms=config["impulsive"]["dv_max_ms"],
        tof_max_days=config["impulsive"]["tof_max_days"],
    conda:
        "../envs/neoflyby.yaml"
    priority: RULE_PRIORITY["impulsive_cr3bp"]
    log:
        "logs/impulsive/cr3bp_select.log",
    benchmark:
        "benchmarks/impulsive/cr3bp_select.tsv",
    script:
        "../../scripts/impulsive_select.py"


rule impulsive_ephemeris:
    input:
        search=A("impulsive_ephemeris_search"),
        cr3bp=A("impulsive_cr3bp"),
    output:
        A("impulsive_ephemeris"),
    params:
        dv_max_ms=config["impulsive"]["dv_max_ms"],
        tof_max_days=config["impulsive"]["tof_max_days"],
    conda:
        "../envs/neoflyby.yaml"
    priority: RULE_PRIORITY["impulsive_ephemeris"]
    log:
        "logs/impulsive/ephemeris_select.log",
    benchmark:
        "benchmarks/impulsive/ephemeris_select.tsv",
    script:
        "../../scripts/impulsive_select.py"
