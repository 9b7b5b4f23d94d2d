# Model B (vertical decoupler), thesis Section 4.5: the Table 4-6 study with the
# corrected (passive) equations. Chassis grounded; minimise the peak wheel-ground
# relative position over 1-29 Hz (Section 4.5.4) with |XL/X2| <= 2 and
# Ar <= 5/8·Ap as for Model A, and harshness <= 1.01: the dynamic stiffness
# over 30-150 Hz may not exceed the baseline's by more than 1 %, so that no
# improvement is bought with high-frequency harshness (thesis Fig. 1-1).
study: modelB
description: Model B corrected, Table 4-6 bounds, harshness bounded (thesis Tables 4-6, 4-7)
model: modelB
variant: corrected
vehicle: grounded
tuned:                      # Table 4-6 bounds (SI units)
  AL: [0.001, 0.1]          # m^2
  Ap: [7.0e-4, 0.004]       # m^2
  Ar: [2.0e-5, 0.001]       # m^2
  CL: [2.0e-10, 0.02]       # m^5/N
  kT: [10, 10000]           # N/m
  mL: [0, 0.5]              # kg
  RL: [150, 4.0e8]          # N·s/m^5
objective:
  metric: relative_position
  band_hz: [1, 29]
  aggregate: max
constraints:
  travel_ratio: {limit: 2}
  rod_area: {k: 0.625}
  harshness: {epsilon: 0.01, band_hz: [30, 150]}
grid: {range_hz: [0.1, 30], points: 100, band_points: 57}
multistart: {starts: 32, seed: 1}
reference:
  source: thesis Tables 4-6 and 4-7 (made with the published, non-passive equations)
  improvement_pct: {absolute_position: 12.0, absolute_acceleration: 9.1, relative_position: 11.1}
  travel_ratio_max: 2.0
  optimum: {AL: 0.0018211, Ap: 0.0025799, Ar: 0.0000200, CL: 0.0057348, kT: 5011.6, mL: 0.5, RL: 3.9990e7}
