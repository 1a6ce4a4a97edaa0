# Headline results of the three studies (../shared/methods/), as published, and how to diagnose a
# difference. Read by neoflyby.report.reproduction; "ours" is computed from the run's artifacts at report time.
# key: the computation in neoflyby.report.reproduction.MEASURES that gives our value.
- key: near_manifold_asteroids
  study: "01"
  section: "3"
  item: "asteroids within 0.02 au of the approximated unstable manifolds (L1 + L2)"
  study_value: "about 200"
  study_number: 200
  agree_within: '20 %'
  diagnosis: "results/prune/candidates.parquet (unique designations)"
- key: cr3bp_reachable_pairs
  study: "01"
  section: "6, App. 1"
  item: "(asteroid, L-point) pairs reachable in the CR3BP, dV <= 80 m/s, TOF <= 150 d"
  study_value: "41"
  study_number: 41
  agree_within: 2
  finding: >-
    Since the search to the 100-m/s ceiling (issue 32; full run f605432 against 9840f71, `python
    tests/benchmarks/design_compare.py OLD NEW`) the pipeline finds 51 pairs and 208 rows at <= 80 m/s instead of
    41 and 168, none lost: all 40 new rows (e.g. 1999 AN10 L2 dep. 3 at 8.27 m/s, 2005 WD L2 dep. 8 at 33.15)
    had been searched and declared "no converged trajectory" - with the GA box and the one-impulse scan capped
    at 80 m/s nothing converged, so the polish, which walks down to the cheap designs, had no start. The
    study's 41 may carry the same limit; this is a consistency check with the pipeline's own corrector, not an
    independent one (issue 33). Before: the count agreed; which pairs is not checked here (the study's
    Appendix 1 list is not part of shared/methods). Search completeness at ten times the GA budget (2,255 corrections per candidate: NSGA-II
    40 x 50, 200 multi-start one-impulse, 55 grid two-impulse): a seeded sample of 100 candidates the stage
    declares infeasible gave 0 feasible (miss rate 0 of 100, 95 % upper bound 3 %); all 18 Apophis candidates
    0 missed; on the 16 + 20 rows feasible in both, the wide search was cheaper by more than 1 m/s in 3
    (Apophis L2 dep. 2: 0.51 against 50.55 m/s; Apophis L2 dep. 5: 5.55 / 8.07; 1997 XF11 L1 dep. 3: 0.24 /
    9.37). Fixed in the stage: polish starts from every basin the GA reached (impulsive.polish_basins) and,
    where a solution exists, from tilted one-impulse starts (impulsive.polish_tilt_rad) reach 0.51, 5.55 and
    0.24 m/s on those rows. Full CR3BP stage rerun with them: 169 of 1,765 rows feasible as before (none
    lost, none gained), 41 pairs; 7 rows cheaper by more than 0.01 m/s (the three above, 1998 ST27 L2 dep. 0
    39.41 -> 31.69, 2001 WN5 L2 dep. 1 32.69 -> 29.12 and dep. 2 13.24 -> 12.96, 2009 XO L2 dep. 4 45.13
    -> 43.56), one dearer (2015 DG200 L1 dep. 1 73.33 -> 74.64: the exact DE421 mu, 4e-9 relative, sends its
    GA another way; the single-start search gives 74.64 too). An earlier 4x search also found 2001 WN5 L1
    dep. 1 at 4.0 against 23.6 m/s, which neither the 10x search nor the new starts reach.
  diagnosis: "python -m neoflyby.diagnostics.search_completeness --results results --sample 100 --budget 10 --feasible 20 --asteroids '(99942) Apophis'"
- key: ephemeris_survival
  study: "01"
  section: "4.1, 6.2"
  item: "share of CR3BP-feasible rows with an impulsive ephemeris-model solution"
  study_value: "about 95 %"
  study_number: 95
  agree_within: 5
  finding: >-
    Fixed: the fixed-epoch corrector started every correction at TOF = 150 d, i.e. at the asteroid's position
    150 - TOF_CR3BP days after the encounter (or past the end of the +-120-day track), and Newton could not slide
    back; survival rose with TOF (0 of 40 rows with TOF <= 100 d). With the TOF re-selected at the closest
    simultaneous approach (ephemeris_model.encounter_reselect_iters) survival is flat in TOF; the diagnosis
    reruns the stage's design both ways on short-TOF rows.
  diagnosis: "python -m neoflyby.diagnostics.ephemeris_survival --results results"
