"""Flyby catalogue stage (rule ``catalogue``): reachable asteroids per year, cumulative curves, polar maps, agreement and likelihood tables (study 01 section 4.2)."""
