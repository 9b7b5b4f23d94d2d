# Model H: two decouplers (thesis Sections 4.2, 4.6; derived from Model A's elements: two decouplers on the bottom chamber, each up to 0.25 kg (0.5 kg in all, as Model A)).
# The Table 4-1 study: peak wheel-ground relative position over 12-16 Hz,
# |XL/δ| <= 2, Ar <= 5/8·Ap; Rh by the quasi-static damping rule.
study: modelH
description: Model H (two decouplers), Table 4-1 study
model: modelH
vehicle: grounded
tuned:
  AL: [0.001, 0.1]          # m^2
  Ap: [7.0e-4, 0.004]       # m^2
  Ar: [2.0e-5, 0.001]       # m^2
  CL: [2.0e-10, 0.02]       # m^5/N
  kB: [10, 10000]           # N/m
  mL: [0, 0.25]             # kg
  RL: [150, 4.0e8]          # N·s/m^5
  AL2: [0.001, 0.1]         # m^2
  CL2: [2.0e-10, 0.02]      # m^5/N
  mL2: [0, 0.25]            # kg
  RL2: [150, 4.0e8]         # N·s/m^5
objective:
  metric: relative_position
  band_hz: [12, 16]
  aggregate: max
constraints:
  travel_ratio: {limit: 2}
  rod_area: {k: 0.625}
grid: {range_hz: [0.1, 30], points: 100, band_points: 41}
multistart: {starts: 32, seed: 1}
