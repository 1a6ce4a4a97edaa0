# neoflyby configuration. Units are in the key names. Validated at start-up
# against workflow/neoflyby/data/config.schema.json (unknown keys are errors).

data:
  # MPC orbit catalogue (MPCORB fixed-column format); read, never copied.
  catalog_path: ../shared/data/mpc/NEA_epoch2019-07-02.txt

resources:
  parallel_threads: 1       # threads of the reach screen and the tours census; 1 on 2 cores (a 2-thread job waits for both cores to be free)
  background_threads: 1     # threads of the parallel rules off it (LIDAR, mass Monte Carlo, mass fits): the other core stays with the chain

memo:
  enabled: true             # reuse design, refinement and navigation rows across runs (neoflyby.rowmemo)
  dir: resources/rowmemo    # content-addressed entries; deleting the folder only costs recomputation

ingest:
  source: snapshot          # snapshot (offline files) | live (CNEOS, SBDB, Horizons, NEODyS, MPC)
  cache_dir: resources/cache
  n_batches: 8              # shards of the catalogue / target list (parallel jobs)
  timeout_s: 60             # live services only
  retries: 2                # live services: further attempts after a failure (doubling pause from 1 s)

catalog:
  max_bad_fraction: 0.01    # more malformed records than this share stops the run
  select: []                # designations/names/numbers to keep; empty = whole catalogue
  stride: 1                 # keep every k-th record (after select), for cost-versus-size runs
  sbdb_objects: []          # named targets (neoflyby target): their JPL SBDB solutions are the catalogue
  sbdb_answer_files: []     # recorded SBDB answers of those objects (offline), read instead of the service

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
  source: modelled          # modelled (offline model) | sbdb | neocc | neodys (service covariance, mapped to the encounter)
  fallback_modelled: false  # a service answer without covariance gets the modelled one (else: an error)
  n_sim_obs: 120
  min_elongation_deg: 60
  default_rms_arcsec: 0.5
  prior_sigma_pos_au: 0.1
  prior_sigma_vel_kms: 1.0

spacecraft:
  # each spacecraft once; refine.*, low_thrust.*, tours.reference_tour.* and tours.approach.reach.* take their
  # mass, thrust and Isp from here (derived keys: see config/README.md), cr3bp.mu from the DE421 GMs
  cubesat:                  # the L1/L2 CubeSat of studies 01 and 02
    mass_kg: 4.0
    high_thrust:            # intermediate and quasi-impulsive models
      thrust_mn: 5.0
      isp_s: 70
    low_thrust:             # electrospray (Busek BET-100 class), 01 section 5
      thrust_un: 100
      isp_s: 2300
  tour:                     # the tour spacecraft of study 03
    mass_kg: 24
    thrust_1au_mn: 3.0      # RIT-uX class; thrust scales with 1/r^2
    isp_s: 3000

cr3bp:
  length_unit_km: 149597870.7   # CR3BP length unit: the Sun-EMB distance (1 au)

halo:
  lpoints: [L1, L2]
  family: northern          # departures and manifolds use this family; both are in halo.parquet
  extents_km: [500000, 1500000, 800000]   # x, y, z ranges; matched in the least-squares sense
  n_samples: 2001           # dense samples over one period

departures:
  n_points: 9               # equally spaced in time over one period

manifolds:
  dv_ms: [80]               # impulse(s) along the unstable direction; add smaller ones for a tube
  duration_days: 150
  sample_days: 0.25

prune:
  threshold_au: 0.02        # keep (asteroid, L-point, departure point) within this of a manifold
  moid_grid: 96             # grid points of the MOID search (per revolution of orbit 1)

