# Model A's Table 4-1 study made robust on the free 2-DOF quarter car: one absorber for the nominal
# vehicle (m1 300 kg), the four corners of ±20 % unsprung mass m2 and tyre stiffness k2r, and the body
# laden (m1 360 kg, +20 %) and unladen (255 kg, −15 %). The min–max runs over frequencies and cases: the
# worst case's peak wheel-ground relative position over 12-16 Hz, each case's divided by its own
# baseline's peak; every constraint holds in every case. Rh follows the rule on the nominal vehicle.
study: modelA_robust_free
description: Model A, Table 4-1 bounds and constraints, free vehicle, robust over m2 and k2r ±20 % and the body laden and unladen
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
  travel_ratio: {limit: 2}  # over the whole grid, 0.1-30 Hz
  rod_area: {k: 0.625}
grid: {range_hz: [0.1, 30], points: 100, band_points: 41}
multistart: {starts: 32, seed: 1}
cases:                      # the nominal, the four corners of m2 and k2r ±20 %, the body laden and unladen
  grid: {m2: {span: 0.2}, k2r: {span: 0.2}}
  named:
    - {name: laden, m1: 360}
    - {name: unladen, m1: 255}
reference:
  source: thesis Tables 4-1 and 4-2 (the nominal vehicle's optimum)
  optimum: {AL: 0.0015388, Ap: 0.0023939, Ar: 0.0010000, CL: 0.0013102, kB: 9882.7, mL: 0.5, RL: 6284800}
