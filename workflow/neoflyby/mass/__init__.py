"""Mass stage: flyby mass measurement by inter-satellite ranging (study 03 section 5).

Modules: ``lidar`` (SPAD LIDAR model: direct ranging and two-way ISR noise), ``dual_flyby`` (Eq. 14 dynamics
and the Eq. 15-16 mass fit), ``stage`` (the stage tables).
"""
