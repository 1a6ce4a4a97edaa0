"""Autonomous navigation and guidance (02): reference STMs, error models, estimation, TCM guidance, Monte Carlo."""
