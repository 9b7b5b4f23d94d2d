"""Physical sizing reproduces the thesis' numbers to the digits it prints
(Sections 4.4.8 and 4.5.8), from the Table 4-1 and 4-6 optima."""

import pytest

from dampopt import load_study, summarise
from dampopt.optimise.runner import evaluate
from dampopt.physics.sizing import sizing


@pytest.mark.slow
def test_model_a_sizing_section_4_4_8(root):
    study = load_study(root / "configs/modelA.yaml")
    sz = summarise(evaluate(study, study.reference["optimum"])).sizing
    assert sz is not None and sz.decoupler_band is not None
    assert round(sz.bore_diameter_m, 4) == 0.0552
    assert round(sz.rod_diameter_m, 4) == 0.0357
    bands = {b.gap_m: b for b in sz.decoupler_band}
    assert round(bands[0.010].circumference_m, 3) == 0.236
    assert round(bands[0.010].height_m, 5) == 0.00651
    assert round(bands[0.005].circumference_m, 3) == 0.205
    assert round(bands[0.005].height_m, 5) == 0.00751


@pytest.mark.slow
def test_model_b_sizing_section_4_5_8(root):
    study = load_study(root / "configs/modelB_published.yaml")
    sz = summarise(evaluate(study, study.reference["optimum"])).sizing
    assert sz is not None and sz.decoupler_plate is not None
    assert round(sz.bore_diameter_m, 4) == 0.0573
    assert round(sz.rod_diameter_m, 4) == 0.0050
    assert round(sz.decoupler_plate.diameter_m, 4) == 0.0482
    assert round(sz.decoupler_plate.steel_thickness_m, 4) == 0.0350


def test_printed_eq_4_18_would_not_reproduce():
    """(bore + gap)·π, as Eq. 4.18 is printed, misses the thesis' 0.236 m."""
    import math
    bore = math.sqrt(4 * 0.0023939 / math.pi)
    assert round(math.pi * (bore + 0.01), 3) != 0.236
    assert sizing({"Ap": 0.0023939, "Ar": 0.001, "AL": 0.0015388}, None) is None
