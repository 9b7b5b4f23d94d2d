# External hydraulic mount (thesis Chapter 3): C1 and md tuned within the
# Table 3-4 bounds on the free 2-DOF quarter car, peak wheel-ground relative
# position over 10-17 Hz (taken to the 4th power in the thesis, which does not
# change a min-max optimum). The thesis stopped its optimiser by hand at a
# decoupler-to-road ratio of about 10; the travel constraint states that.
study: external
description: External hydromount, C1 and md tuned, |Xd/Xr| <= 10 (thesis Tables 3-4, 3-5)
model: external
variant: published          # br as printed in Table 3-3 (see docs/models.md)
vehicle: free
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
  source: thesis Tables 3-4 and 3-5
  improvement_pct: {body_acceleration: 4.3, relative_position: 3.6}
  travel_ratio_max: 10
  optimum: {C1: 5.0098e-10, md: 0.1264}
