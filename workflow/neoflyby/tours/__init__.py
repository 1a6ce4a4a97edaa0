"""Tours stage: multi-asteroid tours of a spacecraft pair (the NEACORE concept, study 03 sections 3-4).

Modules: ``initial_orbits`` (the MOID census of heliocentric initial orbits),
``phasing`` (nodal encounters), ``search`` (Lambert tree search over flyby
sequences), ``sequences_stage`` (the search per start date), ``members``
(ranking and flyby geometry of a sequence), ``reference_tour`` (low-thrust
collocation of one tour and its closure on the flown trajectory),
``reference_stage`` (choosing and optimising the reference tour),
``approach`` (acquisition SNR and reachable-deviation sets). The flyby mass
measurement is the ``mass`` stage.
"""
