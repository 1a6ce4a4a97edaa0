# Gather rules, generated from the artifact registry (neoflyby/artifacts.py): one per sharded artifact.
# Each concatenates its shards, sorts the rows by the registry's sort_by and sums the shards' counts; a second
# of work, so on a cluster it runs in the Snakemake process (localrule) instead of as a job.

for _art in _artifacts.sharded():

    rule:
        name:
            _art.rule_name
        input:
            expand(_art.shards, allow_missing=True, **{_art.batch_wildcard: shard_indices(_art.name)}),
        output:
            _art.path,
        params:
            artifact=_art.name,
            sort_by=list(_art.sort_by),
        conda:
            "../envs/neoflyby.yaml"
        priority: RULE_PRIORITY[_art.rule_name]
        localrule: True
        log:
            _art.log,
        benchmark:
            _art.benchmark,
        script:
            "../../scripts/gather_shards.py"
