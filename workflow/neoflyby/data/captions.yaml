# Caption templates of the report (neoflyby.report): one per figure and table, by name.
# Placeholders are Python format fields: a configuration section by its top-level key ({manifolds[dv_ms]}),
# or a value the section builder measures from the run's artifacts (named in the builder's cap() call).
# {src} is the data source line (catalogue file and sha256, or live service and retrieval time).

reproduction: >-
  Every headline number of the three studies (../shared/methods/), the study's value, this run's value computed
  from its artifacts, and the status: <em>agrees</em> within the row's tolerance (workflow/neoflyby/data/reproduction.yaml),
  <em>differs</em>, <em>compare</em> (a range or statement to read against ours) or <em>not built</em>.
  <em>criterion</em> says how the two are compared (the study's own criterion where it states one),
  <em>finding</em> is the diagnosed cause of a difference, measured on the main configuration over the whole
  catalogue (in a smaller run its numbers are not this run's), <em>diagnosis</em> the command or artifact that
  shows it, and <em>check</em> whether that diagnosis is <em>independent</em> of the stage (shares no code with
  it), a <em>consistency</em> check (re-runs the stage's own code or model) or reads the <em>artifact</em> only.
  Status counts: {status_counts}.

data_counts: >-
  Ingest counts. Window {window[start_utc]} to {window[end_utc]}; {src}.

sigma3_histogram: >-
  A-priori 3-sigma position uncertainty at the Earth encounter for {n} target encounters (source <code>{model}</code>:
  {method}); median {median_km:.0f} km. {src}.

cad_crosscheck: >-
  Live mode: the pipeline's own close approaches (the same catalogue orbits propagated in the ingest n-body
  model) against the CNEOS close-approach table for the window and distance limit ({close_approaches[dist_max_au]}
  au): each CNEOS approach paired with the pipeline's approach of the same object nearest in time within a day.
  A large difference or a miss comes mostly from orbits that changed between the catalogue's solution and JPL's
  (short arcs); <code>python -m neoflyby.diagnostics.cad_crosscheck</code> splits them by the MPC uncertainty
  parameter. {src}.

halo: >-
  Corrected halo orbits (mu = {cr3bp[mu]}, target extents {halo[extents_km]} km, family {halo[family]}).

manifolds_xy: >-
  Halo orbits about Sun-EMB L1 and L2 (black), the {departures[n_points]} departure points per halo equally spaced in
  time over one period (orange), and the approximated unstable manifolds: an impulse of {manifolds[dv_ms]} m/s along
  the local unstable direction (the branch leaving away from Earth), then natural motion in the Sun-EMB circular
  restricted three-body problem for {manifolds[duration_days]} days. Synodic x-y plane, centred on the Earth-Moon
  barycentre, in au; mu = {cr3bp[mu]} from the DE421 GMs.

prune_counts: >-
  Candidates within {prune[threshold_au]} au of a manifold, by L-point (rows are (encounter, departure point)
  pairs). {src}.

selected_flyby: >-
  Selected flyby (cheapest feasible CR3BP solution): {designation} from {lpoint} departure point {departure_index},
  dV {dv_total_ms:.2f} m/s, TOF {tof_days:.1f} d, flyby speed {v_flyby_kms:.2f} km/s, encounter {encounter_utc};
  synodic frame centred on the EMB, re-propagated from the stored impulses. {impulsive_param}. {src}.

catalogue_per_asteroid: >-
  Reachable asteroids per L-point and model: encounter, H, dV, TOF and flyby-speed ranges, halo points.
  {impulsive_param}. {src}.

reachable_per_year: >-
  Number of distinct asteroids reachable from the L1 and L2 halo orbits per calendar (UTC) year of the encounter,
  in the CR3BP and in the ephemeris model (bodies {ephemeris_model[bodies]}; DE421): one- or two-impulse
  trajectories from any of the departure points along the halo. {impulsive_param}. {src}.

cumulative_vs_dv: >-
  Cumulative number of reachable asteroids versus the available dV (for each asteroid its cheapest trajectory over
  the departure points), per L-point, CR3BP (solid) and ephemeris model (dashed). {impulsive_param}. {src}.

cumulative_vs_tof: >-
  Cumulative number of reachable asteroids versus the maximum time of flight (for each asteroid its shortest), per
  L-point, CR3BP (solid) and ephemeris model (dashed). {impulsive_param}. {src}.

dv_difference: >-
  Distribution of dV(ephemeris) - dV(CR3BP) for the rows feasible in both models (same asteroid and departure
  point; departure epoch of the ephemeris model fixed to the CR3BP one). {impulsive_param}. {src}.

likelihood: >-
  Yearly flyby likelihood for a uniformly random halo phase, windows of 1-3 years (all start years pooled;
  per-start-year rows in the CSV of the flyby catalogue stage).

agreement: >-
  CR3BP versus ephemeris-model agreement (dV and TOF differences, m/s and days):

polar: >-
  Polar maps: angle = departure point along the halo, radius = dV; colour = TOF. {impulsive_param}.

refine_comparisons: >-
  Thrusting models compared with the impulsive flybys (01 sections 4.2 and 5), CR3BP and ephemeris model: share of
  cases computed and the distribution of the dV difference (median, 85th/90th percentile, maximum) and TOF
  difference, refined minus reference. Intermediate: impulses of at most {refine[impulse_cap_ms]} m/s every
  {refine[spacing_min]} min; quasi-impulsive: {refine[arc_min]}-min arcs of {refine[thrust_max_mn]} mN at Isp
  {refine[isp_s]} s; low thrust: {low_thrust[thrust_max_un]} uN at Isp {low_thrust[isp_s]} s, propellant for
  {low_thrust[dv_budget_ms]} m/s on {low_thrust[mass_kg]} kg, suboptimal fixed-direction arcs (GA + augmented-STM
  corrector) and CasADi/IPOPT collocation. {src}.

lt_facts: >-
  Low-thrust facts (suboptimal failures with an impulsive solution, cases recovered by linearly varying
  directions, bang-bang share, IPOPT effort):

ground_campaign: >-
  Ground-based campaign before departure: ten nightly 0.388" (3-sigma) astrometric observations in the last window
  with V <= {navigation[ground][v_max]} and elongation >= {navigation[ground][min_elongation_deg]} deg; 3-sigma
  position uncertainty at the flyby before and after. {src}.

bplane_per_strategy: >-
  B-plane 3-sigma semi-major axis (km) per analysed case and guidance strategy. {navigation_param}. {src}.

montecarlo: >-
  Monte Carlo statistics per case and strategy. {navigation_param}.

bplane_ellipses: >-
  B-plane 3-sigma error ellipses of the best-covered case (most hours of visibility) for every strategy; linear
  Monte Carlo on the navigation model's STMs. {navigation_param}. {src}.

scenario_outcomes: >-
  Accurate flybys (B-plane 3-sigma semi-major axis < {navigation[accurate_km]} km with at most
  {navigation[max_over_budget_share]} of the runs over the dV budget, two-TCM strategy,
  {navigation[scenarios][runs]} runs) per scenario: from the min-dV point, the max-dV point, both ('all'), neither,
  not visible {navigation[min_visible_h]} h before the flyby, or too large an a priori uncertainty.

io_moid_vs_argp: >-
  Asteroids (D &lt; {tours[diameter_max_m]} m) with MOID below {tours[initial_orbits][moid_max_au]} au from each
  initial orbit of the {tours[initial_orbits][n_top_pairs]} most populated (rp, ra) pairs, versus the argument of
  perihelion (i = 0). Census of {orbits} orbits x {asteroids} asteroids, {pairs_computed} MOIDs computed (the rest
  bounded above the threshold), {census_seconds} s. {src}.

io_pairs: >-
  The (rp, ra) pairs by the number of asteroids below the MOID threshold from at least one of their orbits
  (union), with the best single orbit.

sequences: >-
  Tree-search sequences per start date on the selected initial orbits: number of asteroids and total impulsive dV
  (Lambert legs, impulse after each flyby), kept when dV &lt; {tours[sequences][dv_max_kms]} km/s, every flyby
  slower than {tours[sequences][vflyby_max_kms]} km/s, and at least {tours[sequences][n_large_min]} asteroid above
  {tours[sequences][large_min_m]} m (asteroids below {tours[sequences][diameter_min_m]} m left out). Best
  {tours[sequences][keep_per_n]} per date and size; beam width {tours[sequences][beam_width]}. Lambert legs
  re-propagated: largest end-point error {lambert_err_km:.2g} km.

best_sequences: >-
  Best sequences (most asteroids, most large ones, lowest dV).

reference_tour: >-
  Low-thrust reference tour of {members}: Earth departure (C3 = 0) on {launch}, {transfer_days} days to the initial
  orbit, then the flybys; total dV {dv_total_kms:.3f} km/s ({propellant_kg:.2f} kg), {thrust_days:.0f} thrust days
  in {duration_days:.0f}. {tours[reference_tour][thrust_1au_mn]} mN at 1 au scaling with 1/r^2, Isp
  {tours[reference_tour][isp_s]} s, {tours[reference_tour][mass_kg]} kg; Hermite-Simpson collocation (CasADi/IPOPT:
  {ipopt_status}); the collocation's controls re-flown open loop miss the fixed points by {open_loop_km} km; closed
  on the flown trajectory (Newton on smooth control corrections, largest change {closure_du_max:.1e} of T_max) the
  stored controls re-fly them within {closed_m} m.

reference_candidates: >-
  Reference-tour candidates tried in order (sequence rank, transfer duration, Lambert proxy of the Earth to
  initial-orbit transfer); the first converged and validated one is the reference.

acquisition: >-
  Exposure needed to reach the acquisition SNR on approach (straight-line approach at the flyby speed, H-G
  magnitude at {tours[approach][camera][phase_angle_deg]} deg phase, U-I photon flux). Camera:
  {tours[approach][camera][aperture_m]} m aperture, QE {tours[approach][camera][qe]}, PSF over
  {tours[approach][camera][psf_px]} pixels of {tours[approach][camera][pixel_arcsec]} arcsec, read noise
  {tours[approach][camera][read_e]} e, dark {tours[approach][camera][dark_hz]} Hz/px, faint-star background
  {star_background:.3g} Hz/px (bands from m = {star_uniform_from_mag} blend into a uniform background).

reachable: >-
  Reachable-deviation ellipsoids at the flyby (smallest semi-axis) of one {tours[approach][reach][dv_high_ms]} m/s
  impulse (high thrust) and of full low thrust in a fixed direction, started n days before, against the asteroid's
  propagated 3-sigma position ellipsoid (largest semi-axis; ingest covariance model). Margin >= 1: the 3-sigma
  ellipsoid lies inside the reachable set.

isr_noise: >-
  Two-way inter-satellite ranging: single-measurement noise (standard deviation of the range error over simulated
  pulses at a static range) of the SPAD LIDAR model, with the settings it came from.

lidar_range: >-
  Direct asteroid ranging: largest grid range at which the share of detected pulses (fitted amplitude above the
  dark-run threshold, mean + {mass[ranging][threshold_sigma]} sigma of {mass[ranging][n_dark]} dark gates) is at
  least P_det, {mass[ranging][n_pulses]} pulses per point, {mass[ranging][diameter_m]} m target, slopes uniform in
  0-{mass[lidar][slope_max_deg]} deg. Ranges grid: {mass[ranging][ranges_km]} km.

mass_error: >-
  Dual-flyby mass estimation (Sun + asteroid point mass, inter-satellite ranges from {mass[flyby][before_days]} day
  before to {mass[flyby][after_days]} days after the flyby every {mass[flyby][cadence_s]} s with the LIDAR model's
  noise, grid then finer grids on the test mass): RMS relative error over the noise runs, at the nominal distance
  and at the most likely distance of the initial-condition Monte Carlo; circles: Eq. 16 (fresh ISR noise on the
  model side of every cost evaluation, the study's), crosses: noise-free model side. {criterion}.

lowest_measurable_mass: >-
  Lowest measurable mass per asteroid and case ({criterion}).

flyby_distance_sensitivity: >-
  True flyby distance under identical initial-condition errors on both spacecraft ({mass[sensitivity][sigma_pos_km]}
  km, {sigma_vel_cms:.0f} cm/s per component, 1 sigma, {mass[sensitivity][n_runs]} runs per mass): most likely value
  (maximum of the kernel density estimate), median and 5-95 %.
