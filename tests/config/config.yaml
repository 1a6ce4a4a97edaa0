# Small end-to-end configuration: a handful of real asteroids from the offline
# catalogue, two batches. Used by tests/test_workflow.py (and CI).
data:
  catalog_path: ../shared/data/mpc/NEA_epoch2019-07-02.txt
ingest:
  source: snapshot
  cache_dir: resources/cache
  n_batches: 2
  timeout_s: 60
catalog:
  max_bad_fraction: 0.01
  select: ["Apophis", "1997 XF11", "2011 GA", "2017 XC62", "2019 AV2", "Eros"]
window:
  start_utc: "2019-01-01"
  end_utc: "2030-12-31"
propagator:
  bodies: [mercury, venus, earth, moon, mars, jupiter, saturn, uranus, neptune]
  gr: true
  rtol: 1.0e-11
close_approaches:
  dist_max_au: 0.1
targets:
  h_max: 22.5
  albedo_default: 0.154
ephemerides:
  half_window_days: 120
  step_hours: 6
covariances:
  n_sim_obs: 60
  min_elongation_deg: 60
  default_rms_arcsec: 0.5
  prior_sigma_pos_au: 0.1
  prior_sigma_vel_kms: 1.0
cr3bp:
  mu: 3.0404234e-6
  length_unit_km: 149597870.7

halo:
  lpoints: [L2]
  family: northern          # departures and manifolds use this family; both are in halo.parquet
  extents_km: [500000, 1500000, 800000]   # x, y, z ranges; matched in the least-squares sense
  n_samples: 2001           # dense samples over one period

departures:
  n_points: 3

manifolds:
  dv_ms: [80]               # impulse(s) along the unstable direction; add smaller ones for a tube
  duration_days: 150
  sample_days: 0.25

prune:
  threshold_au: 0.02        # keep (asteroid, L-point, departure point) within this of a manifold
  moid_grid: 96             # grid points of the MOID search (per revolution of orbit 1)

impulsive:
  dv_max_ms: 80
  tof_max_days: 150
  miss_max_km: 1.0          # a feasible row's re-propagated miss must be below this
  ga_pop_size: 8            # NSGA-II over (t_dv2, |dv1|, |dv2|)
  ga_n_gen: 3
  one_impulse_step_ms: 2.0  # scan step of the one-impulse minimum (then bisection)
  polish: true              # SLSQP on the continuous problem from the best solutions
  seed: 20190101            # per-candidate seeds derive from this and the candidate key
  n_batches: 2

ephemeris_model:
  # design bodies of the ephemeris model (Sun is the central body), DE421
  bodies: [emb, mars, jupiter, saturn]
  gr: false
  ga_pop_size: 12
  ga_n_gen: 5

refine:
  # high-impulse thruster (intermediate and quasi-impulsive models)
  impulse_cap_ms: 1.5       # largest intermediate impulse: 20 min of 5 mN on 4 kg
  spacing_min: 40           # 20 min on / 20 min off
  arc_min: 20
  thrust_max_mn: 5.0
  mass_kg: 4.0
  isp_s: 70
  miss_max_km: 1.0

low_thrust:
  thrust_max_un: 100
  isp_s: 2300
  mass_kg: 4.0
  dv_budget_ms: 80
  tof_max_days: 150
  miss_max_km: 1.0
  ga_pop: 8
  ga_gen: 3
  seed: 20190505
  linear_direction: true
  sweep_piece_days: 1.0
  collocation_intervals: 40
  arc_mesh_share: 0.4
  ipopt_max_iter: 300
  ipopt_tol: 1.0e-9
  collocation_accept_over_guess_ms: 0.1   # retry the collocation when its validated dV exceeds the guess by more
  n_batches: 2

navigation:
  # autonomous navigation and guidance Monte Carlo (02); reference trajectories: impulsive/ephemeris.parquet
  bodies: [mercury, venus, earth, moon, mars, jupiter, saturn, uranus, neptune]   # navigation model (Eq. 1)
  gr: true
  grid_min: 30                  # STM grid of the reference trajectories
  n_batches: 2
  dv_max_analysed_ms: 75        # analysed asteroids: nominal dV <= this (>= 5 m/s left for TCMs)
  dv_budget_ms: 80
  min_visible_h: 6              # detected more than this before the flyby
  vlim: 11                      # star-tracker limiting magnitude (baseline)
  runs: 300
  seed: 20200703
  strategies: [two_tcm, one_tcm, no_tcm, no_relnav, tcm1_threshold, tcm1_prescheduled]
  initial_pos_3sigma_km: 30
  initial_vel_3sigma_kms: 3.0e-4
  pointing_knowledge_deg: 0.01  # all angles 3-sigma (02 Table 2)
  pointing_accuracy_deg: 0.1
  centroiding_deg: 0.01
  sun_sensor_deg: 1.0
  dv_magnitude_pct: 1.0
  thruster_direction_deg: 0.1
  phase1_start_h: 24
  phase1_every_h: 6
  phase1_end_before_detection_h: 24
  phase2_every_min: 30
  planet_sun_exclusion_deg: 40
  tcm1_every_days: 5
  tcm2_every_h: 12
  tcm2_last_before_flyby_h: 1
  nav_cutoff_before_tcm_min: 15
  tcm1_threshold_km: 5000       # tcm1_threshold strategy
  tcm1_prescheduled_days: 20    # tcm1_prescheduled strategy: days before detection
  doppler_range_sigma_km: 1.0e-3
  doppler_rate_sigma_kms: 1.0e-7
  accurate_km: 100              # accurate flyby: B-plane 3-sigma semi-major axis below this
  large_apriori_km: 1000
  max_over_budget_share: 0.01    # an accurate case also keeps 99 % of its runs within the dV budget
  ground:
    search_days: 400
    v_max: 22
    min_elongation_deg: 50
    n_obs: 10
    sigma_3sigma_arcsec: 0.388
  scenarios:
    runs: 100
    vlim: [7, 9, 11, 13, 15]
    dv_budget_ms: [90, 100]
    doppler_days: 30
