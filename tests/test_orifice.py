"""The four-zone and semi-active orifices (Eq. 2.2, Sections 5.1, 5.3.3) in
the time-domain rig."""

import numpy as np
import pytest

from dampopt import load_study
from dampopt.physics.orifice import Orifice
from dampopt.physics.timedomain import Dyno


def test_baseline_zones_have_the_configured_slopes():
    o = Orifice(low_speed_rate=500, high_speed_rate=250, changeover_velocity=0.3, rebound_ratio=2.5)
    h = 1e-6
    for v, slope in [(0.15, 500), (1.0, 250), (-0.15, 2.5 * 500), (-1.0, 2.5 * 250)]:
        numeric = (o.passive_force(v + h) - o.passive_force(v - h)) / (2 * h)
        assert numeric == pytest.approx(slope, rel=0.02)
        assert o.passive_slope(v) == pytest.approx(numeric, rel=1e-6)


@pytest.fixture(scope="module")
def model_a(request):
    from pathlib import Path
    study = load_study(Path(__file__).resolve().parents[1] / "configs/modelA.yaml")
    values = {**study.values, **study.reference["optimum"]}
    return study, {k: float(v) for k, v in study.model.normalise(values).items()}


def test_linear_shaped_orifice_reproduces_the_linear_rig(model_a):
    """With b2 = b1 and no rebound asymmetry the Newton path is the linear model."""
    study, values = model_a
    f = np.array([3.0, 12.7, 30.0])
    linear = Orifice(low_speed_rate=500, high_speed_rate=500, rebound_ratio=1.0)
    _, F_nl = Dyno(study.model, values, linear).force_at_peak_velocity(0.005, f)
    _, F_lin = Dyno(study.model, values).force_at_peak_velocity(0.005, f)
    np.testing.assert_allclose(F_nl, F_lin, rtol=1e-9)


@pytest.mark.slow
def test_semi_active_equals_passive_below_opening_and_is_softer_above(model_a):
    study, values = model_a
    passive = study.orifice
    semi = Orifice(low_speed_rate=passive.low_speed_rate, high_speed_rate=passive.high_speed_rate,
                   opening_velocity=0.6)
    f = np.array([6.0, 12.0, 30.0, 45.0])  # peak velocities 0.19, 0.38, 0.94, 1.41 m/s at 5 mm
    v, Pc, Pr = Dyno(study.model, values, passive).force_at_peak_velocity(0.005, f, rebound=True)
    _, Sc, Sr = Dyno(study.model, values, semi).force_at_peak_velocity(0.005, f, rebound=True)
    below, above = v < 0.6, v > 0.6
    np.testing.assert_allclose(Sc[below], Pc[below], rtol=1e-4)
    np.testing.assert_allclose(Sr[below], Pr[below], rtol=1e-4)
    assert np.all(Sc[above] < Pc[above]) and np.all(Sr[above] > Pr[above])  # rebound forces are negative
    # the modified absorber keeps its frequency-dependent bump with the nonlinear orifice (Fig. 5-3)
    base = passive.passive_force(v)
    assert Pc[1] > base[1]