- key: ephemeris_dv_within_15
  study: "01"
  section: "6.2"
  item: "ephemeris dV within +-15 m/s of the CR3BP dV (share of survivors)"
  study_value: "about 80 %"
  study_number: 80
  agree_within: 10
  finding: >-
    Differs in the direction of closer agreement: 92 % of the 157 surviving rows are within +-15 m/s of their
    CR3BP dV (median |difference| 4.6 m/s) against the study's about 80 %. Not diagnosed further: the per-row
    differences are in results/impulsive/ephemeris.parquet beside results/impulsive/cr3bp.parquet; the study's
    search (its GA settings and DE403) is not described in enough detail to rerun it.
  diagnosis: "python -m neoflyby.diagnostics.ephemeris_survival --results results"
- key: ephemeris_tof_within_02
  study: "01"
  section: "6.2"
  item: "ephemeris TOF within +-0.2 d of the CR3BP TOF (share of survivors)"
  study_value: "TOF within +-0.2 d"
  diagnosis: "python -m neoflyby.diagnostics.ephemeris_survival --results results"
- key: quasi_vs_impulsive_cr3bp
  study: "01"
  section: "4.2, 6.3"
  item: "quasi-impulsive dV minus impulsive dV, CR3BP (max |difference|)"
  study_value: "within 3 m/s"
  finding: >-
    Agrees: all 168 CR3BP rows with a quasi-impulsive design are within 3 m/s of the impulsive one (max 2.62 m/s,
    median +0.16 m/s). A run before the basin polish had one outlier the other way round (Apophis L2 departure
    point 2: quasi-impulsive 5.05 m/s against an impulsive 50.55 m/s, the impulsive search's minimum not global
    there); the polish starts now find 0.51 m/s for that row (see the reachable-pairs row).
  diagnosis: "results/refine/comparisons.csv; python -m neoflyby.diagnostics.search_completeness --results results --feasible 10"
- key: quasi_vs_impulsive_ephemeris
  study: "01"
  section: "4.2, 6.3"
  item: "quasi-impulsive dV minus impulsive dV, ephemeris model (max |difference|)"
  study_value: "within 4 m/s"
  finding: >-
    Agrees: all 157 ephemeris-model rows (after the corrector fix) have a feasible quasi-impulsive design
    within 4 m/s of the impulsive one (max 2.93 m/s, 2018 CC14 from L1; median +0.16 m/s).
  diagnosis: "results/refine/comparisons.csv"
- key: lt_optimal_vs_impulsive_cr3bp
  study: "01"
  section: "5, 6.4"
  item: "optimal low-thrust dV minus impulsive dV, CR3BP (p5 .. p95, m/s)"
  study_value: "-20 .. +15 m/s"
  finding: >-
    143 of 169 CR3BP rows have a validated optimal low-thrust flyby; its dV minus the impulsive dV has median
    +3.32 m/s, 5-95 % +0.09 .. +22.2 m/s, range -4.7 .. +33.5 m/s; 86.7 % lie inside the study's -20 .. +15. Why
    the rest differ: see the ephemeris row (the same pattern: every row below 20 m/s impulsive is solved and
    within +15; the 19 above +15 are 20-60 m/s impulsive rows, the 26 without a design 37-77 m/s).
  diagnosis: "python -m neoflyby.diagnostics.low_thrust_gap --results results"
- key: lt_optimal_vs_impulsive_ephemeris
  study: "01"
  section: "5, 6.4"
  item: "optimal low-thrust dV minus impulsive dV, ephemeris model (p5 .. p95, m/s)"
  study_value: "+-15 m/s"
  finding: >-
    129 of the 157 ephemeris-model rows have a validated optimal low-thrust flyby; its dV minus the impulsive dV
    has median +3.22 m/s, 5-95 % -0.09 .. +19.8 m/s, range -6.6 .. +31.0 m/s; 86.8 % within +-15 m/s. The excess
    over impulsive grows with the impulsive dV (median +0.46 m/s below 20 m/s, +6.55 for 20-40, +10.27 for 40-50
    m/s): the 100 uN thruster spreads the manoeuvre over weeks where the impulse acts at one point, and with 80
    m/s of propellant that excess leaves no design for 28 rows, all 45.8-76.0 m/s impulsive (every row below 40
    m/s has one). The 17 rows above +15 m/s are all 20-60 m/s impulsive. The thrust-limited reach (T/m0 x TOF) is
    not what limits: 122 of the 129 solved rows need less than a quarter of it. The study's +-15 m/s holds for 87
    % of the solved rows; it does not say how many of its rows had no low-thrust solution.
  diagnosis: "python -m neoflyby.diagnostics.low_thrust_gap --results results"
