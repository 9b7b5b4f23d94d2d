"""The suspension working space constraint (constraints/working_space.py):
its measurement equals an independent NumPy evaluation of the free quarter
car on a dense grid, and an optimum under it meets it there, bound (the
optimum tests/test_shipped.py makes of configs/modelA_working_space.yaml:
``test_working_space_optimum_meets_its_limit_on_the_independent_grid``)."""

from pathlib import Path

import numpy as np
import pytest

from dampopt import Study
from independent import VEHICLE, model_a_solve

CONFIG = Path(__file__).resolve().parents[1] / "configs/modelA_working_space.yaml"
pytestmark = pytest.mark.slow  # an evaluation, 2-10 s


def working_space(parameters: dict, freqs_hz: np.ndarray) -> np.ndarray:
    """|X2 − X1|/|Xr| of the free quarter car, Model A (its D(jω) solved by
    NumPy from the root equations) beside the coil spring k12 of the design."""
    D, _ = model_a_solve(parameters, freqs_hz)
    s2 = -(2 * np.pi * freqs_hz) ** 2
    K = parameters["k12"] + D  # spring and absorber in parallel on the compression x2 − x1
    m1, m2, k2r = VEHICLE["m1"], VEHICLE["m2"], VEHICLE["k2r"]
    det = (m1 * s2 + K) * (m2 * s2 + K + k2r) - K * K
    X1, X2 = K * k2r / det, (m1 * s2 + K) * k2r / det
    return np.abs(X2 - X1)


def dense_max(parameters: dict, band_hz) -> tuple[float, float]:
    f = np.linspace(*band_hz, 400_001)
    y = working_space(parameters, f)
    return float(y.max()), float(f[y.argmax()])


def test_measured_working_space_is_the_independent_one():
    r = Study.from_yaml(CONFIG).evaluate("thesis")
    ws = r.to_dict()["constraints"]["working_space"]
    peak, at = dense_max(r.parameters, ws["band_hz"])
    assert ws["max"] == pytest.approx(peak, rel=1e-6) and ws["at_hz"] == pytest.approx(at, abs=1e-3)
    assert ws["max"] > ws["limit"] and not r.constraints.satisfied  # the thesis design uses more than 7.15
    assert any(v.startswith("working space") for v in r.constraints.violations)
