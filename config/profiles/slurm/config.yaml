# SLURM profile: `pip install snakemake-executor-plugin-slurm`, then
#   snakemake --profile config/profiles/slurm
# Every sharded rule (close_approaches_batch, ephemerides_batch, covariances_batch, impulsive_*_batch,
# low_thrust_batch) becomes one cluster job per batch; raise the n_batches keys of the config to use more nodes.
executor: slurm
jobs: 64
rerun-incomplete: true
show-failed-logs: true
latency-wait: 60
default-resources:
  slurm_partition: "compute"   # site-specific
  runtime: 120                 # minutes per job
  mem_mb: 4000
  cpus_per_task: 1
set-resources:
  ephemerides:
    mem_mb: 8000
  report:
    mem_mb: 8000
