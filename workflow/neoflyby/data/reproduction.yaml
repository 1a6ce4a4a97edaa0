# Headline results of the three studies (../shared/methods/), as published, and how to diagnose a
# difference. Read by neoflyby.report.reproduction; "ours" is computed from the run's artifacts at report time.
# key: the computation in neoflyby.report.reproduction.MEASURES that gives our value.
- key: near_manifold_asteroids
  study: "01"
  section: "3"
  item: "asteroids within 0.02 au of the approximated unstable manifolds (L1 + L2)"
  criterion: "count of distinct asteroids in the candidate set; agrees within 20 % (the study says 'about')"
  check: artifact
  study_value: "about 200"
  study_number: 200
  agree_within: '20 %'
  diagnosis: "results/prune/candidates.parquet (unique designations)"
- key: cr3bp_reachable_pairs
  study: "01"
  section: "6, App. 1"
  item: "(asteroid, L-point) pairs reachable in the CR3BP, dV <= 80 m/s, TOF <= 150 d"
  criterion: "count of (asteroid, L-point) pairs with a feasible CR3BP row (dV <= 80 m/s, TOF <= 150 d); agrees within 2. The count only: which pairs is a separate question (finding)"
  check: independent
  study_value: "41"
  study_number: 41
  agree_within: 2
  finding: >-
    Differs in count, and the set is now closer to the study's. Since the search to the 100-m/s ceiling (issue 32)
    run4 (62c7dc7) found 51 pairs and 208 rows at <= 80 m/s against the study's 41. Against the study's Appendix 1
    list (issue 33; not in shared/methods) 34 of its 41 pairs were found and 7 not. An independent search
    (neoflyby.diagnostics.independent_search: its own CR3BP, scipy DOP853, a grid of impulses, an SQP; every
    solution flown back through the stage's own propagation and track, miss < 0.001 km) found single-impulse flybys
    the stage had declared infeasible, e.g. 2010 XC15 L1 departure 6 at 7.12 m/s and 7 at 12.04 (the study: about
    12), 1999 AN10 L1 from 2.42 m/s: the stage started every correction along the unstable direction and never
    reached those families. Fixed in the stage (impulsive.grid_directions: one-impulse corrections from the 8 of 600
    grid impulses whose trajectories pass closest to the track). The CR3BP stage rerun on the whole catalogue with
    it (9819992): 258 rows and 62 pairs at <= 80 m/s, none lost, 3 rows cheaper (by up to 56.4 m/s), none dearer; of
    the study's 7 missing pairs 2010 XC15 L1 (5 rows, from 7.12 m/s), 1999 AN10 L1 (8 rows, from 5.92), 2015 BK509
    L2 (39.62) and 2012 EY11 L2 (from 61.47) are found, 2005 WD L2 was already (33.15). Of the last two missing
    pairs, 2004 UE L2 is a two-impulse flyby: an independent two-impulse search
    (neoflyby.diagnostics.independent_two_impulse: its own CR3BP, scipy DOP853, mid-course re-targeting of its
    closest grid trajectories, scipy SLSQP; no stage code) finds departure 1 at 67.38 m/s and departure 2 at
    80.88 (departures 0 and 3 nothing within 100 m/s). 2011 LJ19 L2 departure 3 is in effect one impulse
    (87.17 + 0.00 m/s) at 87.18, the stage's own figure, above 80 m/s; departure 2 has nothing within 100.
    With the stage's mid-course starts from its grid trajectories (impulsive.search.grid_midcourse) the full
    run at 5fe0601 finds 2004 UE L2 1 at the same 67.38 m/s: 288 rows and 67 pairs at <= 80 m/s, 40 of the study's 41 pairs (2011
    LJ19 L2 only above 80 m/s) and 27 more: the study's count is below what its stated model and limits
    admit. On its 225 candidates (the 63 of the 7 pairs, 62 of 5 feasible
    asteroids, 100 seeded infeasible ones) the independent search finds 52 single-impulse rows, 7 of them in the
    infeasible sample; the stage without the grid starts had 20 of the 52, with 8 grid starts 49; the three it still
    missed then (1999 AN10 L1 dep. 5 at 2.42 m/s, 2005 WD L2 dep. 0 at 72.87, 2005 RX3 L1 dep. 5 at 75.35) and
    1999 AN10 L1 dep. 1 (62.68 where the independent search has 6.76) are found at the independent search's dV
    by the full run at 5fe0601, with 16 grid starts and the mid-course starts. The independent two-impulse search
    found 2011 LJ19 L2 departure 4 at 98.94 m/s where that run had nothing below 100: its mid-course
    re-targetings were all dearer than the ceiling and dropped before a polish. With them as polish starts
    (ab05a5f) the full run from empty finds it at 98.94, 19 rows more up to the ceiling (330 -> 349) and 2005 LW3
    L2 departure 0 at 11.69 m/s (99.41 before): 289 rows and still 67 pairs at <= 80 m/s. The independent
    two-impulse search agrees on 2015 DG200 L1 departure 0 (70.50) but finds nothing within 100 m/s for LW3 (closest
    108.4; its mid-course fractions are 0.3, 0.5, 0.7 and the stage's design puts dv2 at 0.78 of the flight); flown
    through the independent module's own model and track (--fly), the stage's LW3 design (7.48 + 4.21 m/s at
    117.3 d, 150 d) meets the asteroid within 0.001 km, so it exists in a model sharing no code with the stage.
    The last of the 7 pairs, 2011 LJ19 L2, under the study's other assumptions (the stage on the asteroid alone,
    up to the CR3BP search; its designs within 80 m/s flown by the independent module (--fly) meet the asteroid within
    0.001 km): with the reach screen off the same two
    rows (87.18, 98.94: the screen hides nothing); with 36 departure points instead of 9, departure 11 of 36
    (between the 9-point departures 2 and 3) at 77.19 m/s (74.95 + 2.24, 150 d; the independent search: 77.19),
    within 80; with a larger halo (the family's nearest to 1.5x the default extents, 625,000 x 1,903,000 x
    1,351,000 km) departure 4 at 47.36 (independent: 47.36), 5 at 64.88 and 3 at 71.47 m/s; with a smaller one (the
    family's nearest to half the extents, 440,000 x 1,393,000 x 320,000 km) nothing within 100 m/s; twice the
    extents are not reached by the family's continuation in z0 and are now refused by the halo stage (they had
    given a one-year heliocentric orbit). So the departure-point sampling or the halo size admits LJ19 L2 within
    80 m/s, the study's model at its stated 9 points and halo does not. The 'ours' column is computed from the run
    the report is built on.
  diagnosis: "python -m neoflyby.diagnostics.independent_search --results results --out search.csv; python -m neoflyby.diagnostics.independent_two_impulse --results results --rows '2004 UE:L2:1' '2004 UE:L2:2' '2011 LJ19:L2:3'; python -m neoflyby.diagnostics.independent_two_impulse --results results --fly '2005 LW3:L2:0'; python -m neoflyby.diagnostics.search_completeness --results results --sample 100 --budget 10 (consistency); the LJ19 variants: snakemake --until impulsive_cr3bp with catalog.select [2011 LJ19], halo.lpoints [L2] and departures.n_points 36, or halo.extents_km [750000, 2250000, 1200000] / [250000, 750000, 400000] with impulsive.reach.screen false"
