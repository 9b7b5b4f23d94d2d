# A min-max with a true answer computed independently: the baseline dashpot
# plus a tuned-mass absorber on the wheel (configs/models/tuned_mass.yaml),
# chassis grounded, ka and ca tuned for the peak wheel-ground relative
# position over 5-25 Hz (wheel hop ~13.8 Hz). The optimum has two equal band
# peaks (Den Hartog-like, ~12.0 and ~15.7 Hz), neither of which needs to sit
# on the 41-point band grid: tests/test_minmax_reference.py requires the
# result to equal the continuous-frequency min-max from NumPy/SciPy.
study: tuned_mass
description: Tuned-mass absorber on the wheel, min-max of |X2/Xr - 1| over 5-25 Hz (independent reference)
model: models/tuned_mass.yaml
vehicle: grounded
fixed:
  ma: 3.0                   # kg, a small absorber (mass ratio 0.1)
tuned:
  ka: [5.0e3, 1.0e5]        # N/m (the absorber tuned alone: 13.8 Hz at 22.5 kN/m)
  ca: [1, 200]              # N·s/m
objective:
  metric: relative_position
  band_hz: [5, 25]
  aggregate: max
grid: {range_hz: [0.1, 30], points: 100, band_points: 41}
multistart: {starts: 16, seed: 1}