impulsive:
  dv_max_ms: 80             # budget and TOF limit: filters over the search rows (rules impulsive_cr3bp, impulsive_ephemeris)
  tof_max_days: 150
  search_dv_ceiling_ms: 100 # the searches reach these, so any budget / limit below them is a filter (studies: 60-100 m/s, 100-150 d)
  search_tof_ceiling_days: 150
  tof_levels_days: [100, 110, 120, 130, 140]   # the CR3BP search also keeps its cheapest design within each of these TOFs
  miss_max_km: 1.0          # a feasible row's re-propagated miss must be below this
  ga_pop_size: 20           # NSGA-II over (t_dv2, |dv1|, |dv2|)
  ga_n_gen: 10
  one_impulse_step_ms: 2.0  # scan step of the one-impulse minimum (then bisection)
  polish: true              # SLSQP on the continuous problem from the best solutions
  polish_basins: 8          # polish starts: the cheapest GA solution of each of this many (TOF, epoch) basins
  polish_tilt_rad: 0.2      # and, where a solution exists, one-impulse minima from 4 directions tilted this much
  grid_directions: 100      # and one-impulse corrections from the impulses of a grid (directions x magnitudes)
  grid_magnitudes_ms: [5, 10, 20, 40, 70, 100]   # whose trajectories pass closest to the track
  grid_best: 16             # (8 before 2026-12-24: 2010 XC15 L1 dep 5 of the design reference, 12.47 m/s at 150 d, was
                            # missed; 16 finds 4.91 m/s; +9 % CPU of the stage on 30 sampled candidates, none changed)
  seed: 20190101            # per-candidate seeds derive from this and the candidate key
  n_batches: 8
  reach:                    # reachable-set screen before the search (neoflyby.impulsive.reach)
    enabled: true             # false: no reach clouds, nothing screened (neoflyby target)
    screen: true
    n_traj: 4000              # sampled trajectories per departure point
    n_check: 1000             # independent trajectories that measure the cloud's gap
    n_t: 301                  # samples per trajectory over the TOF limit
    factor: 1.5               # screen when the track is more than this many gaps from the cloud (design reference: every
                              # reference design up to 100 m/s and 150 d lies within 0.6 gaps; 3.0 before 2026-12-24)

ephemeris_model:
  # design bodies of the ephemeris model (Sun is the central body), DE421
  bodies: [emb, mars, jupiter, saturn]
  gr: false
  ga_pop_size: 12
  ga_n_gen: 5
  encounter_reselect_iters: 4  # corrector iterations that reset TOF to the closest simultaneous approach (0: start at tof_max)
  warm_start: true          # continue the CR3BP solution (polish from its mapped impulses, else a mid-course re-targeting);
                            # the GA search only where both fail (design reference, 2026-12-24: recall 100 % on 103 problems
                            # at 2.7 s each; the GA alone 89.9 %, one pair lost, at 7.0 s)
  polish_tilt_rad: 0.0      # tilted one-impulse polish starts (impulsive.polish_tilt_rad): off, about 2x the stage in n-body

refine:
  # spacecraft.cubesat.high_thrust; the intermediate impulse cap is one arc of it (derived)
  spacing_min: 40           # 20 min on / 20 min off
  arc_min: 20
  miss_max_km: 1.0

