# Tolerances of `neoflyby diff` for the end-to-end test configuration against tests/expected/summary.json.
# |a - b| <= abs + rel * |b|. Same machine kind and package versions give identical numbers; the slack
# covers round-off from a different BLAS or compiler, not a change of method.
default: {abs: 1.0e-9, rel: 1.0e-7}
columns:
  dv_total_ms: {abs: 1.0e-3, rel: 1.0e-5, unit: m/s}
  dv1_ms: {abs: 1.0e-3, rel: 1.0e-5, unit: m/s}
  dv2_ms: {abs: 1.0e-3, rel: 1.0e-5, unit: m/s}
  subopt_dv_ms: {abs: 1.0e-3, rel: 1.0e-5, unit: m/s}
  tof_days: {abs: 1.0e-4, rel: 1.0e-7, unit: day}
  miss_km: {abs: 0.05, unit: km}
  subopt_miss_km: {abs: 0.05, unit: km}
  collocation_miss_km: {abs: 1.0, rel: 1.0e-3, unit: km}
  m_final_kg: {abs: 1.0e-6, unit: kg}
  subopt_m_final_kg: {abs: 1.0e-6, unit: kg}
ignore_columns: []   # wall-clock columns (*_wall_s) are ignored by default
