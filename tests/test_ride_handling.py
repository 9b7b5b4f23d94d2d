"""The free vehicle's ride–handling trade-off (constraints/road_rms.py, a
front with b12 tuned): the road RMS a result reports equals an independent
NumPy integration of the quarter car with Model A on the ISO 8608 road; the
committed front (results/fronts/modelA_ride_handling) is monotone, each
point fair at its own b12, within its level, and no worse than the
conventional damper retuned (its own curve, b12 varied, also checked
independently); bad road-RMS sections are refused naming the key."""

from __future__ import annotations

import json

import numpy as np
import pytest

from conftest import ROOT
from dampopt import ConfigError, Study
from dampopt.api import Front
from independent import VEHICLE, model_a_solve, rh_quasi_static

FRONT = ROOT / "results/fronts/modelA_ride_handling"
CONFIG = ROOT / "configs/modelA_ride_handling.yaml"


def _iso8608_c(f: np.ndarray, speed_m_s: float = 20.0) -> np.ndarray:
    """G(f) of an ISO 8608 class C road (Gd(n0) = 256e-6 m³ at n0 = 0.1 cycles/m), m²/Hz."""
    return 256e-6 * 0.1**2 * speed_m_s / f**2


def _independent_rms(p: dict, damper_only: bool = False) -> tuple[float, float]:
    """(RMS body acceleration m/s², RMS dynamic tyre load N) over 0.5–30 Hz,
    trapezoid on 400 001 frequencies: the absorber Model A's D(jω) (or the
    plain damper b12·jω) beside the coil spring, the free 2-DOF quarter car."""
    f = np.linspace(0.5, 30.0, 400_001)
    s = 2j * np.pi * f
    D = p["b12"] * s if damper_only else model_a_solve(p, f)[0]
    K = p["k12"] + D
    m1, m2, k2r = VEHICLE["m1"], VEHICLE["m2"], VEHICLE["k2r"]
    det = (m1 * s**2 + K) * (m2 * s**2 + K + k2r) - K * K
    X1, X2 = K * k2r / det, (m1 * s**2 + K) * k2r / det
    G = _iso8608_c(f)
    rms = lambda H: float(np.sqrt(np.trapezoid(np.abs(H) ** 2 * G, f)))  # noqa: E731
    return rms(s**2 * X1), rms(k2r * (X2 - 1))


@pytest.fixture(scope="module")
def ride_front() -> Front:
    return Front.load(FRONT)


def test_every_point_reports_the_independent_road_rms_and_is_fair_at_its_own_b12(ride_front):
    for p in ride_front.points:
        r = p.result
        doc = r.to_dict()
        body, tyre = _independent_rms(r.parameters)
        assert r.objective.value == pytest.approx(body, rel=1e-6)
        rr = doc["constraints"]["road_rms"]
        assert rr["rms"] == pytest.approx(tyre, rel=1e-6) and rr["unit"] == "N"
        assert rr["rms"] <= rr["limit"] * (1 + 1e-6) and rr["quadrature_change_relative"] < 1e-8
        # fair by the same rule at every point: Rh sets the quasi-static damping to the design's own b12
        assert r.parameters["Rh"] == pytest.approx(rh_quasi_static(r.parameters), rel=1e-9)
        fr = doc["fairness"]
        assert fr["fair"] and "b12 tuned" in fr["damping_rule"]
        assert fr["quasi_static_damping_Ns_per_m"] == pytest.approx(r.parameters["b12"], rel=1e-6)
        assert r.verified


def test_the_front_is_monotone_and_the_decoupler_beats_the_damper_retuned(ride_front):
    points = ride_front.points
    assert ride_front.monotone and len(points) >= 5
    for tighter, looser in zip(points, points[1:]):
        assert looser.objective <= tighter.objective * (1 + 1e-6)
    for p in points:
        assert p.metric <= p.level * (1 + 1e-6)
        assert p.damper_objective is not None and p.objective <= p.damper_objective * (1 + 1e-6)
    # the damper's own curve: each rate's two RMS values are the independent ones
    for m in ride_front.damper[:: len(ride_front.damper) // 4]:
        body, tyre = _independent_rms({**VEHICLE, "b12": m.b12}, damper_only=True)
        assert m.objective == pytest.approx(body, rel=1e-6) and m.metric == pytest.approx(tyre, rel=1e-6)
    saved = json.loads((FRONT / "front.json").read_text())
    assert saved["metric"] == "road_rms" and saved["unit"] == "N" and len(saved["damper"]) == len(ride_front.damper)


@pytest.mark.parametrize("section, key, words", [
    ({"response": "tyre_load", "limit": 700}, "constraints.road_rms", "vehicle: free"),
    ({"response": "wheel_hop", "limit": 700}, "constraints.road_rms.response", "tyre_load"),
    ({"response": "tyre_load", "limit": -1}, "constraints.road_rms.limit", ""),
])
def test_a_bad_road_rms_section_is_refused_naming_the_key(section, key, words):
    base = Study.from_yaml(CONFIG).config
    config = {**base, "constraints": {**base["constraints"], "road_rms": section}}
    if key == "constraints.road_rms":
        config = {**config, "vehicle": "grounded", "objective": {**config["objective"], "metric": "relative_position",
                                                                 "aggregate": "max", "band_hz": [12, 16]}}
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")) as err:
        Study.from_dict(config, ROOT)
    assert words in str(err.value) and "\n" not in str(err.value)


def test_a_front_against_a_road_rms_the_config_does_not_describe_says_what_to_give():
    from dampopt.errors import InputError
    with pytest.raises(InputError, match=r"constraints\.road_rms\.response.*give the section's other keys"):
        Study.from_yaml(ROOT / "configs/modelA_road.yaml").front("road_rms", levels=[600, 700])