low_thrust:
  # spacecraft.cubesat.low_thrust (01 section 5)
  dv_budget_ms: 80          # propellant budget: a filter over the rows (feasible when the validated dV <= it)
  search_dv_ceiling_ms: 80  # the search flies down to m_dry = m0 exp(-dV / (Isp g0)) of this dV (>= the budget)
  tof_max_days: 150
  miss_max_km: 1.0
  ga_pop: 16                # NSGA-II over (arc-1 duration, arc-2 duration, arc-2 start)
  ga_gen: 16                # ... generations of the ephemeris-model guess (an overlay changing both models sets both keys);
                            # 8 fails the design reference's bar there too (tests/benchmarks/lt_ga_budget.py --model ephemeris)
  ga_gen_cr3bp: 16          # ... of the CR3BP guess: 8 fails the design reference's bar (tests/benchmarks/lt_ga_budget.py)
  seed: 20190505            # per-candidate seeds derive from this and the candidate key
  linear_direction: true    # retry with linearly varying directions when fixed directions fail
  linear_exit_gen: 8        # ... which stops after 8 generations without a feasible individual (0: never); the latest
                            # first feasible generation of a linear guess in the full run at 83c08cb was 6 (tests/benchmarks/lt_linear_exit.py)
  sweep_piece_days: 1.0     # linear-direction arcs are flown as constant pieces of at most this
  corrector_stall_iters: 8  # the guess's corrector gives up after 8 iterations without a new smallest miss (0: off)
  collocation_intervals: 100  # Hermite-Simpson intervals over the flight
  arc_mesh_share: 0.4       # share of the intervals placed on the guess's thrust arcs
  ipopt_max_iter: 500
  ipopt_tol: 1.0e-9
  collocation_accept_over_guess_ms: 0.1   # retry the collocation when its validated dV exceeds the guess by more
  n_batches: 8              # shards per model, rows interleaved in key order (neoflyby.sharding.batch_interleaved)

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
  runs: 10000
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
  tcm2_first_at_detection: false   # first TCM2 candidate one spacing after detection (true: detection itself too)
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
    search_days: 4400             # window before departure, and never before the catalogue's last observation
    v_max: 22
    min_elongation_deg: 50
    n_obs: 10
    sigma_3sigma_arcsec: 0.388
  scenarios:
    runs: 1000
    vlim: [7, 9, 11, 13, 15]
    dv_budget_ms: [90, 100]
    doppler_days: 30
    thruster_pct: [5]             # a 5 % (3-sigma) thruster instead of dv_magnitude_pct's 1 % (02 Table 2)
    thruster_dv_budget_ms: [80, 90, 100, 110, 120]   # ... at each of these budgets (m/s)

tours:
  # multi-asteroid tours of a spacecraft pair (03, NEACORE); the whole catalogue, not catalog.select
  catalog_stride: 1             # every k-th catalogue record (1 = all)
  diameter_max_m: 500           # the census population: D < this (D from H, targets.albedo_default)
  initial_orbits:
    r_min_au: 0.8
    r_max_au: 1.2
    r_step_au: 0.05             # rp, ra grid (rp <= ra)
    argp_step_deg: 5            # argument of perihelion grid (non-circular orbits)
    moid_max_au: 0.01
    moid_grid: 96               # MOID grid points (the pruning stage's MOID code)
    n_top_pairs: 4              # the most populated (rp, ra) pairs go on to the sequence search
  sequences:
    start_utc: "2023-01-01"     # first start date on the initial orbit
    n_dates: 24
    date_step_days: 15
    m0_step_deg: 1              # initial mean anomaly grid
    argp_per_pair: 1            # most populated IOs per top (rp, ra) pair
    phasing_max_au: 0.01
    dv_max_kms: 2.0
    vflyby_max_kms: 10.0
    diameter_min_m: 50          # asteroids below this are left out before the search
    large_min_m: 150
    n_large_min: 1              # a kept sequence has at least this many asteroids above large_min_m
    leg_min_days: 5
    leg_max_days: 400
    first_leg_days: 180         # the spacecraft leaves the IO this long before the first flyby
    tour_max_days: 1095
    max_revs: 1                 # Lambert revolutions tried per leg
    beam_width: 100
    keep_per_n: 20              # sequences kept per start date and number of asteroids
    lambert_check_km: 1.0       # re-propagated Lambert legs must end within this of the target
  reference_tour:
    transfer_days_min: 180       # Earth (C3 = 0) -> initial orbit transfer durations scanned with a Lambert proxy
    transfer_days_max: 730
    transfer_step_days: 5
    transfers_per_sequence: 2    # the cheapest durations of each candidate go to the optimiser
    proxy_max_share: 0.8         # skip transfers whose proxy dV exceeds this share of T/m x duration
    interval_days: 3            # collocation interval (about)
    ipopt_max_iter: 1500
    ipopt_tol: 1.0e-8
    arc_throttle: 0.05          # a node is on a thrust arc above this throttle
    max_candidates: 10          # best-ranked sequences tried (x transfer_days) until one converges
    members: []                 # a sequence to optimise, by its members in order; [] = the ranking
    close_km: 0.01              # controls closed on the flown trajectory to this at every junction and flyby
    validation_max_km: 1.0      # the closed flight must pass every junction and flyby within this
  approach:
    camera:
      aperture_m: 0.05
      transmission: 0.8
      qe: 0.6
      pixel_arcsec: 8.8         # 5 deg over 2048 pixels
      psf_px: 5
      read_e: 5
      dark_hz: 100
      star_count_a: 1.477       # whole-sky N(<m) = 10^(a + b m): ~5,000 to m 6, 1.8e+9 to m 21
      star_count_b: 0.370
      star_mag_max: 25
      phase_angle_deg: 90
      snr_levels: [1.5, 3]
      days_before: [1, 2, 5, 10, 15, 20, 30, 45, 60]
    reach:
      dv_high_ms: 110           # MPS-130-class TCM budget
      n_directions: 100
      days_before: [1, 2, 5, 10, 20, 30]

