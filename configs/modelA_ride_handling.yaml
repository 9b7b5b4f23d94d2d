# The free-vehicle ride–handling trade-off (issue 21): Model A minimising the RMS body
# acceleration (ride) on an ISO 8608 class C road at 20 m/s with the RMS dynamic tyre load
# (road holding) bounded, b12 tuned. b12 is a tuned parameter of the design, held by the same
# rule as always (the decoupler's quasi-static damping equals the design's own b12, its static
# rate held), so that its front is compared with the conventional damper's own front, b12
# varied (the thesis' b12 = 500 N·s/m damps this quarter car at 8 % of critical: retuning the
# damper alone gains most of the ride). Its front:
#   dampopt front configs/modelA_ride_handling.yaml --metric road_rms
study: modelA_ride_handling
description: Model A, RMS body acceleration against RMS tyre load on an ISO 8608 class C road at 20 m/s, b12 tuned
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
  b12: [300, 5000]          # N·s/m, the damping rate of the design (and of the damper it is compared with)
objective:
  metric: body_acceleration
  band_hz: [0.5, 30]
  aggregate: road_rms
constraints:
  travel_ratio: {limit: 2}
  rod_area: {k: 0.625}
  road_rms: {response: tyre_load, limit: 690}   # N: below the 697 N of the damper at its best ride
road: {class: C, speed_m_s: 20, band_hz: [0.5, 30]}
grid: {range_hz: [0.1, 30], points: 100, band_points: 121}
multistart: {starts: 16, seed: 1}
