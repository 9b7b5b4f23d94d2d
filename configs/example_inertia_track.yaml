# The example embodiment of configs/models/example_inertia_track.yaml (Model A
# plus an inertia track through the piston) on the Table 4-1 study, with the
# track's inertia and resistance tuned too. Rh enters the quasi-static damping in parallel with the
# track's Rt, not affinely, so the study holds the damping rule (= b12) as an equality of its NLP, Rh
# one of its variables (docs/models.md).
study: example_inertia_track
description: Model A with an inertia track (a user-defined model), Table 4-1 study
model: models/example_inertia_track.yaml
vehicle: grounded
tuned:
  AL: [0.001, 0.1]          # m^2
  Ap: [7.0e-4, 0.004]       # m^2
  Ar: [2.0e-5, 0.001]       # m^2
  CL: [2.0e-10, 0.02]       # m^5/N
  kB: [10, 10000]           # N/m
  mL: [0, 0.5]              # kg
  RL: [150, 4.0e8]          # N·s/m^5
  It: [1.0e4, 1.0e9]        # kg/m^4
  Rt: [1.0e6, 1.0e11]       # N·s/m^5
objective:
  metric: relative_position
  band_hz: [12, 16]
  aggregate: max
constraints:
  travel_ratio: {limit: 2}
  rod_area: {k: 0.625}
  # not harsher than the baseline above wheel hop: without it a fair design (the damping rule holds)
  # locks the wheel with the track's inertia (|D| 29 000× the baseline's at 150 Hz, 77.9 % "better")
  harshness: {epsilon: 0.01}
grid: {range_hz: [0.1, 30], points: 100, band_points: 41}
multistart: {starts: 32, seed: 1}
