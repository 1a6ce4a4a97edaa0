"""Planetary ephemeris (DE421) access: SPICE kernel location and a compiled evaluator."""
