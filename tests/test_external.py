"""The external hydromount design (Ch. 3) against the note's four equations of
motion solved with NumPy, and Tables 3-5, 3-6 and 3-8 reproduced."""

import numpy as np
import pytest
from independent import EXTERNAL, VEHICLE, external_quarter_car

from dampopt import load_study
from dampopt.optimise.runner import evaluate
from dampopt.config.reader import parse_study
from dampopt.optimise.problem import StudyFunctions
from dampopt.physics.response import port_response

FREQS = np.linspace(0.1, 30, 600)


@pytest.mark.parametrize("vehicle", ["free", "grounded"])
def test_external_matches_numpy_equations_of_motion(vehicle):
    rng = np.random.default_rng(3)
    study = parse_study({"model": "external", "variant": "published", "vehicle": vehicle,
                         "fairness": {"static_stiffness": "free"},  # the equations as printed
                         "tuned": {"C1": [3e-11, 3e-8], "md": [0.001, 0.5]},
                         "objective": {"metric": "relative_position", "band_hz": [10, 17]}})
    fns = StudyFunctions(study)
    for _ in range(10):
        C1, md = 10 ** rng.uniform(np.log10(3e-11), np.log10(3e-8)), 10 ** rng.uniform(-3, np.log10(0.5))
        got = fns.evaluate(np.array([C1, md]), FREQS)
        want = external_quarter_car({**VEHICLE, **EXTERNAL, "C1": C1, "md": md}, FREQS, vehicle == "grounded")
        for m in study.metrics():
            np.testing.assert_allclose(got.magnitude(m), want[m], rtol=1e-9, err_msg=m)
        np.testing.assert_allclose(got.travel_max, want["travel"], rtol=1e-9, err_msg="travel")


def test_external_two_port_is_passive():
    from dampopt.models import External
    from dampopt.models.passivity import worst_sample

    rng = np.random.default_rng(5)
    f = np.geomspace(0.01, 1000, 800)
    for _ in range(20):
        p = {**VEHICLE, **EXTERNAL, "C1": 10 ** rng.uniform(-10.5, -7.5), "md": rng.uniform(0.001, 0.5)}
        Z, _ = port_response(External(), p, f)
        assert worst_sample(Z, f)[0]


@pytest.mark.parametrize("config,expected,travel", [
    ("external", {"body_acceleration": 4.3, "relative_position": 3.6}, 10.3),
    ("external_travel", {"body_acceleration": 21.6, "relative_position": 17.5}, 18.4),
    ("external_grounded", {"absolute_position": 3.6, "absolute_acceleration": 4.6, "relative_position": 3.8}, None),
])
def test_chapter_3_tables_reproduced(root, config, expected, travel):
    study = load_study(root / f"configs/{config}.yaml")
    v = evaluate(study, study.reference["optimum"]).verification
    for m, x in expected.items():
        assert v.improvement_pct[m] == pytest.approx(x, abs=0.1), m
    if travel is not None:
        assert v.measured["travel_ratio"].value == pytest.approx(travel, abs=0.15)


def test_external_quasi_static_damping_is_reported_not_normalised(root):
    """The one exception to 'quasi-static damping = b12': the external design
    has no orifice to normalise, and its printed br = 1e5 kg/s gives the
    assembly ≈ 4× the baseline's low-frequency damping (docs/models.md)."""
    study = load_study(root / "configs/external.yaml")
    out = evaluate(study, study.reference["optimum"])
    q = out.verification.derived["quasi_static_damping"]
    p = {**VEHICLE, **EXTERNAL, **study.reference["optimum"]}
    f = np.array([1e-5])
    from dampopt.models import External
    Z, _ = port_response(External(), p, f)
    assert q == pytest.approx(Z[1, 1].imag[0] / (2 * np.pi * 1e-5), rel=1e-5)
    assert q > 4 * p["b12"]


def test_normalised_external_keeps_b12_and_matches_equations_of_motion(root):
    """The default variant fixes br by the quasi-static rule; with that br (and
    the coil spring of the static rule) the note's equations of motion give
    the same responses."""
    study = load_study(root / "configs/external_fair.yaml")
    assert study.model.variant == "normalised"
    out = evaluate(study, {"C1": 5.0098e-10, "md": 0.1264})
    v = out.verification
    assert v.derived["quasi_static_damping"] == pytest.approx(VEHICLE["b12"], rel=1e-6)
    br = v.derived["br"]
    assert 0 < br < EXTERNAL["br"]
    f = np.linspace(0.1, 30, 400)
    got = StudyFunctions(study).evaluate(np.array([5.0098e-10, 0.1264]), f)
    # the static rule re-specifies the coil spring inside the assembly so that
    # its static rate is k12; the mount in series is softer, so the coil stiffer
    coil = v.derived["coil_spring"]
    assert v.derived["static_stiffness"] == pytest.approx(VEHICLE["k12"], rel=1e-9)
    assert coil > VEHICLE["k12"]
    want = external_quarter_car({**VEHICLE, **EXTERNAL, "br": br, "k12": coil, "C1": 5.0098e-10, "md": 0.1264}, f)
    for m in study.metrics():
        np.testing.assert_allclose(got.magnitude(m), want[m], rtol=1e-9)
    assert v.passive["passive"]
