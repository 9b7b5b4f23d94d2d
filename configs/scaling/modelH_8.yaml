# Model H (two decouplers) with 8 of its 11 parameters tuned: the growth
# family of benchmarks/iteration_cost.py --growth (issue 19, item 5), the
# study of configs/embodiments/modelH.yaml (Table 4-1) otherwise.
# Members add, in this order, kB, Ar, AL2, mL2, RL2, CL2 to AL, Ap, CL, mL, RL.
# Fixed at the model's defaults (modelH), the thesis' Model A optimum (Table 4-2;
# the second decoupler a copy of the first, mL2 at its 0.25 kg bound), so that
# every member is a feasible Model H study with the optimum's design in reach:
#   mL2 = 0.25 kg, RL2 = 6 284 800 N·s/m^5, CL2 = 0.0013102 m^5/N.
study: modelH_8
description: Model H (two decouplers), 8 tuned parameters, Table 4-1 study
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
objective:
  metric: relative_position
  band_hz: [12, 16]
  aggregate: max
constraints:
  travel_ratio: {limit: 2}
  rod_area: {k: 0.625}
grid: {range_hz: [0.1, 30], points: 100, band_points: 41}
multistart: {starts: 32, seed: 1}
