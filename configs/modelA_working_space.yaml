# Model A on the free quarter car with the suspension working space bounded
# (issue 20's demonstration of a new constraint kind): the Table 4-1 study
# (peak wheel-ground relative position over 12-16 Hz, |XL/δ| <= 2,
# Ar <= 5/8·Ap) with the body and wheel moving, and the peak relative motion
# |X2 - X1|/|Xr| over 0.1-30 Hz at most 7.15, below the baseline's 7.20 (at
# the body mode, 1.59 Hz): unbounded, the optimum gains 11.9 % and uses 7.19.
study: modelA_working_space
description: Model A on the free quarter car, suspension working space |X2 - X1|/|Xr| <= 7.15
model: modelA
vehicle: free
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
  travel_ratio: {limit: 2}
  rod_area: {k: 0.625}
  working_space: {limit: 7.15}  # over the grid's range, 0.1-30 Hz
grid: {range_hz: [0.1, 30], points: 100, band_points: 41}
multistart: {starts: 32, seed: 1}
reference:
  source: thesis Table 4-1 optimum (a grounded-chassis design), evaluated here on the free quarter car
  optimum: {AL: 0.0015388, Ap: 0.0023939, Ar: 0.0010000, CL: 0.0013102, kB: 9882.7, mL: 0.5, RL: 6284800}
