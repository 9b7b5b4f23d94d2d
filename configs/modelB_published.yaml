# Model B exactly as published (thesis Eqs. 4.20-4.24, Table 4-6), for the
# reproduction of Table 4-7: Rh = b12/(Ap-Ar)^2 as in the thesis and no
# harshness bound. These equations are NOT passive (the orifice flow sign
# error, see docs/models.md): the absorber delivers power below ~3 Hz, and an
# optimiser exploits that negative damping. Use configs/modelB.yaml for design.
study: modelB_published
description: Model B as published (non-passive), thesis Tables 4-6 and 4-7
model: modelB
variant: published
vehicle: grounded
tuned:
  AL: [0.001, 0.1]
  Ap: [7.0e-4, 0.004]
  Ar: [2.0e-5, 0.001]
  CL: [2.0e-10, 0.02]
  kT: [10, 10000]
  mL: [0, 0.5]
  RL: [150, 4.0e8]
objective:
  metric: relative_position
  band_hz: [1, 29]
  aggregate: max
constraints:
  travel_ratio: {limit: 2}
  rod_area: {k: 0.625}
  harshness: off
fairness:                   # reproduces the published table: the absorber's static stiffness
  static_stiffness: free    # adds to k12 as in the thesis (reported, and flagged not fair)
grid: {range_hz: [0.1, 30], points: 100, band_points: 57}
multistart: {starts: 32, seed: 1}
reference:
  source: thesis Tables 4-6 and 4-7
  improvement_pct: {absolute_position: 12.0, absolute_acceleration: 9.1, relative_position: 11.1}
  travel_ratio_max: 2.0
  optimum: {AL: 0.0018211, Ap: 0.0025799, Ar: 0.0000200, CL: 0.0057348, kT: 5011.6, mL: 0.5, RL: 3.9990e7}