- key: lt_suboptimal_over_optimal
  study: "01"
  section: "5, 6.4"
  item: "suboptimal minus optimal low-thrust dV (share below 10 m/s, both models)"
  study_value: "generally less than 10 m/s"
  finding: >-
    Agrees: 98.5 % of the 272 optimal low-thrust rows of both models are within 10 m/s of their suboptimal guess
    (CR3BP 99.3 %, median 0.05 m/s; ephemeris 97.7 %, median 0.59 m/s; largest 18.7 m/s).
  diagnosis: "results/refine/low_thrust_*.parquet"
- key: nav_cases_analysed
  study: "02"
  section: "4"
  item: "(asteroid, L-point) cases analysed (nominal dV <= 75 m/s, visible > 6 h before the flyby at V_lim 11)"
  study_value: "25"
  study_number: 25
  agree_within: 2
  finding: >-
    Upstream, not the visibility model. With the ephemeris-model fix 39 (asteroid, L-point) cases have a
    nominal dV <= 75 m/s; 20 of them (18 asteroids) see their asteroid at V <= 11 more than 6 h before the
    flyby. Visibility per case (hours at V <= V_lim, H-G phase function from the spacecraft, the 6 h
    criterion) is printed by the diagnosis; the study's cases come from its own 2019-2030 trajectory set
    (ref. 32, DE403), whose departure epochs and asteroid list are not in the methods, so the set of
    analysed asteroids cannot be matched one to one.
  diagnosis: "python -m neoflyby.diagnostics.navigation_cases --results results"
