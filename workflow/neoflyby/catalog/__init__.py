"""Ingest stage: MPC catalogue, close approaches, targets, ephemerides, covariances, live clients."""
