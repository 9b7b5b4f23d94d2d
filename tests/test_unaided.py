"""The looser Model B problem (no harshness bound) finds, with its default
multistart and without being handed it, an optimum at least as good as the
harshness-bounded one (a file of its own so that the test runner can give it
the other core while test_shipped.py runs)."""

from __future__ import annotations

from pathlib import Path

import pytest

from dampopt import Study

pytestmark = pytest.mark.slow  # every test here takes seconds (docs/development.md)

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def model_b_bounded():
    """modelB_relaxed (harshness ≤ 1.01) with its default multistart."""
    return Study.from_yaml(ROOT / "configs/modelB_relaxed.yaml").optimise(workers=1).objective.value


@pytest.mark.parametrize("seed", [1, 2, 3, 4, 5])
def test_looser_model_b_finds_the_bounded_optimum_unaided(model_b_bounded, seed):
    """With harshness off, modelB_relaxed's default multistart used to stop
    at a worse basin (0.97 %) than the harshness-bounded optimum, which is
    feasible for it. Now its default run, with no initial points, reaches an
    objective at least as good, for seeds 1–5."""
    bounded = model_b_bounded
    assert bounded == pytest.approx(4.3743, rel=1e-4)
    study = Study.from_yaml(ROOT / "configs/modelB_relaxed_no_harshness.yaml")
    assert "harshness" not in [c.quantity.key for c in study.spec.constraints] and not study.spec.initial_points
    value = study.with_overrides({"multistart.seed": seed}).optimise(workers=1).objective.value
    assert value <= bounded * (1 + 1e-6), (value, bounded)