- key: nav_accurate_two_tcm
  study: "02"
  section: "5"
  item: "accurate flybys with the two-TCM strategy (B-plane 3-sigma semi-major axis < 100 km); budget-respecting in brackets"
  study_value: "11"
  study_number: 11
  agree_within: 2
  finding: >-
    Budget set by geometry, not by bookkeeping. The TCM budget is 80 m/s - nominal dV1 - dV2 - retargeting
    and each TCM gets the dV it needs (the study's rule); by the study's criterion alone (3-sigma < 100 km)
    14 (asteroid, L-point) pairs are accurate, 5 with 99 % of their runs within budget. The diagnosis shows
    why: in 32 of 38 visible cases cancelling the 3-sigma B-plane deviation at the first TCM2 candidate
    needs more than the remaining budget (the spacecraft's uncorrected deviation is 600-65,000 km: the
    30 km / 30 cm/s initial error grows along the unstable direction of the departure), and TCM1 cannot
    remove it because deep-space navigation knows that deviation only 1.0-12.7 times better than its a
    priori (median 2.8 observing mostly Mercury/Venus/Mars, 1.8 observing the outer planets, ~40,000 km per
    angle at 5 au). Those 32 cases overspend in a median 89 % of their runs whatever the TCM timing; the 6
    that fit overspend in none.
  diagnosis: "python -m neoflyby.diagnostics.navigation_cases --results results"
- key: nav_two_vs_one_tcm
  study: "02"
  section: "5"
  item: "one-TCM over two-TCM B-plane 3-sigma semi-major axis (median ratio over visible cases)"
  study_value: "about an order of magnitude"
  study_number: 10
  agree_within: '50 %'
  finding: >-
    Differs, explained by the weak deep-space navigation. TCM1 can only correct what the estimator knows
    (deep-space knowledge 1.8-2.8 times its a priori in the median case), so the two-TCM strategy helps
    where TCM2 must fire at once: ratio median 1.54 (up to 9.15) for asteroids visible 6-24 h, 1.23 for
    24-48 h, 1.40 beyond 48 h, where a single late TCM2 is cheap anyway. An order of magnitude needs
    deep-space knowledge of "thousands of km" (the study's words), i.e. an order of magnitude better than
    the planets seen from these trajectories give at the study's 0.01 deg pointing and centroiding.
  diagnosis: "python -m neoflyby.diagnostics.navigation_cases --results results"
- key: nav_scenario_vlim7
  study: "02"
  section: "5.3"
  item: "accurate flybys at V_lim 7 (3-sigma criterion; budget-respecting in brackets)"
  study_value: "3"
  study_number: 3
  agree_within: 1
  finding: >-
    Differs: 7 by the 3-sigma criterion against the study's 3, none of them within budget. A fainter limit detects
    later, so TCM2 must fire closer to the flyby and correct more; the cause of the overspend is the one of the
    two-TCM row (deviation along the departure's unstable direction, weak deep-space knowledge). The 3-sigma count
    above the study's is not diagnosed further.
  diagnosis: "results/navigation/scenarios.parquet"
- key: nav_scenario_vlim15
  study: "02"
  section: "5.3"
  item: "accurate flybys at V_lim 15 (3-sigma criterion; budget-respecting in brackets)"
  study_value: "19"
  study_number: 19
  agree_within: 2
  diagnosis: "results/navigation/scenarios.parquet"
- key: nav_scenario_dv90
  study: "02"
  section: "5.3"
  item: "accurate flybys with a 90 m/s budget (3-sigma criterion; budget-respecting in brackets)"
  study_value: "15"
  study_number: 15
  agree_within: 2
  diagnosis: "results/navigation/scenarios.parquet"
- key: nav_scenario_dv100
  study: "02"
  section: "5.3"
  item: "accurate flybys with a 100 m/s budget (3-sigma criterion; budget-respecting in brackets)"
  study_value: "15"
  study_number: 15
  agree_within: 2
  diagnosis: "results/navigation/scenarios.parquet"
- key: nav_scenario_doppler
  study: "02"
  section: "5.3"
  item: "accurate flybys with monthly two-way ranging (3-sigma criterion; budget-respecting in brackets)"
  study_value: "20"
  study_number: 20
  agree_within: 2
  finding: >-
    Differs: 15 by the 3-sigma criterion (11 within budget) against the study's 20. Monthly two-way ranging is the
    scenario that most improves the budget-respecting count (11 against 5 at the baseline), as expected from the
    two-TCM row's diagnosis (TCM1 is limited by what deep-space navigation knows); the remaining gap to 20 is not
    diagnosed further.
  diagnosis: "results/navigation/scenarios.parquet"
- key: ground_short_arc
  study: "02"
  section: "3.4, 5"
  item: "ground campaign before departure on short-arc asteroids: a priori -> post-campaign 3-sigma at the flyby"
  study_value: "from above 10,000 km to below 1,000 km (2017 XC62, 2014 HK129, 2018 CC14)"
  finding: >-
    Partly fixed. The campaign searched only 400 days before departure and missed asteroids whose last bright
    apparition came earlier: it now searches every night from the catalogue's date (and after its last
    observation) up to departure - on the 2019 catalogue 25 instead of 19 of 41 analysed cases are observable (9 gain a campaign, 3 that left in 2019 lose one that lay in the past),
    2018 CC14 (L1, 2023 flyby) goes from 1,074,616 km to 23 km (3-sigma) in the current run. 2017 XC62 and 2014 HK129 stay unobservable: with V <= 22
    and elongation >= 50 deg they are first observable 96 and 67 days before their Earth approach, after the
    departure of every trajectory found (TOF 145-155 d); the study's campaign for them implies a later departure.
  diagnosis: "python -m neoflyby.diagnostics.ground_visibility --results results"
- key: tour_max_length_filtered
  study: "03"
  section: "3.2"
  item: "largest number of asteroids in one tour with the size filters (D > 50 m, at least one > 150 m), 2023 start dates"
  study_value: "5 (June 30 and October 15, 2023; 3-4 typical)"
  study_number: 5
  agree_within: 0
  finding: >-
    Agrees: the pipeline's default search applies these filters (tours.sequences.diameter_min_m, large_min_m,
    n_large_min) over 24 start dates from 2023-01-01; its longest tours have 5 asteroids, as the study's.
  diagnosis: "results/tours/sequences.parquet"
- key: tour_max_length
  study: "03"
  section: "3.3"
  item: "largest number of asteroids in one tour (dV < 2 km/s, flybys < 10 km/s), no size limit, over seven years"
  study_value: "up to 15 (3-5 typical)"
  # no study_number: the run's own search applies the size filters (previous row); the unfiltered 7-year
  # figure comes from the diagnosis, so this row is read against its finding
  finding: >-
    Explained: the study's 15 is its unfiltered search ("no limitations on the size of the NEO", "a mission
    lifetime of over seven years", section 3); with the size filters the pipeline applies by default (D > 50 m,
    at least one member > 150 m, section 3.2) and a 3-year tour the study's longest in 2023 is 5, as here.
    The stage's own search on the 2019 catalogue, most populated IO (rp 1.00, ra 1.05 au, argp 110 deg), 4
    start dates x 360 M0: configured longest 4 (1,006 asteroids searched); D < 500 m only and 7 years longest
    14 (4,470 asteroids); 10 years longest 17. On the study's IO 4 (rp 1.00, ra 1.10 au, argp 95 deg) at its
    date 2023-11-30: configured 3, unfiltered 3 years 8, unfiltered 7 years 12, and 12 again with a 10x beam,
    so the beam does not limit it; the tour lifetime does.
  diagnosis: "python -m neoflyby.diagnostics.tour_search --results results --dates 4 --only configured 'no size filter, 7 years' 'no size filter, 10 years'; ... --io 1.0 1.1 95 --start 2023-11-30 --dates 1"