- key: ephemeris_survival
  study: "01"
  section: "4.1, 6.2"
  item: "share of CR3BP-feasible rows with an impulsive ephemeris-model solution"
  criterion: "share of CR3BP-feasible rows with a feasible ephemeris-model row (percent); agrees within 5 points"
  check: consistency
  study_value: "about 95 %"
  study_number: 95
  agree_within: 5
  finding: >-
    Differs since the search to the 100-m/s ceiling: in run4 (62c7dc7) 186 of the 208 CR3BP-feasible rows (89 %)
    have an ephemeris-model design within 80 m/s; of the 22 lost, 15 have no converged ephemeris-model trajectory
    and 7 converge at 80.2-94.9 m/s, above the budget; 15 of the 22 are 60-80 m/s CR3BP rows (40 of the 208), so the
    rows the ceiling search added are the ones that fall out. Earlier fix kept: the fixed-epoch corrector started at
    TOF = 150 d and could not slide back, so survival rose with TOF; with the TOF re-selected at the closest
    simultaneous approach (ephemeris_model.encounter_reselect_iters) it is flat in TOF. The diagnosis re-runs the
    stage's design both ways (consistency).
  diagnosis: "python -m neoflyby.diagnostics.ephemeris_survival --results results"
- key: ephemeris_dv_within_15
  study: "01"
  section: "6.2"
  item: "ephemeris dV within +-15 m/s of the CR3BP dV (share of survivors)"
  criterion: "share of surviving rows with |dV_ephemeris - dV_CR3BP| <= 15 m/s (percent); agrees within 10 points"
  check: artifact
  study_value: "about 80 %"
  study_number: 80
  agree_within: 10
  finding: >-
    Agrees, closer than the study: 89 % of the 186 surviving rows of run4 (62c7dc7) are within +-15 m/s of their
    CR3BP dV (median |difference| 4.6 m/s) against the study's about 80 %. The per-row differences are in
    results/impulsive/ephemeris.parquet beside results/impulsive/cr3bp.parquet; the study's search (its GA settings
    and DE403) is not described in enough detail to rerun it.
  diagnosis: "python -m neoflyby.diagnostics.ephemeris_survival --results results"
- key: ephemeris_tof_within_02
  study: "01"
  section: "6.2"
  item: "ephemeris TOF within +-0.2 d of the CR3BP TOF (share of survivors)"
  criterion: "share of surviving rows with |TOF_ephemeris - TOF_CR3BP| <= 0.2 d; read against the study's statement"
  check: artifact
  study_value: "TOF within +-0.2 d"
  diagnosis: "python -m neoflyby.diagnostics.ephemeris_survival --results results"
- key: quasi_vs_impulsive_cr3bp
  study: "01"
  section: "4.2, 6.3"
  item: "quasi-impulsive dV minus impulsive dV, CR3BP (max |difference|)"
  criterion: "largest |dV_quasi - dV_impulsive| over the CR3BP rows; agrees when it does not exceed the study's 3 m/s"
  check: artifact
  study_value: "within 3 m/s"
  study_number: 3
  agree_within: "<="
  finding: >-
    Agrees: in run4 (62c7dc7) all 208 CR3BP rows have a quasi-impulsive design within 3 m/s of the impulsive one
    (max 2.62 m/s, Apophis L2 departure 0; median +0.20 m/s).
  diagnosis: "results/refine/comparisons.csv; python -m neoflyby.diagnostics.search_completeness --results results --feasible 10"
- key: quasi_vs_impulsive_ephemeris
  study: "01"
  section: "4.2, 6.3"
  item: "quasi-impulsive dV minus impulsive dV, ephemeris model (max |difference|)"
  criterion: "largest |dV_quasi - dV_impulsive| over the ephemeris-model rows; agrees when it does not exceed the study's 4 m/s"
  check: artifact
  study_value: "within 4 m/s"
  study_number: 4
  agree_within: "<="
  finding: >-
    Agrees: in run4 (62c7dc7) all 186 ephemeris-model rows have a quasi-impulsive design within 4 m/s of the
    impulsive one (max 3.77 m/s, 2011 GA L1 departure 7; median +0.22 m/s).
  diagnosis: "results/refine/comparisons.csv"
