# Navigation stage (02): ground campaign, Monte Carlo of the guidance strategies, sensitivity scenarios.


rule ground_campaign:
    input:
        impulsive=A("impulsive_ephemeris"),
        catalog=A("catalog"),
        covariances=A("covariances"),
        ephemerides=A("ephemerides"),
    output:
        A("ground_campaign"),
    params:
        settings=config["navigation"],
    conda:
        "../envs/neoflyby.yaml"
    priority: RULE_PRIORITY["ground_campaign"]
    log:
        "logs/navigation/ground_campaign.log",
    benchmark:
        "benchmarks/navigation/ground_campaign.tsv",
    script:
        "../../scripts/nav_ground_campaign.py"


rule montecarlo_batch:
    input:
        impulsive=A("impulsive_ephemeris"),
        ground=A("ground_campaign"),
        catalog=A("catalog"),
        ephemerides=A("ephemerides"),
    output:
        shard("navigation_baseline"),
    params:
        batch=lambda wc: int(wc.batch),
        n_batches=config["navigation"]["n_batches"],
        settings=config["navigation"],
        mode="baseline",
        memo_dir=memo_dir(),
    threads: 1
    conda:
        "../envs/neoflyby.yaml"
    priority: RULE_PRIORITY["montecarlo_batch"]
    log:
        "logs/navigation/montecarlo_{batch}.log",
    benchmark:
        "benchmarks/navigation/montecarlo_{batch}.tsv",
    script:
        "../../scripts/nav_montecarlo.py"


rule nav_scenarios_batch:
    input:
        impulsive=A("impulsive_ephemeris"),
        ground=A("ground_campaign"),
        catalog=A("catalog"),
        ephemerides=A("ephemerides"),
    output:
        shard("navigation_scenarios"),
    params:
        batch=lambda wc: int(wc.batch),
        n_batches=config["navigation"]["n_batches"],
        settings=config["navigation"],
        mode="scenarios",
        memo_dir=memo_dir(),
    threads: 1
    conda:
        "../envs/neoflyby.yaml"
    priority: RULE_PRIORITY["nav_scenarios_batch"]
    log:
        "logs/navigation/scenarios_{batch}.log",
    benchmark:
        "benchmarks/navigation/scenarios_{batch}.tsv",
    script:
        "../../scripts/nav_montecarlo.py"

