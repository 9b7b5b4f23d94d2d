# Model C: no gas spring (thesis Sections 4.2, 4.6; derived from Model A's elements: the rod volume is taken by the decoupler compliance alone).
# The Table 4-1 study: peak wheel-ground relative position over 12-16 Hz,
# |XL/δ| <= 2, Ar <= 5/8·Ap; Rh by the quasi-static damping rule.
study: modelC
description: Model C (no gas spring), Table 4-1 study
model: modelC
vehicle: grounded
tuned:
  AL: [0.001, 0.1]          # m^2
  Ap: [7.0e-4, 0.004]       # m^2
  Ar: [2.0e-5, 0.001]       # m^2
  CL: [2.0e-10, 0.02]       # m^5/N
  mL: [0, 0.5]              # kg
  RL: [150, 4.0e8]          # N·s/m^5
objective:
  metric: relative_position
  band_hz: [12, 16]
  aggregate: max
constraints:
  travel_ratio: {limit: 2}
  rod_area: {k: 0.625}
grid: {range_hz: [0.1, 30], points: 100, band_points: 41}
multistart: {starts: 32, seed: 1}