mass:
  # flyby mass measurement by inter-satellite ranging (03 §5)
  seed: 20201023
  lidar:
    wavelength_nm: 1064
    pulse_ps: 100
    bin_ps: 10
    eta_q: 0.25
    eta_t: 0.9
    eta_r: 0.9
    fill: 0.7
    n_px: 1024
    aperture_diam_m: 0.08
    emitter_radius_m: 0.01      # transmit aperture radius (beam waist)
    m2: 1.3
    dcr_hz: 5.0e+4
    solar_irr_w_m2_nm: 0.647
    filter_halfwidth_nm: 2.5
    fov_half_mrad: 1.0
    stray_light_pst: 1.0e-9
    albedo: 0.154
    gate_ns: 20
    slope_max_deg: 60
    isr_divergence_rad: 0.05
    response_ns: 10
    jitter_ps: 5
  ranging:
    energies_uj: [125, 250, 500, 1000, 1500]
    ranges_km: [10, 20, 40, 60, 80, 100, 125, 150]
    diameter_m: 71
    n_pulses: 100
    n_dark: 500
    threshold_sigma: 3
    p_detect_levels: [0.5, 0.85, 0.98]
  isr:
    energy_uj: 1.0
    ranges_km: [2, 10, 100]
    n_pulses: 500
  flyby:
    flyby_km: 1.0
    before_days: 1
    after_days: 5
    cadence_s: 60
    masses_kg: [1.0e+6, 1.0e+7, 1.0e+8, 1.0e+9, 1.0e+10, 1.0e+11, 1.0e+12]   # the study's 1e8-1e12, extended down to find the floor
    n_noise_runs: 5
    measurable_rel_err: 0.1     # measurable: RMS relative error over the noise runs <= this
    model_side: [eq16, noise_free]  # Eq. 16 (fresh ISR noise on the model, the study's) and the noise-free model; both reported
    fit:
      log10_min: 4
      log10_max: 16
      n_coarse: 25
      n_fine: 11
      n_refine: 3
      n_nodes: 5               # model ranges interpolated in GM through 5 propagations (0: propagate every test mass)
  sensitivity:
    masses_kg: [1.0e+8, 1.0e+9, 1.0e+10, 1.0e+11, 1.0e+12, 1.0e+13, 1.0e+14, 1.0e+15, 1.0e+16, 1.0e+17, 1.0e+18, 1.0e+19, 1.0e+20]
    n_runs: 1000
    sigma_pos_km: 5
    sigma_vel_kms: 1.0e-4
    n_grid: 400                 # density grid of the most-likely flyby distance (KDE maximum)

report:
  compare_with: ""            # a previous run's results/ or summary JSON: adds a "what changed" page (empty: none)
  compare_tolerances: ""      # its neoflyby diff tolerance file (empty: the diff defaults)

scope:
  # study 03's stages; a named-target run (neoflyby target) leaves both out
  tours: true
  mass: true
