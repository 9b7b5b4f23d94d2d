# Related studies: each pair is the same objective where `relaxed` loosens a
# bound of `strict` (or, with `equal: true`, states the same problem another
# way), so its optimum can never be worse. The thesis campaign
# (studies/reproduce_thesis.py) seeds each study with the optima of its
# related studies from the same run, both ways, and fails if
#   objective(relaxed) > objective(strict) * (1 + 1e-6)
# (for equal pairs, either way); tests/test_related.py checks the same.
pairs:
  - {strict: modelA, relaxed: modelA_mass, what: "mL <= 0.5 kg -> 1 kg"}
  - {strict: modelA, relaxed: modelA_travel, what: "travel ratio <= 2 -> 3"}
  - {strict: modelA_mass, relaxed: modelA_relaxed, what: "travel ratio <= 2 -> 3"}
  - {strict: modelA_travel, relaxed: modelA_relaxed, what: "mL <= 0.5 kg -> 1 kg"}
  - {strict: modelA_nvh, relaxed: modelA, what: "harshness <= 1.01 -> off"}
  - {strict: modelA, relaxed: modelA_declared, equal: true, what: "built-in Model A -> declared in YAML"}
  - {strict: modelB, relaxed: modelB_relaxed, what: "mL <= 0.5 kg -> 1 kg"}
  - {strict: modelB_relaxed, relaxed: modelB_relaxed_no_harshness, what: "harshness <= 1.01 -> off"}
  - {strict: external, relaxed: external_travel, what: "travel ratio |Xd/Xr| <= 10 -> 18.5"}
