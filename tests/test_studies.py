"""The thesis numbers and our optima, re-checked the way a reviewer would: on
a denser grid than the optimiser saw and with the independent NumPy solve."""

import numpy as np
import pytest
from independent import grounded_metrics, model_a_solve, rh_quasi_static

from dampopt import Study

pytestmark = pytest.mark.slow  # every test here takes seconds (docs/development.md)

DENSE = np.linspace(0.1, 30.0, 30_001)  # 3× the package's own verification grid


def independent_check(study, x):
    """Improvements, travel and rod ratio from the independent evaluation at
    tuned values x (by name)."""
    p = dict(study.values)
    p.update(x)
    p["Rh"] = rh_quasi_static(p)
    D, XL = model_a_solve(p, DENSE)
    Db, _ = (2j * np.pi * DENSE * p["b12"], None)
    mod, base = grounded_metrics(D, DENSE), grounded_metrics(Db, DENSE)
    band = (DENSE >= study.objective.band_hz[0]) & (DENSE <= study.objective.band_hz[1])
    imp = {m: 100 * (1 - mod[m][band].max() / base[m][band].max()) for m in mod}
    return imp, np.abs(XL).max(), p["Ar"] / p["Ap"], p["Rh"]


def test_table_4_1_optimum_gives_the_noted_figures(root):
    study = Study.from_yaml(root / "configs/modelA.yaml")
    r = study.evaluate("thesis")
    assert r.constraints.travel_ratio_max == pytest.approx(2.000, abs=0.005)
    assert 13.5 < r.constraints.travel_ratio_at_hz < 14.5
    assert r.improvement_pct["absolute_position"] == pytest.approx(9.32, abs=0.05)
    assert r.improvement_pct["absolute_acceleration"] == pytest.approx(9.37, abs=0.05)
    assert r.improvement_pct["relative_position"] == pytest.approx(9.15, abs=0.05)
    imp, travel, _, _ = independent_check(study.spec, {t: r.parameters[t] for t in r.tuned})
    for m, x in imp.items():
        assert r.improvement_pct[m] == pytest.approx(x, abs=0.01)
    assert r.passive.passive


# (config, relative-position improvement to beat: the thesis table's, and for
# Table 4-1 the 11.8 %; travel limit; mL upper bound)
CASES = [("modelA", 11.8, 2.0, 0.5), ("modelA_mass", 14.1, 2.0, 1.0),
         ("modelA_travel", 15.1, 3.0, 0.5), ("modelA_relaxed", 21.8, 3.0, 1.0)]


@pytest.mark.parametrize("name,beat,limit,mL_max", CASES)
def test_optimum_beats_thesis_and_holds_on_dense_grid(root, name, beat, limit, mL_max):
    api = Study.from_yaml(root / f"configs/{name}.yaml")
    study = api.spec
    assert {c.quantity.key: c.limit for c in study.constraints}["travel_ratio"] == limit
    r = api.optimise(workers=1)
    x = {t: r.parameters[t] for t in r.tuned}
    for t in study.tuned:  # within bounds
        assert t.lower * (1 - 1e-9) <= x[t.name] <= t.upper * (1 + 1e-9)
    assert x["mL"] <= mL_max * (1 + 1e-9)
    assert r.constraints.satisfied and r.verified, r.constraints.violations
    imp, travel, rod, Rh = independent_check(study, x)
    assert imp["relative_position"] > beat
    assert travel <= limit * (1 + 1e-6)  # the independent, sampled maximum
    assert rod <= 0.625 * (1 + 1e-6)
    assert Rh > 0
    # the package's dense-grid numbers agree with the independent ones
    assert r.improvement_pct["relative_position"] == pytest.approx(imp["relative_position"], abs=0.02)
    assert r.constraints.travel_ratio_max == pytest.approx(travel, rel=1e-5)  # refined against 30 001 samples
    assert r.passive.passive
    # nearly every start reaches the best optimum (screened multistart)
    screened = [s for s in r.starts if s["origin"] == "screened"]
    best = r.basins[0].objective
    assert sum(1 for s in screened if float(s["objective"]) <= best * (1 + 1e-4)
               and float(s["violation"]) <= 1e-6) >= 0.8 * len(screened)

