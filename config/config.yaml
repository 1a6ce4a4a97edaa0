# neoflyby configuration. Units are in the key names. Validated at start-up
# against workflow/schemas/config.schema.json (unknown keys are errors).

data:
  # MPC orbit catalogue (MPCORB fixed-column format); read, never copied.
  catalog_path: ../shared/data/mpc/NEA_epoch2019-07-02.txt

ingest:
  source: snapshot          # snapshot (offline files) | live (CNEOS, SBDB, Horizons, NEODyS, MPC)
  cache_dir: resources/cache
  n_batches: 8              # shards of the catalogue / target list (parallel jobs)
  timeout_s: 60             # live services only

catalog:
  max_bad_fraction: 0.01    # more malformed records than this share stops the run
  select: []                # designations/names/numbers to keep; empty = whole catalogue

window:
  start_utc: "2019-01-01"
  end_utc: "2030-12-31"

propagator:
  # perturbing bodies of the ingest n-body model (names; Earth and Moon separate)
  bodies: [mercury, venus, earth, moon, mars, jupiter, saturn, uranus, neptune]
  gr: true                  # 1PN solar relativistic term
  rtol: 1.0e-11

close_approaches:
  dist_max_au: 0.1

targets:
  h_max: 22.5
  albedo_default: 0.154     # geometric albedo when none is known

ephemerides:
  half_window_days: 120
  step_hours: 6

covariances:
  n_sim_obs: 120
  min_elongation_deg: 60
  default_rms_arcsec: 0.5
  prior_sigma_pos_au: 0.1
  prior_sigma_vel_kms: 1.0

cr3bp:
  mu: 3.0404234e-6          # Sun-EMB mass parameter from DE421 GMs (stated once, here)