- key: lt_optimal_vs_impulsive_cr3bp
  study: "01"
  section: "5, 6.4"
  item: "optimal low-thrust dV minus impulsive dV, CR3BP (p5 .. p95, m/s)"
  criterion: "5th-95th percentile of dV_LT,optimal - dV_impulsive over the rows with both; read against the study's range"
  check: consistency
  study_value: "-20 .. +15 m/s"
  finding: >-
    Differs at the top end. In the full run at 5fe0601 with the CR3BP low-thrust stage rerun at a5daab3 (a row keeps
    the cheaper of its validated guess and its collocation; 16 GA generations): 205 of the 288 CR3BP rows have a
    low-thrust design; dV minus impulsive 5-95 % +0.1 .. +26.5 m/s (median +3.7, max +33.1), 33 above +15, all of
    them 20-60 m/s impulsive. 71 rows are the validated guess (65 where the collocation ended above it, 7 of them by
    0.1-42.2 m/s, and 6 where no attempt gave a design). The optimum was checked on the design reference's 92 low-
    thrust rows (tests/benchmarks/lt_refinement.py; the stage's own guess at 8 GA generations and collocation, a mesh of 2x
    and 4x the intervals and the encounter epoch searched with the departure held: a consistency check): the mesh
    moves the optimum by a median 0.001 m/s (p95 0.07, 2 rows above 0.5), the epoch search moves 7 rows by at most
    0.0625 d, and the 9 reference rows above +15 stay above +15 after it. The excess is therefore not a mesh or
    encounter-epoch artefact of the collocation; it belongs to the problem as posed (the impulsive design's
    departure state and epoch, a 100 uN thruster from departure). The low end: no row is more than 3.1 m/s below
    its impulsive design, where the study reaches -20. A finite-thrust flight is the limit of many small impulses,
    so its dV cannot be below the cheapest impulsive design of the same problem with any number of impulses: a row
    20 m/s below its impulsive design needs that design 20 m/s above the best impulsive one. The CR3BP designs
    here are within the design reference's tolerance (design_quality.py PASS), hence -3.1. In the ephemeris model,
    where the impulsive design carried over from the CR3BP can be far from its best, the same run reaches -19.7
    (1998 HH49 L2 departure 1: 2.34 m/s in the CR3BP, 32.35 after the transition, 12.63 with low thrust). The
    study's -20 in the CR3BP is consistent with impulsive designs about 20 m/s above the best its model admits.
  diagnosis: "python -m neoflyby.diagnostics.low_thrust_gap --results results; python tests/benchmarks/lt_refinement.py tests/benchmarks/reference/build --run . (consistency); python tests/benchmarks/lt_kept_guess.py . (consistency)"
