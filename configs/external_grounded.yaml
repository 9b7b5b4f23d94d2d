# External hydraulic mount with the chassis grounded (thesis Table 3-8), to
# compare with the internal designs of Chapter 4; otherwise as external.yaml.
study: external_grounded
description: External hydromount on the chassis-grounded quarter car (thesis Table 3-8)
model: external
variant: published          # br as printed in Table 3-3 (see docs/models.md)
vehicle: grounded
tuned:
  C1: [3.0e-11, 3.0e-8]     # m^5/N
  md: [0.001, 0.5]          # kg
objective:
  metric: relative_position
  band_hz: [10, 17]
  aggregate: max
  power: 4
constraints:
  travel_ratio: {limit: 10}  # |Xd/Xr|
fairness:                   # reproduces the published table: the absorber's static stiffness
  static_stiffness: free    # adds to k12 as in the thesis (reported, and flagged not fair)
grid: {range_hz: [0.1, 30], points: 100, band_points: 41}
multistart: {starts: 16, seed: 1}
reference:
  source: thesis Table 3-8 (Table 3-4 optimum, chassis grounded)
  improvement_pct: {absolute_position: 3.6, absolute_acceleration: 4.6, relative_position: 3.8}
  optimum: {C1: 5.0098e-10, md: 0.1264}
