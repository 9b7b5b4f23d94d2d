# The external hydromount study of configs/external.yaml made fair: the mount
# rubber damping br is fixed so that the assembly keeps the baseline quasi-static
# damping b12 (the printed br = 1e5 kg/s gives it about 4x), like Rh of the
# internal models. The thesis has no such case.
study: external_fair
description: External hydromount with br fixed by the quasi-static damping rule (fair comparison), Table 3-4 bounds
model: external
variant: normalised         # br fixed so the assembly damps b12 at low frequency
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
grid: {range_hz: [0.1, 30], points: 100, band_points: 41}
multistart: {starts: 16, seed: 1}
reference:
  source: thesis Tables 3-4 and 3-5 (computed with the printed br, i.e. the published variant)
  improvement_pct: {body_acceleration: 4.3, relative_position: 3.6}
  optimum: {C1: 5.0098e-10, md: 0.1264}