- key: lt_optimal_vs_impulsive_ephemeris
  study: "01"
  section: "5, 6.4"
  item: "optimal low-thrust dV minus impulsive dV, ephemeris model (p5 .. p95, m/s)"
  criterion: "5th-95th percentile of dV_LT,optimal - dV_impulsive over the rows with both; read against the study's range"
  check: artifact
  study_value: "+-15 m/s"
  finding: >-
    Differs at the top end. In the same run (5fe0601, low thrust at a8ae95b's rule) 188 of the 270 ephemeris-model
    rows have a low-thrust design; dV minus impulsive 5-95 % +0.1 .. +21.8 m/s (median +3.6, range -19.7 .. +31.0),
    27 above +15. 22 rows are the validated guess (18 where the collocation ended above it, 9 of them by 0.1-41.6
    m/s: 2010 XC15 L1 departure 5 had 44.70 against a 3.08 m/s guess; 4 where no attempt gave a design). The low end, -19.7 m/s, is 1998 HH49 L2 departure 1, whose impulsive design (32.35 m/s, warm-started
    from the CR3BP's 2.34) is far above what the model admits: the low-thrust flight, the limit of many impulses,
    shows a design at 12.63 exists (the CR3BP row explains why that bound holds). The rows without a low-thrust
    design are counted in the next row. The mesh and epoch check in this model (issue 33; a consistency check: the
    reference's low-thrust procedure, the stage's guess and collocation at 1x, 2x, 4x the mesh and the encounter
    epoch searched, on 8 problems per impulsive-dV band of the 167 in the 61 built ephemeris reference chunks): 31
    designs for 29 of the 48 problems; none for the other 19 (all 16 above 60 m/s impulsive, 3 of 40-60), and
    the run has none for the 11 of them within its 80 m/s budget either; the mesh moves the
    optimum by a median 0.003 m/s, 3 rows by more than 0.5 (all below 10 m/s impulsive, where the run's row is its
    validated guess, at or below the refined collocation); the epoch search moves 3 rows by at most 0.25 d; TOF low
    thrust - impulsive at most 0.25 d (the study: about +-0.3 d); 6 rows above +15 after the refinement, 5 of them
    32-44 m/s impulsive and the sixth (2001 WN5 L1 departure 2, +37.5) the reference's collocation where the run
    keeps a guess 1.5 m/s above its impulsive design. The run's rows of these problems lie within -0.04 m/s
    (median) and +0.96 m/s (max) of the refined optimum: the default mesh is converged in this model too.
  diagnosis: "python -m neoflyby.diagnostics.low_thrust_gap --results results; the draw and build of tests/benchmarks/reference/README.md (design_reference.py low-thrust ephemeris on chunks 0-60, --of 8 --per-band 8 --enc-step-days 0.5), then python tests/benchmarks/lt_refinement.py DIR --model ephemeris --run . --rows (consistency)"
- key: lt_suboptimal_over_optimal
  study: "01"
  section: "5, 6.4"
  item: "suboptimal minus optimal low-thrust dV (share below 10 m/s, both models)"
  criterion: "share of rows with dV_LT,suboptimal - dV_LT,optimal < 10 m/s, per model; read against 'generally'"
  check: artifact
  study_value: "generally less than 10 m/s"
  finding: >-
    Agrees: in the full run at 5fe0601 with low thrust rerun at today's rule 99 % of the 134 CR3BP rows (a5daab3, 16
    GA generations) and 99 % of the 166 ephemeris-model rows (a8ae95b's rule, 8 generations) designed by the
    collocation are within 10 m/s of their suboptimal guess (medians +0.3 and +0.7 m/s). The 71 and 22 rows whose
    design is the guess itself (the collocation ended above it or gave none) are left out: they have no gain to
    measure.
  diagnosis: "results/refine/low_thrust_*.parquet"
- key: lt_no_solution_share
  study: "01"
  section: "6.4"
  item: "rows with an impulsive design but no low-thrust solution (share; CR3BP, ephemeris model)"
  criterion: "share of the impulsive-feasible rows without a validated optimal low-thrust design (percent), CR3BP as the number; agrees within 5 points"
  check: artifact
  study_value: "about 15 % (CR3BP) and 20 % (ephemeris model)"
  study_number: 15
  agree_within: 5
  finding: >-
    Differs since the search to the 100-m/s ceiling: in the full run at 5fe0601 with low thrust rerun at today's
    rule 83 of 288 CR3BP rows (29 %) and 82 of 270 ephemeris-model rows (30 %) have no low-thrust design, all 40-80
    m/s impulsive, and every one for want of a suboptimal guess within the propellant and TOF limits: since the
    stage keeps a validated guess the collocation is no longer a cause (before, 5 CR3BP and 4 ephemeris rows with a
    feasible guess had no design). With the 80-m/s search of the 41-pair run the shares were 15 % and 18 %, as the
    study's: the rows the ceiling search added are the expensive ones, where the 100 uN thruster's spread manoeuvre
    leaves no design within 80 m/s of propellant.
  diagnosis: "results/refine/per_departure.csv (dv_lt_optimal_ms empty where no design)"
- key: nav_cases_analysed
  study: "02"
  section: "4"
  item: "(asteroid, L-point) cases analysed (nominal dV <= 75 m/s, visible > 6 h before the flyby at V_lim 11)"
  criterion: "count of (asteroid, L-point) cases with nominal dV <= 75 m/s visible more than 6 h before the flyby at V_lim 11; agrees within 2"
  check: artifact
  study_value: "25"
  study_number: 25
  agree_within: 2
  finding: >-
    Agrees in count, not necessarily in members. In run4 (62c7dc7) 46 (asteroid, L-point) pairs have a nominal dV <=
    75 m/s (48 cases counting 2018 CC14's three encounters) and 24 of them (22 asteroids) see their asteroid at V <=
    11 more than 6 h before the flyby. Visibility per case (hours at V <= V_lim, H-G phase function from the
    spacecraft, the 6 h criterion) is printed by the diagnosis; the study's cases come from its own 2019-2030
    trajectory set (ref. 32, DE403), whose departure epochs and asteroid list are not in the methods, so the set
    cannot be matched one to one. The same 46 / 48 are the counts every navigation row uses.
  diagnosis: "python -m neoflyby.diagnostics.navigation_cases --results results"
- key: nav_accurate_two_tcm
  study: "02"
  section: "5"
  item: "accurate flybys with the two-TCM strategy (B-plane 3-sigma semi-major axis < 100 km); budget-respecting in brackets"
  criterion: "the study's criterion: count of (asteroid, L-point) pairs with a two-TCM B-plane 3-sigma semi-major axis < 100 km, each TCM taking the dV it needs; agrees within 2. In brackets the project's stricter count (at most 1 % of the runs over the TCM budget)"
  check: consistency
  study_value: "11"
  study_number: 11
  agree_within: 2
  finding: >-
    Differs by the study's own criterion, and a physical bound says why. In run4 (62c7dc7) 17 (asteroid, L-point)
    pairs have a two-TCM 3-sigma < 100 km, 6 of them with at most 1 % of the runs over budget. Per visible case the
    smallest TCM2 that removes the post-TCM1 3-sigma deviation at the moment of detection (the estimation error of
    deep-space navigation, execution error left out, so a lower bound) exceeds the dV left in 33 of 44 cases: no
    timing and no strategy makes them accurate within budget. The deviation over the time to go and the exact linear
    value from the state transition matrices agree within 5 % (e.g. 2008 AG33 L1: 14,966 km at detection, 11 h to
    go, 375 m/s needed against 19 m/s left). The Monte Carlo calls 18 of those 33 accurate, with a median 97 % of
    their runs over budget: by the study's criterion alone the TCMs take the dV they need. The bound uses the
    stage's covariances (consistency); the straight-line estimate needs no model.
  diagnosis: "python -m neoflyby.diagnostics.navigation_bound --results results"
- key: nav_two_vs_one_tcm
  study: "02"
  section: "5"
  item: "one-TCM over two-TCM B-plane 3-sigma semi-major axis (median ratio over visible cases)"
  criterion: "median over visible cases of the one-TCM over the two-TCM 3-sigma semi-major axis; agrees within 50 %"
  check: consistency
  study_value: "about an order of magnitude"
  study_number: 10
  agree_within: '50 %'
  finding: >-
    Differs, and the timing reading matters for the one-TCM alone. The stage's reading (first TCM2 candidate 12 h
    after detection, 23 asteroid observations processed) gives a single TCM the relative knowledge: in run4
    (62c7dc7, 44 visible cases) its 3-sigma is 0.3-5 % of the no-relative-navigation one and the one/two ratio is
    median 1.41. With the first candidate at detection (navigation.tcm2_first_at_detection; 10,000 runs per case)
    the one-TCM fires on deep-space knowledge and its 3-sigma is within 3 % (three times the sampling scatter of
    two 10,000-run estimates) of the no-relative-navigation 3-sigma in
    15 cases (15 of the 21 visible for less than 24 h) - the study's pattern - but the two-TCM then fires its TCM2
    at detection too wherever TCM1's residual already needs more than the dV left, and the ratio is median 1.57. A
    ratio of the study's size (median 234) appears only by mixing the readings: the one-TCM at detection against the
    two-TCM that waits. In the 11 cases the bound allows within budget the ratio is 1.0 under both readings.
    Diagnosis re-runs the stage's Monte Carlo with the other reading (consistency).
  diagnosis: "python -m neoflyby.diagnostics.navigation_bound --results results --readings"
- key: nav_tcm1_timing
  study: "02"
  section: "4.2, 5"
  item: "accurate flybys as TCM1's timing changes (heuristic, threshold, prescheduled; one TCM for comparison)"
  criterion: "the study's criterion (3-sigma < 100 km) count per TCM1 timing strategy, budget-respecting in brackets; read against the study's 11 -> 9 -> 4"
  check: artifact
  study_value: "11 -> 9 -> 4 accurate as TCM1 moves (the 1,060-km threshold TCM1 gives an about 1.5x larger ellipse)"
  finding: >-
    Differs: in run4 (62c7dc7) the heuristic gives 17 (6), the threshold TCM1 17 (5) and the TCM1 prescheduled 20 days
    before detection 18 (5): the timing hardly moves the count, because in 33 of 44 visible cases no TCM2 fits the
    budget at detection whatever TCM1 did (nav_accurate_two_tcm). The pipeline's threshold is the configured 5,000 km
    (navigation.tcm1_threshold_km), not the study's 1,060 km, which is not in shared/methods. Rerun at 1,060 km (a
    consistency check: the stage's own Monte Carlo, which at 5,000 km reproduces the run's 17 (5)): 17 (4), TCM1 a
    median 2.08 rather than 2.48 days before the flyby - the threshold does not produce the study's decline either.
  diagnosis: "python -m neoflyby.diagnostics.tcm1_threshold --results RUN/results --thresholds-km 1060 (5 min on run4)"
- key: nav_p997_within_5pct
  study: "02"
  section: "5"
  item: "the 99.7th percentile of the B-plane miss against the 3-sigma semi-major axis"
  criterion: "share of the visible (case, strategy) rows whose 99.7th percentile is within 5 % of the 3-sigma value (percent); the study says it is (read as at least 90 %)"
  check: artifact
  study_value: "99.7th percentile within 5 % of the 3-sigma value"
  study_number: 90
  agree_within: ">="
  finding: >-
    Differs: in run4 (62c7dc7) only 27 % of the 264 visible (case, strategy) rows are within 5 %; the median ratio is
    1.33 (0.95-2.22). The B-plane misses are not Gaussian after budget-limited TCMs: a run fires its TCM2 at the
    first candidate once its budget is spent, so the tail is a mixture of the early and late firings. Not
    diagnosed further.
  diagnosis: "results/navigation/montecarlo.parquet (miss_p997_km / bplane_sma_3sigma_km)"
- key: nav_detection_fall
  study: "02"
  section: "5"
  item: "fall of the relative estimation error at the first detection of the asteroid"
  criterion: "median over the visible analysed cases of the B-plane 3-sigma relative estimation error (the estimator's knowledge of the flyby miss; every observation processed, no TCM) just before the first asteroid observation over that just after it; agrees within 50 % of the study's about 10x"
  check: artifact
  study_value: "about 10x at the first detection (as issue 33 reads the study's results)"
  study_number: 10
  agree_within: "50 %"
  finding: >-
    Differs: the error falls far more than 10x. On run9 (5fe0601) with the function the stage now calls
    (navigation.knowledge.detection_fall, through neoflyby.diagnostics.navigation_cases): median 59.3x (p10 13.3,
    p90 2,558) over 56 visible cases, 52 of them 10x or more. Just after the first observation the relative error
    is 35-802 km (median 162) whatever it was before, so the fall is set by the knowledge before detection (median
    12,140 km; the log of the fall correlates with its log at 0.94): the deep-space navigation's knowledge of the
    spacecraft and the asteroid's a priori. The study's about 10x would need about 1,600 km before detection,
    some 8x better than here - the weak deep-space navigation of the navigation rows (in 35 of the 56 cases its
    planets are mostly the outer ones, 4-30 au away: about 40,000 km per angle at the study's 0.0033 deg).
  diagnosis: "results/navigation/montecarlo.parquet (rel_3s_before_detection_km / rel_3s_at_detection_km); python -m neoflyby.diagnostics.navigation_cases --results RUN/results (per case)"
- key: nav_planet_visibility
  study: "02"
  section: "4.1"
  item: "planets visible along the flyby trajectories (share of the deep-space navigation time)"
  criterion: "lowest share over the visible cases of the deep-space observation epochs with a planet seen (percent); agrees when above the study's 80 %"
  check: artifact
  study_value: "more than 80 % of the time"
  study_number: 80
  agree_within: ">="
  diagnosis: "results/navigation/montecarlo.parquet (planet_obs_share)"
- key: nav_tcm2_executed
  study: "02"
  section: "5"
  item: "executed TCM2 of the accurate flybys"
  criterion: "largest median executed TCM2 over the accurate, budget-respecting two-TCM cases (m/s); agrees when it does not exceed the study's 40 m/s"
  check: artifact
  study_value: "below 40 m/s"
  study_number: 40
  agree_within: "<="
  finding: >-
    Differs slightly: in run4 (62c7dc7) the 10 accurate budget-respecting case rows execute a median TCM2 of 21.4 m/s,
    the largest 46.4 m/s; counting the accurate cases that overspend, TCM2 goes to 853 m/s - the study's criterion
    alone lets a TCM take the dV it needs (nav_accurate_two_tcm).
  diagnosis: "results/navigation/montecarlo.parquet (tcm2_dv_median_ms)"
- key: nav_scenario_vlim7
  study: "02"
  section: "5.3"
  item: "accurate flybys at V_lim 7 (3-sigma criterion; budget-respecting in brackets)"
  criterion: "the study's criterion (3-sigma < 100 km) count at V_lim 7; agrees within 1; the budget-respecting count in brackets"
  check: artifact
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
  criterion: "the study's criterion count at V_lim 15; agrees within 2; the budget-respecting count in brackets"
  check: artifact
  study_value: "19"
  study_number: 19
  agree_within: 2
  diagnosis: "results/navigation/scenarios.parquet"
- key: nav_scenario_dv90
  study: "02"
  section: "5.3"
  item: "accurate flybys with a 90 m/s budget (3-sigma criterion; budget-respecting in brackets)"
  criterion: "the study's criterion count with a 90 m/s budget; agrees within 2; the budget-respecting count in brackets"
  check: artifact
  study_value: "15"
  study_number: 15
  agree_within: 2
  diagnosis: "results/navigation/scenarios.parquet"
- key: nav_scenario_dv100
  study: "02"
  section: "5.3"
  item: "accurate flybys with a 100 m/s budget (3-sigma criterion; budget-respecting in brackets)"
  criterion: "the study's criterion count with a 100 m/s budget; agrees within 2; the budget-respecting count in brackets"
  check: artifact
  study_value: "15"
  study_number: 15
  agree_within: 2
  diagnosis: "results/navigation/scenarios.parquet"
- key: nav_scenario_doppler
  study: "02"
  section: "5.3"
  item: "accurate flybys with monthly two-way ranging (3-sigma criterion; budget-respecting in brackets)"
  criterion: "the study's criterion count with monthly two-way ranging; agrees within 2; the budget-respecting count in brackets"
  check: artifact
  study_value: "20"
  study_number: 20
  agree_within: 2
  finding: >-
    Differs: 15 by the 3-sigma criterion (11 within budget) against the study's 20. Monthly two-way ranging is the
    scenario that most improves the budget-respecting count (11 against 5 at the baseline), as expected from the
    two-TCM row's diagnosis (TCM1 is limited by what deep-space navigation knows); the remaining gap to 20 is not
    diagnosed further.
  diagnosis: "results/navigation/scenarios.parquet"
- key: nav_thruster_accuracy
  study: "02"
  section: "Table 2, 5.3"
  item: "dV budget a 5 % (3-sigma) thruster needs instead of the 1 % of the baseline"
  criterion: "the smallest budget of the thruster scenarios whose count of accurate pairs by the study's criterion (3-sigma < 100 km) reaches the baseline scenario's (1 %, 80 m/s, same run count); agrees within 10 m/s; budget-respecting counts in brackets"
  check: artifact
  study_value: "about 110 m/s"
  study_number: 110
  agree_within: 10
  finding: >-
    Differs: no budget tried brings a 5 % thruster back to the baseline's count. The run's thruster scenarios (1,000
    runs per case, the errors of the baseline V_lim 11 scenario: only the accuracy and the budget change) give 8
    accurate pairs by the study's criterion at every budget from 80 to 120 m/s (3 budget-respecting at 80-100, 4 at
    110-120), against 23 (7) at 1 % and 80 m/s. The budget hardly moves either count because the TCMs take the dV
    they need (per-case median TCM1 + TCM2 about 80 m/s at 1 % and 120 m/s at 5 %, thruster_accuracy on the run at
    5fe0601, with other draws: 8-9 at 5 %, 23-25 at 1 %): the execution error of the large corrections, not the
    budget, sets the accuracy. The study's 110 m/s presumes corrections that fit the budget, which in the pipeline's
    model they mostly do not (see the two-TCM row).
  diagnosis: "results/navigation/scenarios.parquet; python -m neoflyby.diagnostics.thruster_accuracy --results results --pct 1 5 --budgets 80 90 100 110 120 (consistency: the stage's Monte Carlo at other accuracies and budgets)"
- key: ground_short_arc
  study: "02"
  section: "3.4, 5"
  item: "ground campaign before departure on short-arc asteroids: a priori -> post-campaign 3-sigma at the flyby"
  criterion: "a priori and post-campaign 3-sigma at the flyby of the named short-arc asteroids; read against the study's statement"
  check: consistency
  study_value: "from above 10,000 km to below 1,000 km (2017 XC62, 2014 HK129, 2018 CC14 at its 2024-04-04 encounter)"
  finding: >-
    Partly reproduced. The campaign searches every night from the catalogue's date (and after its last observation)
    up to departure; in run4 (62c7dc7) 27 of the 48 (asteroid, encounter, L-point) cases of the ground campaign are
    observable before departure (the same cases the navigation rows count as 46 (asteroid, L-point) pairs: 2018 CC14
    has three encounters from L1). 2018 CC14 at its 2024-04-04 encounter (the study's case) goes from 692,974 km to
    73 km (3-sigma); 2017 XC62 and 2014 HK129 stay unobservable: with V <= 22 and elongation >= 50 deg they are
    first observable 96 and 67 days before their Earth approach, after the departure of every trajectory found (TOF
    145-155 d); the study's campaign for them implies a later departure. The diagnosis re-runs the stage's
    visibility model (consistency).
  diagnosis: "python -m neoflyby.diagnostics.ground_visibility --results results"
- key: tour_max_length_filtered
  study: "03"
  section: "3.2"
  item: "largest number of asteroids in one tour with the size filters (D > 50 m, at least one > 150 m), 2023 start dates"
  criterion: "largest tour length with the study's size filters, 2023 start dates; agrees only when equal"
  check: artifact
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
  criterion: "largest tour length of the unfiltered search; read against the study's statement (the run applies the filters; the diagnosis runs the unfiltered search)"
  check: consistency
  study_value: "up to 15 (3-5 typical)"
  # no study_number: the run's own search applies the size filters (previous row); the unfiltered 7-year
  # figure comes from the diagnosis, so this row is read against its finding
  finding: >-
    Differs by one on the study's own case. The study names its IO 4 (rp 1.00, ra 1.10 au, argp 95 deg) on
    2023-11-30 as the only case with 15 asteroids (no size limit, over seven years). The stage's own search there on
    the 2019 catalogue (4,235 asteroids with MOID < 0.01 au, 360 M0): longest 12 over 7 years, 14 over 10 years, and
    12 again over 7 years with a 10x beam, so the beam does not limit it; the tour lifetime does. With the size
    filters the pipeline applies by default (D > 50 m, at least one > 150 m, section 3.2) and a 3-year tour the
    longest is 5, as the study's filtered search (previous row). On the most populated IO (rp 1.00, ra 1.05 au, argp
    110 deg), 4 dates: D < 500 m only and 7 years 14; 10 years 17. The catalogues differ (the study's JPL database
    of its time, here the MPC July 2019 file). Diagnosis re-runs the stage's search (consistency).
  diagnosis: "python -m neoflyby.diagnostics.tour_search --results results --dates 4 --only configured 'no size filter, 7 years' 'no size filter, 10 years'; ... --io 1.0 1.1 95 --start 2023-11-30 --dates 1"
- key: reference_tour_dv
  study: "03"
  section: "3.4"
  item: "reference tour dV: Earth to the initial orbit + the flybys"
  criterion: "the reference tour's total dV and its parts; read against the study's decomposition"
  check: artifact
  study_value: "1.56 km/s + 0.7 km/s (4 flybys)"
  finding: >-
    Differs in the Earth transfer. Decomposed by phase (Isp 3000 s, mass 24 -> 21.57 kg): Earth (C3 = 0) to the
    initial orbit 2.50 km/s over 705 days, the five flyby legs 0.20 + 0.16 + 0.03 + 0.18 + 0.08 = 0.65 km/s (their
    impulsive estimate 0.71), total 3.14 km/s, against the study's 1.56 + 0.7 km/s for 4 flybys and its stated total
    below 3 km/s. The legs agree; the gap is the transfer: the run's reference tour is the 2019 catalogue's best-
    ranked sequence on another initial orbit (rp 1.00, ra 1.15 au, argp 115 deg, where the study's is ra 1.10 au,
    argp 95 deg), whose larger aphelion costs more from C3 = 0. The collocation's controls re-flown open loop missed
    the initial-orbit junction by 1,611 km and the flybys by 3-70 km; closed on the flown trajectory the stored
    controls re-fly every junction and flyby within 1.5 m, at 3.142 instead of 3.141 km/s. The transfer to the
    study's IO 4 at its date is not computed here.
  diagnosis: "logs/tours/reference_tour.log (closure line); results/tours/reference_tour.parquet (metadata facts)"
- key: tour_io_census
  study: "03"
  section: "3.1"
  item: "initial orbits of the census (rp, ra in [0.8, 1.2] au by 0.05, argp by 5 deg)"
  criterion: "number of initial orbits; agrees only when equal, read with how circular orbits are counted"
  check: artifact
  study_value: "3240"
  study_number: 3240
  agree_within: 0
  finding: >-
    Differs by counting, not by grid: 45 (rp, ra) pairs with rp <= ra on the study's grid, 36 of them non-circular
    with 72 arguments of perihelion (2,592) and 9 circular counted once (an argument of perihelion means nothing for
    them), 2,601 in all; the study's 3,240 is 45 x 72, every circular orbit counted 72 times.
  diagnosis: "results/tours/initial_orbits.parquet"
- key: tour_io_top
  study: "03"
  section: "3.1"
  item: "(rp, ra) combinations with more than 3000 asteroids at MOID < 0.01 au"
  criterion: "number of (rp, ra) combinations whose best argp has more than 3000 asteroids with MOID < 0.01 au; agrees within 1"
  check: artifact
  study_value: "4: (1, 1), (1, 1.05), (1.05, 1.05), (1, 1.1) au"
  study_number: 4
  agree_within: 1
  finding: >-
    Differs with the 2019 catalogue (20,060 orbits): 12 combinations pass 3000; the four most populated are (1, 1.05),
    (1, 1.1), (1.05, 1.05) and (1, 1.15) au, three of the study's four, with (1, 1) fifth (3,719). A count threshold
    moves with the catalogue's size; the stage takes the four most populated (tours.initial_orbits.n_top_pairs).
  diagnosis: "results/tours/initial_orbits.parquet"
- key: isr_noise
  study: "03"
  section: "5.2, 5.3"
  item: "ISR single-measurement noise at the pair's separation"
  criterion: "standard deviation of the simulated two-way ISR range error at the pair's separation; agrees within 10 %"
  check: consistency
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
  item: "direct ranging of the asteroid: largest range with P_det >= 0.98 at 125 uJ"
  criterion: "the study's criterion: largest range with P_det >= 0.98 at 125 uJ (a range counts when every shorter one does); agrees within 5 km"
  check: consistency
  study_value: "up to 20 km at 125 uJ, even for a 98 % detection probability"
  finding: >-
    Differs, and neither reading of Eq. 6 gives the study's reach. The stage (hemisphere form A_col/(2 pi R^2), the
    study's own words for the target's reflection) gives P_det 0.96 at 10 km and 0.34 at 20 km at 125 uJ (100
    gates), so no range passes 0.98; at the study's sample sizes (200 gates, threshold from 1000 dark gates per
    range) 0.935 at 10 km, 0.365 at 20 km. Eq. 6 as printed (A_col/(2 pi R), R in m) detects at P_det 1.000 at every
    range to 150 km. In the hemisphere form 0.98 at 20 km needs about 1 mJ (P_det 0.740 at 250 uJ, 0.900 at 500,
    0.985 at 1000): the study's statement needs about 8 times the signal of its stated model, or 1/2000 of the
    printed one. The earlier row's '150 km at 1.5 mJ' was not the study's. The diagnosis re-runs the stage's SPAD
    model (consistency).
  study_number: 20
  agree_within: 5
  diagnosis: "python -m neoflyby.diagnostics.ranging_reach --pulses 200 --dark 1000"
