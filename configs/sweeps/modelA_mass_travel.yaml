# The thesis' relaxed-constraint question as a surface (Section 4.4.7):
# Model A's improvement against the decoupler-mass limit and the travel limit.
sweep: modelA_mass_travel
base: ../modelA.yaml
mode: optimise
set: {multistart: {starts: 16}}
axes:
  - {key: tuned.mL.upper, values: [0.25, 0.5, 0.75, 1.0]}
  - {key: constraints.travel_ratio.limit, values: [1, 2, 3]}
