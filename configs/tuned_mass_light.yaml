# The lightly damped twin of configs/tuned_mass.yaml: the same declared model
# (configs/models/tuned_mass.yaml, baseline dashpot plus a tuned-mass absorber
# on the wheel), chassis grounded, but a small absorber (ma = 1 kg, mass ratio
# 0.033) and a designer's small damper, ca in [1, 5] N·s/m. The min-max has ca
# at its upper bound (damping ratio ca/(2*sqrt(ka*ma)) ~ 0.030) and ka still
# equalising two band peaks (~12.3 and ~15.2 Hz) whose half-power widths
# (~1.2 and ~2.6 Hz) are only a few band-grid steps (0.5 Hz): the best design
# on the 41-point grid is ~1.1 % above the continuous min-max there, so only
# an optimiser that works on the continuous frequency reaches the 1e-4 that
# tests/test_minmax_reference.py asks for.
study: tuned_mass_light
description: Light tuned-mass absorber with a small damper, min-max of |X2/Xr - 1| over 5-25 Hz (independent reference)
model: models/tuned_mass.yaml
vehicle: grounded
fixed:
  ma: 1.0                   # kg, mass ratio 0.033
tuned:
  ka: [5.0e3, 1.0e5]        # N/m (the absorber tuned alone: 13.8 Hz at 7.5 kN/m)
  ca: [1, 5]                # N·s/m, a small damper: the min-max sits at 5
objective:
  metric: relative_position
  band_hz: [5, 25]
  aggregate: max
grid: {range_hz: [0.1, 30], points: 100, band_points: 41}
multistart: {starts: 16, seed: 1}
