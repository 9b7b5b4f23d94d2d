# Model A, relaxed decoupler mass (thesis Section 4.4.7, Table 4-3): as
# configs/modelA.yaml, but mL may reach 1 kg.
study: modelA_mass
description: Model A with mL allowed up to 1 kg (thesis Table 4-3)
model: modelA
vehicle: grounded
tuned:                      # Table 4-1 bounds (SI units)
  AL: [0.001, 0.1]          # m^2
  Ap: [7.0e-4, 0.004]       # m^2
  Ar: [2.0e-5, 0.001]       # m^2
  CL: [2.0e-10, 0.02]       # m^5/N
  kB: [10, 10000]           # N/m
  mL: [0, 1.0]              # kg  (relaxed: Table 4-1 has 0.5)
  RL: [150, 4.0e8]          # N·s/m^5
objective:
  metric: relative_position
  band_hz: [12, 16]
  aggregate: max
constraints:
  travel_ratio: {limit: 2}  # over the whole grid, 0.1-30 Hz
  rod_area: {k: 0.625}
grid: {range_hz: [0.1, 30], points: 100, band_points: 41}
multistart: {starts: 32, seed: 1}   # 96 candidates screened, 32 solved
reference:
  source: thesis Table 4-3 (the thesis prints no optimum for it)
  improvement_pct: {absolute_position: 13.9, absolute_acceleration: 14.6, relative_position: 14.1}
