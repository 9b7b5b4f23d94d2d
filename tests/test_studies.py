"""The thesis numbers and our optima, re-checked the way a reviewer would: on
a denser grid than the optimiser saw and with the independent NumPy solve."""

import numpy as np
import pytest
from independent import grounded_metrics, model_a_solve, rh_quasi_static

from dampopt import evaluate, load_study, optimise
from dampopt.optimise.multistart import Origin

DENSE = np.linspace(0.1, 30.0, 30_001)  # 3× the package's own verification grid


def independent_check(study, x):
    """Improvements, travel and rod ratio from the independent evaluation."""
    p = dict(study.values)
    p.update(dict(zip([t.name for t in study.tuned], x)))
    p["Rh"] = rh_quasi_static(p)
    D, XL = model_a_solve(p, DENSE)
    Db, _ = (2j * np.pi * DENSE * p["b12"], None)
    mod, base = grounded_metrics(D, DENSE), grounded_metrics(Db, DENSE)
    band = (DENSE >= study.objective.band_hz[0]) & (DENSE <= study.objective.band_hz[1])
    imp = {m: 100 * (1 - mod[m][band].max() / base[m][band].max()) for m in mod}
    return imp, np.abs(XL).max(), p["Ar"] / p["Ap"], p["Rh"]


def test_table_4_1_optimum_gives_the_noted_figures(root):
    study = load_study(root / "configs/modelA.yaml")
    out = evaluate(study, study.reference["optimum"])
    v = out.verification
    assert v.travel_max == pytest.approx(2.000, abs=0.005)
    assert 13.5 < v.travel_at_hz < 14.5
    assert v.improvement_pct["absolute_position"] == pytest.approx(9.32, abs=0.05)
    assert v.improvement_pct["absolute_acceleration"] == pytest.approx(9.37, abs=0.05)
    assert v.improvement_pct["relative_position"] == pytest.approx(9.15, abs=0.05)
    imp, travel, _, _ = independent_check(study, out.x)
    for m, x in imp.items():
        assert v.improvement_pct[m] == pytest.approx(x, abs=0.01)
    assert v.passive["passive"]


# (config, relative-position improvement to beat: the thesis table's, and for
# Table 4-1 the 11.8 %; travel limit; mL upper bound)
CASES = [("modelA", 11.8, 2.0, 0.5), ("modelA_mass", 14.1, 2.0, 1.0),
         ("modelA_travel", 15.1, 3.0, 0.5), ("modelA_relaxed", 21.8, 3.0, 1.0)]


@pytest.mark.parametrize("name,beat,limit,mL_max", CASES)
def test_optimum_beats_thesis_and_holds_on_dense_grid(root, name, beat, limit, mL_max):
    study = load_study(root / f"configs/{name}.yaml")
    assert study.travel_limit == limit
    out = optimise(study, workers=2)
    x = dict(zip([t.name for t in study.tuned], out.x))
    for t in study.tuned:  # within bounds
        assert t.lower * (1 - 1e-9) <= x[t.name] <= t.upper * (1 + 1e-9)
    assert x["mL"] <= mL_max * (1 + 1e-9)
    v = out.verification
    assert v.feasible, v.violations
    imp, travel, rod, Rh = independent_check(study, out.x)
    assert imp["relative_position"] > beat
    assert travel <= limit * (1 + 1e-6)  # the independent, sampled maximum
    assert rod <= 0.625 * (1 + 1e-6)
    assert Rh > 0
    # the package's dense-grid numbers agree with the independent ones
    assert v.improvement_pct["relative_position"] == pytest.approx(imp["relative_position"], abs=0.02)
    assert v.travel_max == pytest.approx(travel, rel=1e-5)  # refined against 30 001 samples
    assert v.passive["passive"]
    # nearly every start reaches the best optimum (screened multistart)
    screened = [r for r in out.records if r.origin is Origin.SCREENED]
    best = out.basins[0].representative.objective
    assert sum(1 for r in screened if r.objective <= best * (1 + 1e-4) and r.violation <= 1e-6) >= 0.8 * len(screened)

