# Model B corrected with the decoupler mass relaxed to 1 kg (thesis Section
# 4.5.7, Table 4-8); otherwise as configs/modelB.yaml (harshness <= 1.01).
study: modelB_relaxed
description: Model B corrected, mL up to 1 kg, harshness bounded (thesis Table 4-8)
model: modelB
variant: corrected
vehicle: grounded
tuned:                      # Table 4-6 bounds (SI units)
  AL: [0.001, 0.1]          # m^2
  Ap: [7.0e-4, 0.004]       # m^2
  Ar: [2.0e-5, 0.001]       # m^2
  CL: [2.0e-10, 0.02]       # m^5/N
  kT: [10, 10000]           # N/m
  mL: [0, 1.0]              # kg  (relaxed: Table 4-6 has 0.5)
  RL: [150, 4.0e8]          # N·s/m^5
objective:
  metric: relative_position
  band_hz: [1, 29]
  aggregate: max
constraints:
  travel_ratio: {limit: 2}
  rod_area: {k: 0.625}
  harshness: {epsilon: 0.01, band_hz: [30, 150]}
grid: {range_hz: [0.1, 30], points: 100, band_points: 57}
multistart: {starts: 32, seed: 1}
reference:
  source: thesis Table 4-8 (published equations; the thesis prints no optimum for it)
  improvement_pct: {absolute_position: 26.0, absolute_acceleration: 22.6, relative_position: 23.7}
