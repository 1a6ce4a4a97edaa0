"""Navigation stage: ground campaign and the autonomous navigation and guidance Monte Carlo (study 02 sections 3-5)."""
