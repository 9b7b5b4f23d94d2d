# Model A, relaxed decoupler travel (thesis Section 4.4.7, Eq. 4.17, Table 4-4):
# as configs/modelA.yaml, but |XL/δ| <= 3.
study: modelA_travel
description: Model A with decoupler travel ratio up to 3 (thesis Eq. 4.17, Table 4-4)
model: modelA
vehicle: grounded
tuned:                      # Table 4-1 bounds (SI units)
  AL: [0.001, 0.1]          # m^2
  Ap: [7.0e-4, 0.004]       # m^2
  Ar: [2.0e-5, 0.001]       # m^2
  CL: [2.0e-10, 0.02]       # m^5/N
  kB: [10, 10000]           # N/m
  mL: [0, 0.5]              # kg
  RL: [150, 4.0e8]          # N·s/m^5
objective:
  metric: relative_position
  band_hz: [12, 16]
  aggregate: max
constraints:
  travel_ratio: {limit: 3}  # relaxed (Eq. 4.17), over the whole grid
  rod_area: {k: 0.625}
grid: {range_hz: [0.1, 30], points: 100, band_points: 41}
multistart: {starts: 32, seed: 1}   # 96 candidates screened, 32 solved
reference:
  source: thesis Table 4-4 (the thesis prints no optimum for it)
  improvement_pct: {absolute_position: 14.7, absolute_acceleration: 15.6, relative_position: 15.1}
