# Robustness of the thesis' Table 4-1 optimum over ±20 % unsprung mass and
# tyre stiffness (evaluate cases: the design is fixed, the vehicle varies).
# Sweeping b12 would also move Rh, by the quasi-static normalisation.
sweep: modelA_robustness
base: ../modelA.yaml
mode: evaluate
params: thesis
axes:
  - {key: fixed.m2, grid: {from: 24, to: 36, points: 5}}
  - {key: fixed.k2r, grid: {from: 152000, to: 228000, points: 5}}
