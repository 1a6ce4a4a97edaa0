# Test configuration: an overlay of config/config.yaml (which holds every key and its meaning). Only what makes
# the end-to-end run small differs here: six real asteroids, L2 only, 3 departure points, tiny GA budgets and
# Monte Carlo counts, a thinned tour census. Run it with
#   snakemake --cores 2 --configfile config/config.yaml tests/config/config.yaml
# (Snakemake merges the second file into the first key by key; lists are replaced whole).
catalog:
  select: [Apophis, 1997 XF11, 2011 GA, 2017 XC62, 2019 AV2, Eros]
ingest:
  n_batches: 2
covariances:
  n_sim_obs: 60
halo:
  lpoints: [L2]
departures:
  n_points: 3
impulsive:
  ga_pop_size: 8
  ga_n_gen: 3
  n_batches: 2
low_thrust:
  ga_pop: 8
  ga_gen: 3
  ga_gen_cr3bp: 3
  collocation_intervals: 40
  ipopt_max_iter: 300
  n_batches: 2
navigation:
  runs: 300
  scenarios:
    runs: 100
tours:
  catalog_stride: 20
  initial_orbits:
    r_step_au: 0.1
    argp_step_deg: 30
    n_top_pairs: 2
  sequences:
    n_dates: 12
    m0_step_deg: 2
    beam_width: 30
    keep_per_n: 5
  reference_tour:
    members: [2000 KC]
    transfer_days_max: 1100
    interval_days: 5
  approach:
    camera:
      days_before: [1, 10, 30]
    reach:
      n_directions: 24
      days_before: [1, 10]
mass:
  ranging:
    energies_uj: [1500]
    ranges_km: [10]
    n_pulses: 10
    n_dark: 20
  isr:
    ranges_km: [2]
    n_pulses: 40
  flyby:
    cadence_s: 1800
    masses_kg: [1.0e+9, 1.0e+11]
    n_noise_runs: 2
    fit:
      n_coarse: 13
      n_refine: 2
  sensitivity:
    masses_kg: [1.0e+9, 1.0e+12]
    n_runs: 60