- key: mass_floor_nominal
  study: "03"
  section: "5.3.2"
  item: "lowest measurable mass at a 1 km flyby (RMS relative error <= 10 %), per model side"
  criterion: "the project's criterion: lowest grid mass with RMS relative error <= 10 %, per model side (decade grid of the run); the study's own criterion (flattening of the Eq. 15 cost) and a factor-2 grid are in the finding's diagnosis"
  check: independent
  study_value: "about 3e8 kg (8.93 km/s)"
  finding: >-
    The study's floor follows from its method if its ranges are sampled at the steps of its ode45 propagation.
    Independent bound (Cramer-Rao, own Sun + point-mass dynamics and variational equations, no code of the mass
    stage): at 1e8 kg, 1 km, 0.82 mm, ranges every 60 s for 6 days it is 1.4 / 1.3 / 1.1 / 0.44 % at 9.53 / 8.91 /
    7.89 / 3.06 km/s; the run's noise-free Monte Carlo sits on it (ratio 0.5-1.3 where the fit grid does not
    quantise), so neither the estimator nor the integrator limits the pipeline. At the 15 steps of an ode45
    emulation with MATLAB's defaults the bound is 36 / 34 / 30 / 12 %. On a factor-2 mass grid in the study's
    geometry (16 runs), the stage's estimator with Eq. 16's model noise at those steps gives 86 / 73 / 70 / 27 % at
    1e8 kg (study: about 100 % for the three fastest, 10 % for the slowest), 8-13 % at 5.69e8 (study: 20 %) and
    0.6-0.8 % at 1e10 (study: about 1 %), and the study's own criterion - the Eq. 15 cost curve flat, its dip at the
    true mass not above its run-to-run scatter - puts the floor at 2.6e8 kg for 8.91 and 9.53 km/s (study: about
    3e8). With the pipeline's 60-s cadence the same criterion gives 3.2e7 kg and the 10 % RMS criterion 1.3e8 (Eq.
    16) / 1.6e7 kg (noise-free); at the ode45 steps 10 % RMS needs 5.1e8-1.0e9 kg. The slow/fast ratio (about 0.3 at
    any sampling) stays above the study's 0.1. The run keeps the 60-s cadence: the study's text says ranges are
    taken every time step, and a fixed 60-s LIDAR cadence is the instrument's.
  diagnosis: "python -m neoflyby.diagnostics.mass_figure --results . --runs 16 --step 2 (figure, both floors, the sampling hypothesis); python -m neoflyby.diagnostics.mass_crb --results results (the bound per row)"
