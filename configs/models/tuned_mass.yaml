# The baseline dashpot b12 between body and wheel plus a tuned-mass absorber
# on the wheel: a mass ma hung from the wheel (cylinder side, x2) by a spring
# ka and a dashpot ca. With the chassis grounded the wheel sees
#   Z22 = b12*s + ma*s^2*(ka + ca*s)/(ma*s^2 + ka + ca*s),
# and the TMD is not a one-port between body and wheel: F1 carries the dashpot
# only. At low frequency the absorber mass moves with the wheel, so the TMD
# adds no quasi-static damping (Im Z_tmd/w -> 0): the damping stays b12 and no
# orifice needs normalising. Used by configs/tuned_mass.yaml,
# configs/tuned_mass_light.yaml (a light absorber, ca on its bound) and
# tests/test_minmax_reference.py (a min-max with an independent reference).
name: tuned_mass
title: Baseline dashpot plus a tuned-mass absorber on the wheel
source: classical tuned-mass damper (Den Hartog), declared in YAML
parameters:
  ma: {unit: kg, default: 3.0, sign: nonnegative, description: absorber mass}
  ka: {unit: N/m, default: 22500, sign: nonnegative, description: absorber spring rate}
  ca: {unit: N·s/m, default: 20, sign: nonnegative, description: absorber damping rate}
normalised: none            # no orifice to normalise: the damping stays b12 by itself
unknowns: [xa]
equations:
  - ma*s^2*xa = ka*(x2 - xa) + ca*s*(x2 - xa)   # the absorber mass, xa absolute, up
outputs:
  F1: b12*s*(x2 - x1)                            # on the body, up: the dashpot only
  F2: b12*s*(x2 - x1) + ka*(x2 - xa) + ca*s*(x2 - xa)   # on the wheel, down
validity:
  ma >= 0: ma
  ka >= 0: ka
  ca >= 0: ca