- key: reference_tour_dv
  study: "03"
  section: "3.4"
  item: "reference tour dV: Earth to the initial orbit + the flybys"
  study_value: "1.56 km/s + 0.7 km/s (4 flybys)"
  finding: >-
    Compare: a different tour (5 flybys of the 2019 catalogue's best-ranked sequence, 705-day Earth transfer)
    at 3.14 km/s in all; its flyby legs' impulsive estimate is 0.71 km/s, the study's 0.7 km/s for 4. The
    collocation's controls re-flown open loop missed the initial-orbit junction by 1,611 km and the flybys
    by 3-70 km (cumulative up to 4,735 km); closed on the flown trajectory (Newton on smooth control
    corrections of at most 3e-5 of T_max, 1-2 iterations per phase) the stored controls re-fly every
    junction and flyby within 1.5 m, at 3.142 instead of 3.141 km/s.
  diagnosis: "logs/tours/reference_tour.log (closure line); results/tours/reference_tour.parquet (metadata facts)"
- key: isr_noise
  study: "03"
  section: "5.2, 5.3"
  item: "ISR single-measurement noise at the pair's separation"
  study_value: "1.13 mm"
  finding: >-
    The ISR noise is the timing jitter: the configured 5 ps jitter of the responding satellite alone gives 0.83 mm
    (bins of 5-20 ps, pulses of 50-200 ps and 0.1-10 uJ move it by at most 0.16 mm); sqrt(2) x 5 ps - the same
    clock jitter on both satellites - gives 1.16 mm, the study's 1.13 mm. The study states the jitter for the
    responding satellite only, so the pipeline keeps 5 ps.
  study_number: 1.13
  agree_within: '10 %'
  diagnosis: "python -m neoflyby.diagnostics.lidar_settings"
- key: ranging_reach
  study: "03"
  section: "5.3.1, Fig. 21"
  item: "direct ranging of the asteroid: largest range with the detection probability, highest pulse energy"
  study_value: "150 km at 1.5 mJ"
  finding: >-
    The study's reach follows from its Eq. 6 as printed, F_col = A_col / (2 pi R) with R in metres, which is not
    dimensionless: with it the model detects a 71 m target at 150 km with P_det 1.00 at 1.5 mJ; with the
    dimensionally consistent A_col / (2 pi R^2) (the pipeline's) P_det is 0.65 at 40 km and 0.11 at 150 km.
  diagnosis: "python -m neoflyby.diagnostics.lidar_settings"
- key: mass_floor_nominal
  study: "03"
  section: "5.3.2"
  item: "lowest measurable mass at a 1 km flyby (RMS relative error <= 10 %), per model side"
  study_value: "about 3e8 kg (8.93 km/s)"
  finding: >-
    Two assumptions set the floor. In the study's own geometry (1 km, 8.93 km/s, ranges every 60 s for 6 days)
    the noise-free model side measures 1e8 kg to 1.0 % (0.816 mm) / 1.6 % (1.13 mm); the study's Eq. 16 (fresh
    noise on the model) gives 5.6 % with 0.816 mm and 12.2 % with 1.13 mm, and with both the floor becomes
    3e8 kg (4.5 %), the study's value. The rows below are the run's own tour asteroids and speeds.
  diagnosis: "python -m neoflyby.diagnostics.mass_floor --masses 1e8 3e8 1e9 --runs 5"
- key: mass_floor_most_likely
  study: "03"
  section: "5.3.2"
  item: "lowest measurable mass at the most likely flyby distance, per model side"
  study_value: "about 1e9 kg (9.8 km)"
  diagnosis: "results/mass/summary.parquet"
