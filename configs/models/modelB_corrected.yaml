# Model B, corrected (passive) variant, declared by its root equations
# (thesis Eqs. 4.20-4.24 with Q_h = +v_T and the compliance on the motion
# relative to the cylinder; see docs/models.md). Equal to the built-in
# `model: modelB` (variant corrected) to 1e-9 in the tests.
name: modelB_declared
title: Model B corrected (declared in YAML)
source: thesis Section 4.5, Eqs. 4.20-4.24, corrected
parameters:
  AL:  {unit: m^2, default: 0.0018211}
  Ap:  {unit: m^2, default: 0.0025799}
  Ar:  {unit: m^2, default: 0.0000200}
  CL:  {unit: m^5/N, default: 0.0057348}
  kT:  {unit: N/m, default: 5011.6}
  mL:  {unit: kg, default: 0.5, sign: nonnegative}
  RL:  {unit: N·s/m^5, default: 3.9990e7}
  rho: {unit: kg/m^3, default: 1000}
normalised: {name: Rh, unit: N·s/m^5}
unknowns: [xT, xL, PT, PB, PL]              # xL absolute, positive down
equations:
  - (Ap - Ar)*(xT - x1) + Ap*(x1 - x2) + AL*(xL + x2) = 0      # v_T + v_B = 0
  - PT*(Ap - Ar) = kT*(xT - x2)                                # gas spring above
  - PB - PT = Rh*s*(Ap - Ar)*(xT - x1)                         # orifice, Q_h = +v_T
  - PB - PL = mL/AL^2*AL*s^2*xL + RL*AL*s*(xL + x2)            # decoupler plate
  - CL*PL = AL*(xL + x2)                                       # compliance, relative motion
outputs:
  F1: PB*Ap - PT*(Ap - Ar)
  F2: (PB - PL)*(Ap - AL) + PL*Ap + AL*RL*AL*s*(xL + x2) - kT*(xT - x2)
  XL: xL + x2
travel: [XL]
validity:
  Rh >= 0: Rh*(Ap - Ar)^2/b12
