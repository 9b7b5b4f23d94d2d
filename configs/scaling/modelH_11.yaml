# Model H (two decouplers) with 11 of its 11 parameters tuned: the growth
# family of benchmarks/iteration_cost.py --growth (issue 19, item 5), the
# study of configs/embodiments/modelH.yaml (Table 4-1) otherwise.
# Members add, in this order, kB, Ar, AL2, mL2, RL2, CL2 to AL, Ap, CL, mL, RL.
# Nothing fixed: configs/embodiments/modelH.yaml's study.
study: modelH_11
description: Model H (two decouplers), 11 tuned parameters, Table 4-1 study
model: modelH
vehicle: grounded
tuned:
  AL: [0.001, 0.1]          # m^2
  Ap: [7.0e-4, 0.004]       # m^2
  CL: [2.0e-10, 0.02]       # m^5/N
  mL: [0, 0.25]             # kg
  RL: [150, 4.0e8]          # N·s/m^5
  kB: [10, 10000]           # N/m
  Ar: [2.0e-5, 0.001]       # m^2
  AL2: [0.001, 0.1]         # m^2
  mL2: [0, 0.25]            # kg
  RL2: [150, 4.0e8]         # N·s/m^5
  CL2: [2.0e-10, 0.02]      # m^5/N
objective:
  metric: relative_position
  band_hz: [12, 16]
  aggregate: max
constraints:
  travel_ratio: {limit: 2}
  rod_area: {k: 0.625}
grid: {range_hz: [0.1, 30], points: 100, band_points: 41}
multistart: {starts: 32, seed: 1}
