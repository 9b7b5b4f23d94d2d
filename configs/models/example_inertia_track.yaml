# A NEW embodiment, as a worked example of a model file: Model A plus a
# hydromount-style inertia track (thesis Section 2.3) through the piston, a
# long narrow passage (fluid inertia It, resistance Rt) in parallel with the
# orifice Rh. Study it with configs/example_inertia_track.yaml.
#
# How it was written (see docs/models.md, "Declaring a model"):
# 1. unknowns are displacements, volumes and pressures, never rates, so the
#    static problem is regular: Vt is the volume through the track;
# 2. two paths in parallel with no static stiffness between them (orifice
#    and track) leave their static split undetermined; writing the track's
#    law minus the orifice's, divided by s, fixes it by their resistances;
# 3. F1 and F2 are the forces on the piston (up) and on the cylinder (down);
# 4. Rh stays the normalised parameter: the quasi-static damping is b12.
name: example_inertia_track
title: Model A with an inertia track through the piston (example)
source: configs/models/example_inertia_track.yaml (new embodiment)
parameters:
  AL:  {unit: m^2, default: 0.0015388}
  Ap:  {unit: m^2, default: 0.0023939}
  Ar:  {unit: m^2, default: 0.0010000}
  CL:  {unit: m^5/N, default: 0.0013102}
  kB:  {unit: N/m, default: 9882.7}
  mL:  {unit: kg, default: 0.5, sign: nonnegative}
  RL:  {unit: N·s/m^5, default: 6284800}
  It:  {unit: kg/m^4, default: 1.0e6, description: fluid inertia of the track}
  Rt:  {unit: N·s/m^5, default: 1.0e9, description: resistance of the track}
  rho: {unit: kg/m^3, default: 1000}
normalised: {name: Rh, unit: N·s/m^5}
unknowns: [Vh, Vt, PT, PB, YB, VL, PL, XL]
equations:
  - (Ap - Ar)*(x2 - x1) = Vh + Vt           # top chamber: fed by orifice and track
  - PB - PT = Rh*s*Vh                       # orifice
  - (It*s + Rt)*Vt - Rh*Vh = 0              # track law minus orifice law, over s
  - Ap*(x2 - x1 + YB) = Vh + Vt + VL        # bottom chamber
  - Ap*PB + kB*YB = 0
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
