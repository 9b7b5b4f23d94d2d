# Model A, the Table 4-1 study with an NVH bound: harshness (max |D|/|D_baseline|
# over 30-150 Hz) <= 1 + 0.01, as on by default for Model B.
study: modelA_nvh
description: Model A, Table 4-1 study with harshness bounded (dynamic stiffness over 30-150 Hz <= 1.01 x baseline)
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
  travel_ratio: {limit: 2}  # over the whole grid, 0.1-30 Hz
  rod_area: {k: 0.625}
  harshness: {epsilon: 0.01, band_hz: [30, 150]}
grid: {range_hz: [0.1, 30], points: 100, band_points: 41}
multistart: {starts: 32, seed: 1}   # 96 candidates screened, 32 solved
reference:
  source: thesis Tables 4-1 and 4-2
  improvement_pct: {absolute_position: 9.4, absolute_acceleration: 9.5, relative_position: 9.2}
  travel_ratio_max: 2.0
  optimum: {AL: 0.0015388, Ap: 0.0023939, Ar: 0.0010000, CL: 0.0013102, kB: 9882.7, mL: 0.5, RL: 6284800}
