"""Robust multi-case studies (``cases:``): one absorber for several vehicles,
the min–max over frequencies and cases (each case's peak divided by its own
baseline's), every constraint in every case. Checked against single-case
evaluations and against the independent NumPy solve (``independent.py``)."""

import numpy as np
import pytest

from independent import VEHICLE, grounded_metrics, model_a_solve
from dampopt import ConfigError, Result, Study
from dampopt.constraints import FEASIBILITY_RTOL

BASE = {"model": "modelA", "tuned": {"AL": [0.001, 0.1], "mL": [0.0, 0.5]},
        "objective": {"metric": "relative_position", "band_hz": [12, 16]}}


def test_the_cases_are_the_nominal_then_the_named_then_the_grid():
    s = Study.from_dict({**BASE, "vehicle": "free", "cases": {
        "named": [{"name": "laden", "m1": 360.0}], "grid": {"m2": {"span": 0.2, "points": 3}}}})
    cases = s.spec.cases
    assert [c.name for c in cases] == ["nominal", "laden", "m2-20%", "m2+20%"]  # the grid's all-nominal point left out
    assert [c.overrides for c in cases] == [{}, {"m1": 360.0}, {"m2": 24.0}, {"m2": 36.0}]


@pytest.mark.parametrize("cases, vehicle, objective, match", [
    ({"named": [{"name": "laden", "m1": 360.0}]}, "grounded", None, "m1 .* needs vehicle: free"),
    ({"named": [{"name": "same"}]}, "grounded", None, "overrides nothing"),
    ({"named": [{"name": "nominal", "m2": 20.0}]}, "grounded", None, "not 'nominal'"),
    ({"grid": {"m2": {"span": 1.5}}}, "grounded", None, r"cases.grid.m2.span: expected a value < 1"),
    ({"grid": {"k12": {"span": 0.2}}}, "grounded", None, "k12"),
    ({"grid": {"m2": {"span": 0.2}}}, "free", {"metric": "body_acceleration", "band_hz": [0.5, 29],
                                               "aggregate": "road_rms"}, "needs objective.aggregate: max"),
    ({"aggregate": "max"}, "grounded", None, "expected `named`, `grid` or both"),
])
def test_bad_cases_are_refused_naming_the_key(cases, vehicle, objective, match):
    with pytest.raises(ConfigError, match=match):
        Study.from_dict({**BASE, "vehicle": vehicle, "cases": cases, **({"objective": objective} if objective else {})})


@pytest.mark.slow
def test_a_design_on_the_cases_is_each_case_on_its_own(root):
    """The robust study's evaluation of a design is, case by case, the nominal
    study's evaluation with that case's vehicle fixed; the objective is the worst ratio."""
    robust = Study.from_yaml(root / "configs/modelA_robust.yaml").evaluate("thesis")
    nominal = Study.from_yaml(root / "configs/modelA.yaml")
    for c in robust.cases.list:
        alone = nominal.with_overrides({f"fixed.{k}": v for k, v in c.overrides.items()}).evaluate("thesis")
        assert c.value == pytest.approx(alone.objective.value, rel=1e-12)
        assert c.baseline_value == pytest.approx(alone.objective.baseline_value, rel=1e-12)
        assert c.improvement_pct == pytest.approx(alone.improvement_pct, rel=1e-10)
    ratios = {c.name: c.ratio for c in robust.cases.list}
    assert robust.objective.value == max(ratios.values()) and ratios[robust.cases.worst] == robust.objective.value
    # the thesis design violates its travel limit (2.0005 > 2) in every case: an absorber's quantity
    assert all(not c.satisfied for c in robust.cases.list) and not robust.constraints.satisfied


def test_the_committed_robust_optimum_holds_in_every_case_on_an_independent_solve(root):
    """results/robust/modelA_robust: each case's ratio of peaks from the NumPy
    solve on 200 001 points of the band, the travel limit on 300 001 points
    of the grid range, both to 1e-6; the worst case is the objective."""
    r = Result.load(root / "results" / "robust" / "modelA_robust")
    assert r.verified and r.fair and r.cases is not None
    p = r.parameters
    f = np.linspace(12.0, 16.0, 200_001)
    D, _ = model_a_solve(p, f)
    D0 = model_a_solve(p, np.array([1e-12]))[0][0].real  # the coil spring is k12 − D(0) (static rate held)
    for c in r.cases.list:
        v = {**VEHICLE, **c.overrides}
        mod = grounded_metrics(D - D0, f, v)["relative_position"].max()
        base = grounded_metrics(2j * np.pi * f * VEHICLE["b12"], f, v)["relative_position"].max()
        assert mod / base == pytest.approx(c.ratio, rel=1e-6), c.name
        assert c.satisfied
    assert r.objective.value == pytest.approx(max(c.ratio for c in r.cases.list), rel=1e-12)
    _, XL = model_a_solve(p, np.linspace(0.1, 30.0, 300_001))
    assert np.abs(XL).max() <= 2 * (1 + FEASIBILITY_RTOL)


@pytest.mark.slow
def test_the_robust_optimum_beats_the_nominal_optimum_and_the_thesis_design_in_the_worst_case(root):
    study = Study.from_yaml(root / "configs/modelA_robust.yaml")
    robust = Result.load(root / "results" / "robust" / "modelA_robust")
    nominal = Result.load(root / "results" / "thesis" / "modelA")  # the same study on the nominal vehicle
    on_cases = study.evaluate({k: nominal.parameters[k] for k in nominal.tuned})
    thesis = study.evaluate("thesis")
    assert robust.objective.value < on_cases.objective.value < thesis.objective.value
    assert on_cases.constraints.satisfied and not thesis.constraints.satisfied


@pytest.mark.slow
def test_a_vehicle_constraint_holds_in_every_case():
    """The working space |X2 − X1|/|Xr| depends on the vehicle: its rows are in
    the NLP once per case, and the optimum meets the limit in each case."""
    from dampopt.optimise.problem import NLP

    cfg = {**BASE, "vehicle": "free", "constraints": {"travel_ratio": {"limit": 2}, "working_space": {"limit": 7.3}},
           "cases": {"named": [{"name": "heavy_wheel", "m2": 36.0}]},
           "multistart": {"starts": 4, "unscreened": 4, "tunnelling": 4}}
    study = Study.from_dict(cfg)
    r = study.optimise(workers=1)
    assert r.verified
    for c in r.cases.list:
        assert c.quantities["working_space"] <= 7.3 * (1 + FEASIBILITY_RTOL), c
    from dampopt.optimise.runner import Grids, study_nlp
    from dampopt.optimise.problem import StudyFunctions
    nlp: NLP = study_nlp(StudyFunctions(study.spec), Grids(study.spec), compile=False)
    kinds = [b.kind for b in nlp.blocks]
    assert "working space" in kinds and "working space @ heavy_wheel" in kinds
    assert "travel ratio @ heavy_wheel" not in kinds  # |XL/δ| is the absorber's: bounded once
