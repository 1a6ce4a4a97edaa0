# Prune stage: targets near the approximated unstable manifolds, with Earth MOIDs.


rule prune:
    input:
        targets=A("targets"),
        ephemerides=A("ephemerides"),
        manifolds=A("manifolds"),
        catalog=A("catalog"),
    output:
        candidates=A("candidates"),
        all_pairs=A("prune_all_pairs"),
    params:
        threshold_au=config["prune"]["threshold_au"],
        moid_grid=config["prune"]["moid_grid"],
        length_unit_km=config["cr3bp"]["length_unit_km"],
        start_utc=config["window"]["start_utc"],
        end_utc=config["window"]["end_utc"],
    conda:
        "../envs/neoflyby.yaml"
    priority: RULE_PRIORITY["prune"]
    log:
        "logs/prune/prune.log",
    benchmark:
        "benchmarks/prune/prune.tsv",
    script:
        "../../scripts/prune_candidates.py"
