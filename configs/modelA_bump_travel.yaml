# Model A on the free quarter car with the decoupler's peak travel over the
# 50 mm bump (physics.events) bounded: the Table 4-1 study (peak wheel-ground
# relative position over 12-16 Hz, |XL/δ| <= 2, Ar <= 5/8·Ap) with the body
# and wheel moving, and XL_peak_m <= 0.07 m (docs/events.md). The optimum
# without it uses 0.0819 m (objective 3.8865); with it 3.9939, the limit active.
# The search is reduced to 8 screened starts, no unscreened or tunnelling
# starts: IPOPT runs on a limited-memory Hessian here (the event rows' exact
# one is too dear), at ~0.07 s an iteration and up to 1000 iterations a start.
study: modelA_bump_travel
description: Model A on the free quarter car, decoupler peak travel over the 50 mm bump <= 70 mm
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
  event: {event: bump, metric: XL_peak_m, limit: 0.07}
grid: {range_hz: [0.1, 30], points: 100, band_points: 41}
multistart: {starts: 8, seed: 1, unscreened: 0, tunnelling: 0}   # 3 of 8 reach the optimum
