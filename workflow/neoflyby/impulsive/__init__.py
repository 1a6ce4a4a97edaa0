"""Impulsive stage: one- and two-impulse flybys in the CR3BP and the ephemeris model (study 01 section 4).

Modules: ``problem`` (the flyby problem of a candidate row), ``corrector`` (STM differential corrector),
``search`` (NSGA-II + corrector + SLSQP polish), ``stage`` (the stage tables).
"""
