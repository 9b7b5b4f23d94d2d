# Model I: two gas springs (thesis Sections 4.2, 4.6; derived from Model A's elements: Model A plus an upper gas spring kT (as in Model B)).
# The Table 4-1 study: peak wheel-ground relative position over 12-16 Hz,
# |XL/δ| <= 2, Ar <= 5/8·Ap; Rh by the quasi-static damping rule.
study: modelI
description: Model I (two gas springs), Table 4-1 study
model: modelI
vehicle: grounded
tuned:
  AL: [0.001, 0.1]          # m^2
  Ap: [7.0e-4, 0.004]       # m^2
  Ar: [2.0e-5, 0.001]       # m^2
  CL: [2.0e-10, 0.02]       # m^5/N
  kB: [10, 10000]           # N/m
  mL: [0, 0.5]              # kg
  RL: [150, 4.0e8]          # N·s/m^5
  kT: [10, 10000]           # N/m
objective:
  metric: relative_position
  band_hz: [12, 16]
  aggregate: max
constraints:
  travel_ratio: {limit: 2}
  rod_area: {k: 0.625}
grid: {range_hz: [0.1, 30], points: 100, band_points: 41}
multistart: {starts: 32, seed: 1}
