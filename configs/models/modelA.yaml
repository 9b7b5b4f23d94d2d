# Model A declared by its root equations (thesis Eqs. 4.1-4.3, in volumes
# relative to the cylinder), to show that a model file gives the built-in
# model: the tests require equality to 1e-9. Use it in a study with
#   model: models/modelA.yaml      (a path relative to the config file)
name: modelA_declared
title: Model A (declared in YAML)
source: thesis Section 4.4, Eqs. 4.1-4.3
parameters:
  AL:  {unit: m^2, default: 0.0015388, description: effective area of the decoupler}
  Ap:  {unit: m^2, default: 0.0023939, description: main piston area}
  Ar:  {unit: m^2, default: 0.0010000, description: piston rod area}
  CL:  {unit: m^5/N, default: 0.0013102, description: decoupler chamber compliance}
  kB:  {unit: N/m, default: 9882.7, description: gas spring below the dividing piston}
  mL:  {unit: kg, default: 0.5, sign: nonnegative, description: decoupler mass}
  RL:  {unit: N·s/m^5, default: 6284800, description: decoupler resistance}
  rho: {unit: kg/m^3, default: 1000, description: fluid density}
normalised: {name: Rh, unit: N·s/m^5}      # fixed so the quasi-static damping is b12
unknowns: [Vh, PT, PB, YB, VL, PL, XL]
equations:
  - Vh = (Ap - Ar)*(x2 - x1)                # top chamber volume
  - PB - PT = Rh*s*Vh                       # orifice
  - Ap*(x2 - x1 + YB) = Vh + VL             # bottom chamber continuity
  - Ap*PB + kB*YB = 0                       # massless dividing piston on the gas spring
  - PB - PL = (mL/AL^2*s^2 + RL*s)*VL       # decoupler inertia and resistance
  - CL*PL = VL                              # decoupler compliance
  - VL = AL*XL                              # decoupler displacement
outputs:
  F1: Ap*PB - (Ap - Ar)*PT                  # on the piston, up
  F2: Ap*PB - (Ap - Ar)*PT                  # on the cylinder, down
  XL: XL
travel: [XL]
validity:
  Rh >= 0: Rh*(Ap - Ar)^2/b12
  Ar < Ap: (Ap - Ar)/Ap
