"""Model A and the baseline against an independent NumPy solve of the thesis
root equations, the generic elimination against the closed form, passivity,
and the quasi-static rule that fixes Rh."""

import numpy as np
import pytest
from independent import VEHICLE, grounded_metrics, model_a_solve, random_model_a, rh_quasi_static

from dampopt.models import Baseline, ModelA
from dampopt.models.cplx import C
from dampopt.physics.response import port_response

FREQS = np.geomspace(0.01, 1000.0, 400)


@pytest.fixture(scope="module")
def params():
    rng = np.random.default_rng(2006)
    return [random_model_a(rng) for _ in range(20)]


def test_complex_helper_matches_python_complex():
    rng = np.random.default_rng(1)
    for _ in range(50):
        a, b = complex(*rng.normal(size=2)), complex(*rng.normal(size=2))
        A, B = C(a.real, a.imag), C(b.real, b.imag)
        for got, want in [(A + B, a + b), (A - B, a - b), (A * B, a * b), (A / B, a / b),
                          (2.5 - A, 2.5 - a), (3.0 / A, 3.0 / a), (A * 1.5, a * 1.5), (-A, -a), (A.conj(), a.conjugate())]:
            assert complex(float(got.re), float(got.im)) == pytest.approx(want, rel=1e-12)
        assert float(A.abs()) == pytest.approx(abs(a), rel=1e-12)


def test_model_a_closed_form_matches_numpy_root_equations(params):
    model = ModelA()
    for p in params:
        Z, T = port_response(model, p, FREQS)
        D, XL = model_a_solve(p, FREQS)
        np.testing.assert_allclose(Z[1, 1], D, rtol=1e-9)
        np.testing.assert_allclose(Z[0, 1], D, rtol=1e-9)   # F1 = F2 for Model A
        np.testing.assert_allclose(Z[1, 0], -D, rtol=1e-9)
        np.testing.assert_allclose(T[1], XL, rtol=1e-9)


def test_model_a_eliminated_root_equations_match_closed_form(params):
    model = ModelA()
    for p in params:
        Zc, Tc = port_response(model, p, FREQS)
        Ze, Te = port_response(model, p, FREQS, eliminated=True)
        np.testing.assert_allclose(Ze, Zc, rtol=1e-9, atol=0)
        np.testing.assert_allclose(Te, Tc, rtol=1e-9, atol=0)


def test_model_a_is_passive_at_random_parameters(params):
    # power dissipated per cycle is ω·Im D·|δ|²/2: it must never be negative
    for p in params:
        D, _ = model_a_solve(p, FREQS)
        assert np.all(D.imag >= 0), "Model A delivers power"


def test_rh_rule_gives_baseline_quasi_static_damping(params):
    model = ModelA()
    for p in params:
        p = {k: v for k, v in p.items() if k != "Rh"}
        Rh = float(model.normalise(p)["Rh"])
        assert Rh == pytest.approx(rh_quasi_static(p), rel=1e-8)
        D, _ = model_a_solve({**p, "Rh": Rh}, np.array([1e-5]))
        assert D.imag[0] / (2 * np.pi * 1e-5) == pytest.approx(p["b12"], rel=1e-6)


def test_baseline_is_a_linear_damper():
    Z, T = port_response(Baseline(), VEHICLE, FREQS)
    np.testing.assert_allclose(Z[1, 1], 2j * np.pi * FREQS * VEHICLE["b12"], rtol=1e-12)
    assert T.size == 0


@pytest.mark.parametrize("rule", ["free", "hold"])
def test_grounded_metrics_match_quarter_car_module(params, rule):
    """Under the static-stiffness rule "hold" the coil spring is k12 − D(0),
    so the wheel sees k12 + D(s) − D(0); under "free", k12 + D(s)."""
    from dampopt.optimise.problem import StudyFunctions
    from dampopt.config.reader import parse_study

    study = parse_study({"model": "modelA", "tuned": {"AL": [1e-3, 0.1]}, "fairness": {"static_stiffness": rule},
                         "objective": {"metric": "relative_position", "band_hz": [12, 16]}})
    fns = StudyFunctions(study)
    p = dict(study.values)
    p["Rh"] = rh_quasi_static(p)
    got = fns.evaluate(np.array([p["AL"]]), FREQS[FREQS <= 30])
    D, XL = model_a_solve(p, FREQS[FREQS <= 30])
    D0 = model_a_solve(p, np.array([1e-12]))[0][0].real if rule == "hold" else 0.0
    want = grounded_metrics(D - D0, FREQS[FREQS <= 30])
    for m, v in want.items():
        np.testing.assert_allclose(got.magnitude(m), v, rtol=1e-9)
    np.testing.assert_allclose(got.travel_max, np.abs(XL), rtol=1e-9)
