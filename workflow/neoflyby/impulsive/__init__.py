"""Impulsive stage: one- and two-impulse flybys in the CR3BP and the ephemeris model (study 01 section 4).

Modules: ``corrector`` (STM differential corrector),
``search`` (NSGA-II + corrector + SLSQP polish), ``stage`` (the stage tables). The flyby problem of a
candidate (departure, asteroid track, model) is :class:`neoflyby.flyby_problem.FlybyProblem`, shared with
the refinement stage.
"""
