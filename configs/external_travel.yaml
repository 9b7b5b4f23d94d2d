# External hydraulic mount, "more decoupler travel" (thesis Tables 3-6, 3-7):
# as configs/external.yaml with |Xd/Xr| <= 18.5.
study: external_travel
description: External hydromount with more decoupler travel, |Xd/Xr| <= 18.5 (thesis Tables 3-6, 3-7)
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
  travel_ratio: {limit: 18.5}  # |Xd/Xr|, the "more travel" case
fairness:                   # reproduces the published table: the absorber's static stiffness
  static_stiffness: free    # adds to k12 as in the thesis (reported, and flagged not fair)
grid: {range_hz: [0.1, 30], points: 100, band_points: 41}
multistart: {starts: 16, seed: 1}
reference:
  source: thesis Tables 3-6 and 3-7
  improvement_pct: {body_acceleration: 21.6, relative_position: 17.5}
  travel_ratio_max: 18
  optimum: {C1: 2.0509e-10, md: 0.3193}
