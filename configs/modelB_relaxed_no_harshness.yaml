# Model B corrected with the decoupler mass relaxed to 1 kg and no harshness
# bound: the looser problem of configs/modelB_relaxed.yaml, so its optimum
# must be at least as good (configs/related.yaml; the campaign checks it).
study: modelB_relaxed_no_harshness
description: Model B corrected, mL up to 1 kg, harshness not bounded (the looser problem of modelB_relaxed)
model: modelB
variant: corrected
vehicle: grounded
tuned:                      # Table 4-6 bounds (SI units)
  AL: [0.001, 0.1]          # m^2
  Ap: [7.0e-4, 0.004]       # m^2
  Ar: [2.0e-5, 0.001]       # m^2
  CL: [2.0e-10, 0.02]       # m^5/N
  kT: [10, 10000]           # N/m
  mL: [0, 1.0]              # kg  (relaxed: Table 4-6 has 0.5)
  RL: [150, 4.0e8]          # N·s/m^5
objective:
  metric: relative_position
  band_hz: [1, 29]
  aggregate: max
constraints:
  travel_ratio: {limit: 2}
  rod_area: {k: 0.625}
  harshness: off            # the only difference from modelB_relaxed.yaml
grid: {range_hz: [0.1, 30], points: 100, band_points: 57}
multistart: {starts: 32, seed: 1}
reference:
  source: thesis Table 4-8 (published equations; the thesis prints no optimum for it)
  improvement_pct: {absolute_position: 26.0, absolute_acceleration: 22.6, relative_position: 23.7}