- key: mass_floor_most_likely
  study: "03"
  section: "5.3.2"
  item: "lowest measurable mass at the most likely flyby distance, per model side"
  criterion: "the project's criterion at the most likely flyby distance (as the row above)"
  check: independent
  study_value: "about 1e9 kg (9.8 km)"
  finding: >-
    At the study's most likely distance (9.8 km, study geometry, factor-2 grid, 16 runs) the pipeline's 60-s cadence
    gives a 10 % RMS floor of 1.0e9 kg with Eq. 16's model noise at 8.91, 7.89 and 9.53 km/s (study: about 1e9 kg)
    and 1.3-2.6e8 kg noise-free; the flat-cost criterion gives 2.6e8 kg. At the ode45 steps the floors are 4-8e9 kg
    (10 % RMS) and 1-2e9 kg (flat cost). So at this distance the study's value follows from the 60-s sampling with
    Eq. 16, at 1 km from the ode45 steps: no single sampling reproduces both rows, which leaves the study's sampling
    open. The run's own rows (its tour asteroids at their own most likely distances, 8-13 km) are the 'ours' column;
    the bound per row is printed by mass_crb.
  diagnosis: "python -m neoflyby.diagnostics.mass_figure --results . --runs 16 --step 2; python -m neoflyby.diagnostics.mass_crb --results results"
