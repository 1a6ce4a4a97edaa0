# SLURM profile (snakemake-executor-plugin-slurm, `pip install -e ".[slurm]"`):
#   snakemake --profile config/profiles/slurm [--configfile my.yaml]
# At a site, edit slurm_partition (and slurm_account if your user has several accounts; with one the plugin
# finds it with sacctmgr). Each sharded rule's batches (ingest.n_batches, impulsive.n_batches,
# ephemeris_model.n_batches, low_thrust.n_batches, navigation.n_batches, tours.sequences) are separate jobs:
# raise them to use more nodes. Gather rules and `all` run in the Snakemake process (localrule).
# CPUs per job = the rule's threads (1 for every rule but the reach screen and census, which take
# resources.parallel_threads, and the LIDAR and mass rules, which take resources.background_threads - both 1 by
# default, for a 2-core machine: raise them on a cluster); no cpus_per_task here so the two cannot disagree.
# Memory and runtime: peak RSS and wall time per rule from `python tests/benchmarks/bench_pipeline.py RUN`
# on a full run of the 2019 catalogue (2 cores), with headroom (memory x ~2, runtime x 3 or at least 10 min).
executor: slurm
jobs: 64
rerun-incomplete: true
show-failed-logs: true
latency-wait: 30
max-status-checks-per-second: 2
# Job status from squeue, not sacct: with plugin 2.8.0 a job cancelled by scancel shows in sacct as
# "CANCELLED by <uid>", which the plugin does not recognise as a failure, so Snakemake would wait for it
# forever (tests/test_slurm.py cancels one). squeue prints plain "CANCELLED" for as long as slurmctld keeps
# finished jobs (MinJobAge); the plugin itself falls back to sacct when MinJobAge is below 3 x the first
# status interval. Check `scontrol show config | grep MinJobAge` at your site: it must exceed 180 s (the
# plugin's longest interval between checks), or a finished job that already left squeue counts as done.
slurm-status-command: squeue
slurm-init-seconds-before-status-checks: 10
default-resources:
  slurm_partition: "compute"   # site-specific
  # slurm_account: "my-account"
  runtime: 10                  # minutes per job
  mem_mb: 1500
set-resources:
  catalog: {mem_mb: 2000}
  tours_catalog: {mem_mb: 2000}
  ephemerides_batch: {mem_mb: 3000, runtime: 30}
  covariances_batch: {runtime: 30}
  close_approaches_batch: {runtime: 30}
  prune: {mem_mb: 2000}
  impulsive_cr3bp_batch: {runtime: 45}       # 830 s the longest of 8 shards
  impulsive_ephemeris_batch: {runtime: 25}   # 421 s
  low_thrust_batch: {runtime: 60}            # 1,044 s
  multi_impulse: {runtime: 25}               # 432 s
  nav_scenarios_batch: {runtime: 20}         # 329 s
  montecarlo_batch: {runtime: 20}
  initial_orbits: {mem_mb: 4000, runtime: 30}
  sequences_batch: {runtime: 30}
  reference_tour: {mem_mb: 2000, runtime: 30}
  mass_sensitivity: {runtime: 30}
  mass_estimates: {mem_mb: 2000, runtime: 65}   # 1,256 s with both model sides
  report: {mem_mb: 3000}
