"""Ingest stage: MPC catalogue, Earth close approaches, targets, ephemeris tracks, a priori covariances (study 01 section 2, 02 section 3.4)."""
