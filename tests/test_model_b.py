"""Model B, published and corrected, against an independent NumPy solve of
Eqs. 4.20-4.24; passivity of the corrected variant and non-passivity of the
published one; the quasi-static rule; Table 4-7 reproduced."""

from dataclasses import replace

import numpy as np
import pytest
from independent import model_b_solve, random_model_b

from dampopt import load_study
from dampopt.optimise.runner import evaluate
from dampopt.models import ModelB
from dampopt.physics.response import port_response

FREQS = np.geomspace(0.01, 1000.0, 400)


def with_rh(model, p):
    return {k: float(v) for k, v in model.normalise(p).items()}


@pytest.fixture(scope="module")
def params():
    rng = np.random.default_rng(4520)
    return [random_model_b(rng) for _ in range(20)]


@pytest.mark.slow
@pytest.mark.parametrize("variant", ["published", "corrected"])
def test_model_b_matches_numpy_root_equations(params, variant):
    model = ModelB(variant)
    for p in params:
        p = with_rh(model, p)
        Z, T = port_response(model, p, FREQS)
        F2, F1, travel = model_b_solve(p, FREQS, published=variant == "published")
        np.testing.assert_allclose(Z[1, 1], F2, rtol=1e-9)
        np.testing.assert_allclose(Z[0, 1], F1, rtol=1e-9)
        np.testing.assert_allclose(T[1], travel, rtol=1e-9)
        assert not np.allclose(F1, F2)  # the decoupler mass moves along the axis
        F2x1, F1x1, travel_x1 = model_b_solve(p, FREQS, variant == "published", x1=1.0, x2=0.0)
        np.testing.assert_allclose(Z[1, 0], F2x1, rtol=1e-9)
        np.testing.assert_allclose(Z[0, 0], F1x1, rtol=1e-9)
        np.testing.assert_allclose(T[0], travel_x1, rtol=1e-9)


def two_port_min_eig(p, published):
    """λ_min of the Hermitian form of the power absorbed, per ω (N·s/m), with
    forces applied on the absorber f = [−F1, F2] (independent solve)."""
    F2a, F1a, _ = model_b_solve(p, FREQS, published, x1=1.0, x2=0.0)
    F2b, F1b, _ = model_b_solve(p, FREQS, published, x1=0.0, x2=1.0)
    G = np.stack([np.stack([-F1a, -F1b], -1), np.stack([F2a, F2b], -1)], -2)  # N×2×2
    H = (G - np.conj(np.swapaxes(G, 1, 2))) / 2j
    lam = np.linalg.eigvalsh(H)
    return lam[:, 0] / (2 * np.pi * FREQS), np.abs(lam).max(axis=1) / (2 * np.pi * FREQS)


def test_corrected_model_b_is_passive_and_keeps_b12(params):
    model = ModelB("corrected")
    for p in params:
        p = with_rh(model, p)
        if p["Rh"] < 0:
            continue
        # grounded one-port check from the independent solve
        F2, _, _ = model_b_solve(p, FREQS, published=False)
        assert np.all(F2.imag >= -1e-9 * np.abs(F2)), "corrected Model B delivers power"
        lam, scale = two_port_min_eig(p, published=False)
        assert np.all(lam >= -1e-9 * scale), "corrected Model B delivers power through its two ports"
        D, _, _ = model_b_solve(p, np.array([1e-5]), published=False)
        assert D.imag[0] / (2 * np.pi * 1e-5) == pytest.approx(p["b12"], rel=1e-5)


def test_published_model_b_is_not_passive(root):
    study = load_study(root / "configs/modelB_published.yaml")
    p = {**study.values, **study.reference["optimum"]}
    p = with_rh(study.model, p)
    F2, _, _ = model_b_solve(p, np.array([0.1]), published=True)
    assert F2.imag[0] / (2 * np.pi * 0.1) == pytest.approx(-499, abs=2)  # the note's −499 N·s/m


def test_table_4_7_reproduced_with_published_equations(root):
    study = load_study(root / "configs/modelB_published.yaml")
    v = evaluate(study, study.reference["optimum"]).verification
    assert v.improvement_pct["absolute_position"] == pytest.approx(12.0, abs=0.1)
    assert v.improvement_pct["absolute_acceleration"] == pytest.approx(9.1, abs=0.1)
    assert v.improvement_pct["relative_position"] == pytest.approx(11.1, abs=0.1)
    travel = v.measured["travel_ratio"]
    assert travel.value == pytest.approx(2.00, abs=0.01) and 10.3 < travel.at_hz < 10.9
    assert v.passive["passive"] is False


def test_corrected_rh_equals_published_rule_at_table_4_6(root):
    study = load_study(root / "configs/modelB.yaml")
    p = {**study.values, **study.reference["optimum"]}
    corrected = with_rh(ModelB("corrected"), p)["Rh"]
    published = with_rh(ModelB("published"), p)["Rh"]
    assert corrected == pytest.approx(published, rel=5e-5)  # the note: equal to 3e-5


@pytest.mark.slow
def test_corrected_study_holds_harshness_and_b12(root):
    from dampopt.optimise.runner import optimise

    study = load_study(root / "configs/modelB.yaml")
    assert {c.quantity.key: c.limit for c in study.constraints}["harshness"] == 1.01
    assert study.model.variant == "corrected"
    out = optimise(study.searching(unscreened=4, tunnelling=8), workers=1, starts=8)
    v = out.verification
    assert v.feasible, v.violations
    assert v.measured["harshness"].value <= 1.01 * (1 + 1e-6)
    assert v.passive["passive"]
    assert v.derived["quasi_static_damping"] == pytest.approx(500, rel=1e-6)
    # its one "gain" was the static spring of a locked decoupler (0.85 %); with
    # the coil spring re-specified so that the static rate stays k12 it is gone
    assert v.derived["static_stiffness"] + v.derived["coil_spring"] == pytest.approx(35000, rel=1e-9)
    assert abs(v.improvement_pct["relative_position"]) <= 0.01
