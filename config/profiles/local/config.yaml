# Local profile: `snakemake --profile config/profiles/local` (all cores of this machine).
cores: 2
rerun-incomplete: true
keep-going: false
printshellcmds: true
show-failed-logs: true
latency-wait: 5
