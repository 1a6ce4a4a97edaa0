# Live-mode overlay: "today's sky". The current MPC NEA catalogue, CNEOS cad.api as the target list, JPL
# Horizons ephemerides (astroquery) and JPL SBDB covariances (astroquery, cov=mat) over 2027-2035, every
# answer cached and checksum-verified under ingest.cache_dir (a rerun reads only the cache). Needs the network.
#   snakemake --cores 2 --configfile config/config.yaml config/live.yaml                       # every NEA
#   snakemake --cores 2 --configfile config/config.yaml tests/config/config.yaml config/live.yaml   # six, small
# Another covariance service: --config 'covariances={source: neocc}' (ESA NEOCC .ke1) or neodys (NEODyS .eq1).
ingest:
  source: live
  cache_dir: resources/cache
window:
  start_utc: "2027-01-01"
  end_utc: "2035-12-31"
covariances:
  source: sbdb