# Study 01's remaining headline results (issue 33). Their values are the study's text as quoted by issue 33;
# the result sections are removed from shared/methods.
- key: flyby_likelihood
  study: "01"
  section: "7.2"
  item: "likelihood of a flyby opportunity for a CubeSat at an arbitrary halo phase: one year, within two, within three"
  criterion: "mean over calendar years of the yearly flyby likelihood, CR3BP model, mean of L1 and L2 (percent); agrees within 5 points"
  check: artifact
  study_value: "about 35 % per year, 55 % within two years, 71 % within three"
  study_number: 35
  agree_within: 5
  diagnosis: "results/flyby_catalogue/likelihood.csv (start_year -1: the mean over years)"
- key: long_tof_share
  study: "01"
  section: "6.1"
  item: "share of the reachable (asteroid, L-point) pairs that need TOF >= 125 d"
  criterion: "share of reachable (asteroid, L-point) pairs whose every feasible CR3BP design has TOF >= 125 d (percent); 'nearly half' read as 45 % +- 5"
  check: artifact
  study_value: "nearly half"
  study_number: 45
  agree_within: 5
  diagnosis: "results/impulsive/cr3bp.parquet (feasible rows, minimum TOF per pair)"
- key: asteroid_2011ga
  study: "01"
  section: "6.1"
  item: "2011 GA: departure points it is reachable from, dV and TOF ranges"
  criterion: "number of departure points with a feasible CR3BP row (the L-point with most), with the dV and TOF ranges; agrees within 1 departure point"
  check: artifact
  study_value: "7 of 9 departure points, 24.5-53.2 m/s, 99.3-150 d"
  study_number: 7
  agree_within: 1
  finding: >-
    The count and the TOF range agree (7 of 9 L1 departure points, 99.5-150 d in run4 at 62c7dc7); the cheapest design is
    cheaper than the study's (9.98 m/s against 24.5 m/s at departure point 6), which the search to the 100-m/s ceiling
    finds (see the reachable-pairs row); it is a consistency finding until the independent design search of issue 33
    has looked at these rows.
  diagnosis: "results/impulsive/cr3bp.parquet (designation 2011 GA)"
