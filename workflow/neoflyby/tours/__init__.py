"""Multi-asteroid tours and flyby mass measurement (the NEACORE concept, study 03).

Modules: ``initial_orbits`` (the MOID grid of heliocentric initial orbits),
``phasing`` (nodal encounters), ``search`` (Lambert tree search over flyby
sequences), ``reference_tour`` (low-thrust collocation of one tour),
``approach`` (acquisition SNR and reachable-deviation sets), ``lidar``
(SPAD LIDAR model for asteroid and inter-satellite ranging), ``dual_flyby``
(mass estimation from the mutual deflection of a spacecraft pair).
"""
