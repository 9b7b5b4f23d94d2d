# configs/modelA_robust.yaml with the cases aggregated by their mean instead of their worst: one absorber
# for the nominal vehicle and the four corners of ±20 % unsprung mass m2 and tyre stiffness k2r (grounded
# chassis), minimising the weighted mean over the cases of each case's peak wheel-ground relative position
# over 12-16 Hz divided by its own baseline's peak, Σ w_c·peak_c/baseline_peak_c. Every case weighs 1 here
# (the weights are normalised to sum 1: a fifth each); give cases.nominal_weight or cases.grid_weights
# (by case name, e.g. m2+20%_k2r-20%) to weigh a vehicle more. The mean trades the worst case for the
# others: a better average, a worse worst case than modelA_robust's. Every constraint holds in every case;
# Rh follows the rule on the nominal vehicle.
study: modelA_robust_mean
description: Model A, Table 4-1 bounds and constraints, the mean over m2 and k2r ±20 %
model: modelA
vehicle: grounded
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
  aggregate: max            # over frequencies: each case's peak
constraints:
  travel_ratio: {limit: 2}  # over the whole grid, 0.1-30 Hz
  rod_area: {k: 0.625}
grid: {range_hz: [0.1, 30], points: 100, band_points: 41}
multistart: {starts: 32, seed: 1}
cases:                      # the unsprung mass and the tyre ±20 %: the nominal and the four corners
  aggregate: mean           # over cases: the weighted mean of the ratios (max: the worst case)
  grid: {m2: {span: 0.2}, k2r: {span: 0.2}}
reference:
  source: thesis Tables 4-1 and 4-2 (the nominal vehicle's optimum)
  optimum: {AL: 0.0015388, Ap: 0.0023939, Ar: 0.0010000, CL: 0.0013102, kB: 9882.7, mL: 0.5, RL: 6284800}