- key: encounter_distances
  study: "01"
  section: "6.1"
  item: "every reachable encounter: distance to Earth at the close approach"
  criterion: "largest Earth close-approach distance of a reachable encounter (au); agrees when it does not exceed the study's 0.065 au by more than its rounding (0.0005 au), i.e. <= 0.0655"
  check: artifact
  study_value: "within 0.065 au of Earth"
  study_number: 0.0655
  agree_within: "<="
  diagnosis: "results/ingest/close_approaches.parquet (ca_dist_au of the feasible rows' encounters)"
- key: encounter_manifold_distances
  study: "01"
  section: "6.1"
  item: "every reachable encounter: distance to the approximated unstable manifolds"
  criterion: "largest manifold distance (prune's min_dist_au) of a feasible CR3BP row (au); agrees when it does not exceed the study's 0.016 au by more than its rounding (0.0005 au), i.e. <= 0.0165"
  check: artifact
  study_value: "within 0.016 au of the manifolds"
  study_number: 0.0165
  agree_within: "<="
  finding: >-
    Differs slightly (run4 at 62c7dc7: 0.0175 au): the candidates are pruned at the study's 0.02 au (section 3) and the
    search finds a design for a few beyond 0.016 au. Not diagnosed further.
  diagnosis: "results/prune/candidates.parquet (min_dist_au of the feasible rows)"
- key: flyby_speeds
  study: "01"
  section: "6.1"
  item: "flyby speeds of the reachable asteroids"
  criterion: "range of the flyby speeds of the feasible CR3BP rows; read against the study's range"
  check: artifact
  study_value: "5-34 km/s"
  diagnosis: "results/impulsive/cr3bp.parquet (v_flyby_kms of the feasible rows)"
- key: quasi_most_within
  study: "01"
  section: "6.3"
  item: "quasi-impulsive dV against impulsive: most cases better than 1.5 m/s (CR3BP) and 2.5 m/s (ephemeris model)"
  criterion: "share of rows within 1.5 m/s (CR3BP) and 2.5 m/s (ephemeris) of the impulsive dV; the number is the smaller share; 'most' read as at least 50 %"
  check: artifact
  study_value: "most cases within 1.5 / 2.5 m/s"
  study_number: 50
  agree_within: ">="
  diagnosis: "results/refine/per_departure.csv"
- key: ephemeris_dv_range
  study: "01"
  section: "6.2"
  item: "ephemeris-model dV minus CR3BP dV: largest difference"
  criterion: "largest |dV_ephemeris - dV_CR3BP| over the surviving rows (m/s); agrees within 5 m/s of the study's 30"
  check: artifact
  study_value: "up to +-30 m/s"
  study_number: 30
  agree_within: 5
  diagnosis: "results/impulsive/ephemeris.parquet (dv_total_ms - dv_total_cr3bp_ms of the surviving rows; also results/flyby_catalogue/agreement.json)"
- key: phasing_drift
  study: "01"
  section: "7.1"
  item: "phasing: drift of the halo phase per year with the whole budget, at about 700 m/s per unit d beta"
  criterion: "phase drift along the halo orbit per year (deg), mean of L1 and L2; agrees within 0.5 deg. The 700 m/s per unit d beta is the study's input (Gomez et al.), taken as a constant, not a result"
  check: artifact
  study_value: "about 2 deg per year (about 700 m/s per unit d beta)"
  study_number: 2
  agree_within: 0.5
  finding: >-
    The 700 m/s per unit d beta is not computed: the pipeline takes it from the study (flyby_catalogue.stage.COST_PER_DBETA_MS)
    and derives the drift from its own halo family's dT/d beta; only the drift is a result of this run.
  diagnosis: "results/flyby_catalogue/phasing.csv"
