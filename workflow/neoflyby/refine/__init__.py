"""Refine stage: duty-cycled (multi-impulse, quasi-impulsive) and 100 uN low-thrust versions of the impulsive flybys (study 01 sections 5-6)."""
