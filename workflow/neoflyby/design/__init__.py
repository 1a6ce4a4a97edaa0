"""Flyby design: differential correctors, impulsive design, catalogue."""
