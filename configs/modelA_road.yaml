# Model A optimised for a real road rather than a band peak (issue 4): the RMS
# body acceleration of the free 2-DOF quarter car on an ISO 8608 class C road
# at 20 m/s over 0.5-30 Hz, with the Table 4-1 bounds and constraints.
study: modelA_road
description: Model A, RMS body acceleration on an ISO 8608 class C road at 20 m/s (free quarter car)
model: modelA
vehicle: free
tuned:
  AL: [0.001, 0.1]          # m^2
  Ap: [7.0e-4, 0.004]       # m^2
  Ar: [2.0e-5, 0.001]       # m^2
  CL: [2.0e-10, 0.02]       # m^5/N
  kB: [10, 10000]           # N/m
  mL: [0, 0.5]              # kg
  RL: [150, 4.0e8]          # N·s/m^5
objective:
  metric: body_acceleration
  band_hz: [0.5, 30]
  aggregate: road_rms
constraints:
  travel_ratio: {limit: 2}
  rod_area: {k: 0.625}
road: {class: C, speed_m_s: 20, band_hz: [0.5, 30]}
grid: {range_hz: [0.1, 30], points: 100, band_points: 121}
multistart: {starts: 32, seed: 1}   # the best is found by 2-3 starts in 64: 16 starts miss it in 3 of 8 seeds
