# Embodiment C (no gas spring, thesis Fig. 4-3 c) declared by its root
# equations: Model A's elements without the dividing piston, so the rod
# volume goes to the decoupler compliance alone. Equal to the built-in
# `model: modelC` to 1e-9 in the tests.
name: modelC_declared
title: Model C, no gas spring (declared in YAML)
source: thesis Section 4.2, Fig. 4-3 c)
parameters:
  AL:  {unit: m^2, default: 0.0015388}
  Ap:  {unit: m^2, default: 0.0023939}
  Ar:  {unit: m^2, default: 0.0010000}
  CL:  {unit: m^5/N, default: 0.0013102}
  mL:  {unit: kg, default: 0.5, sign: nonnegative}
  RL:  {unit: N·s/m^5, default: 6284800}
  rho: {unit: kg/m^3, default: 1000}
normalised: {name: Rh, unit: N·s/m^5}
unknowns: [Vh, PT, PB, VL, PL, XL]
equations:
  - Vh = (Ap - Ar)*(x2 - x1)
  - PB - PT = Rh*s*Vh
  - Ap*(x2 - x1) = Vh + VL                  # the cylinder bottom is rigid
  - PB - PL = (mL/AL^2*s^2 + RL*s)*VL
  - CL*PL = VL
  - VL = AL*XL
outputs:
  F1: Ap*PB - (Ap - Ar)*PT
  F2: Ap*PB - (Ap - Ar)*PT
  XL: XL
travel: [XL]
validity:
  Rh >= 0: Rh*(Ap - Ar)^2/b12
  Ar < Ap: (Ap - Ar)/Ap
