"""The weighted mean over vehicle cases (``cases: {aggregate: mean}``): the
objective Σ w_c·peak_c/baseline_peak_c, the weights normalised to sum 1, each
case's band rows at a level t_c of its own in the NLP. Checked against each
case's own evaluation and against the worst-case (``max``) study."""

import math

import pytest

from dampopt import ConfigError, Result, Study
from dampopt.optimise.problem import NLP, Rows, StudyFunctions
from dampopt.optimise.runner import Grids, study_nlp

BASE = {"model": "modelA", "tuned": {"AL": [0.001, 0.1], "mL": [0.0, 0.5]},
        "objective": {"metric": "relative_position", "band_hz": [12, 16]}}
GRID = {"m2": {"span": 0.2}, "k2r": {"span": 0.2}}
#: few starts: the tests check the aggregate, not the search
QUICK = {"multistart.starts": 4, "multistart.unscreened": 4, "multistart.tunnelling": 4}
WORST = "m2+20%_k2r-20%"  # the worst case of the committed max study


def test_the_weights_default_to_1_and_are_normalised_to_sum_1():
    s = Study.from_dict({**BASE, "cases": {"aggregate": "mean", "nominal_weight": 2.0, "grid": GRID,
                                           "grid_weights": {WORST: 3.0},
                                           "named": [{"name": "heavy", "m2": 40.0, "weight": 0.5}]}}).spec
    assert [(c.name, c.weight) for c in s.cases] == [
        ("nominal", 2.0), ("heavy", 0.5), ("m2-20%_k2r-20%", 1.0), ("m2-20%_k2r+20%", 1.0), (WORST, 3.0),
        ("m2+20%_k2r+20%", 1.0)]
    assert s.case_weights == pytest.approx([2 / 8.5, 0.5 / 8.5, 1 / 8.5, 1 / 8.5, 3 / 8.5, 1 / 8.5], rel=1e-15)
    assert math.fsum(s.case_weights) == pytest.approx(1.0, rel=1e-15)
    assert s.case_aggregate == "mean"


@pytest.mark.parametrize("cases, match", [
    ({"aggregate": "mean", "named": [{"name": "heavy", "m2": 36.0, "weight": -1.0}]},
     r"cases.named\[0\].weight: expected a value > 0"),
    ({"aggregate": "mean", "named": [{"name": "heavy", "m2": 36.0, "weight": 0.0}]},
     r"cases.named\[0\].weight: expected a value > 0"),
    ({"aggregate": "mean", "nominal_weight": 0.0, "grid": GRID}, r"cases.nominal_weight: expected a value > 0"),
    ({"aggregate": "mean", "grid": GRID, "grid_weights": {"m2+20%_k2r-10%": 2.0}},
     r"cases.grid_weights.m2\+20%_k2r-10%: no generated case .* \(did you mean 'm2\+20%_k2r-20%'\?\)"),
    ({"aggregate": "mean", "named": [{"name": "heavy", "m2": 36.0}], "grid_weights": {"heavy": 2.0}},
     r"cases.grid_weights.heavy: no generated case 'heavy'.*none \(no grid\)"),
    ({"grid": GRID, "grid_weights": {WORST: 2.0}}, r"cases.grid_weights: a weight counts only in a weighted mean"),
    ({"named": [{"name": "heavy", "m2": 36.0, "weight": 2.0}]}, r"cases.named\[0\].weight: a weight counts only"),
])
def test_bad_weights_are_refused_naming_the_key(cases, match):
    with pytest.raises(ConfigError, match=match) as err:
        Study.from_dict({**BASE, "cases": cases})
    assert "\n" not in str(err.value)


def test_the_mean_nlp_has_a_level_per_case_and_the_max_nlp_one():
    """The mean's NLP: z, each case's t_c, then t, and the mean's row; its merit
    (Σ w_c·√peak2_c)², each peak2_c the case's own rows' peak on the grid."""
    def nlp(cases) -> NLP:
        s = Study.from_dict({**BASE, "cases": cases}).spec
        return study_nlp(StudyFunctions(s), Grids(s), compile=False)
    worst, mean = nlp({"grid": GRID}), nlp({"aggregate": "mean", "grid": GRID, "grid_weights": {WORST: 3.0}})
    assert Rows.MEAN not in [b.kind for b in worst.blocks] and Rows.MEAN in [b.kind for b in mean.blocks]
    z = [0.3, 0.6]
    assert len(worst.tight(z)) == 1 and len(mean.tight(z)) == 5 + 1
    peaks = mean.peak_levels(z)
    w = mean.fns.study.case_weights
    assert mean.merit(z)[0] == pytest.approx(sum(wc * math.sqrt(p) for wc, p in zip(w, peaks)) ** 2, rel=1e-12)
    assert worst.merit(z)[0] == pytest.approx(max(peaks), rel=1e-12)  # the same rows, the worst case's peak


@pytest.mark.slow
def test_the_weighted_mean_is_each_case_evaluated_on_its_own(root):
    """The mean study's optimum: its objective is Σ w_c·ratio_c, each ratio from
    the nominal study evaluated with that case's vehicle fixed; the worst case
    is the largest ratio; the exchange converged on every case's band."""
    study = Study.from_yaml(root / "configs/modelA_robust_mean.yaml").with_overrides(
        {**QUICK, "cases.nominal_weight": 2.0, "cases.grid_weights": {WORST: 3.0}})
    r = study.optimise(workers=1)
    assert r.verified and r.cases is not None and r.cases.aggregate == "mean"
    nominal = Study.from_yaml(root / "configs/modelA.yaml")
    weights = {"nominal": 2.0, WORST: 3.0}
    total = sum(weights.get(c.name, 1.0) for c in r.cases.list)
    mean = 0.0
    for c in r.cases.list:
        alone = nominal.with_overrides({f"fixed.{k}": v for k, v in c.overrides.items()}).evaluate(
            {k: r.parameters[k] for k in r.tuned})
        ratio = alone.objective.value / alone.objective.baseline_value
        assert c.ratio == pytest.approx(ratio, rel=1e-12)
        assert c.weight == pytest.approx(weights.get(c.name, 1.0) / total, rel=1e-15)
        mean += c.weight * ratio
    assert r.objective.value == pytest.approx(mean, rel=1e-12) and r.cases.weighted_mean_ratio == r.objective.value
    assert r.cases.worst == max(r.cases.list, key=lambda c: c.ratio).name
    # the exchange's gap is each case's continuous peak against its own level
    assert r.to_dict()["verification"]["exchange"]["objective_gap_relative"] <= 1e-6


@pytest.mark.slow
def test_all_weight_on_one_case_does_at_least_as_well_there_as_the_worst_case_study(root):
    """Weight on the max study's worst case (the others 1e-3 of it: a weight is
    > 0): the optimum's ratio there is no larger than the max study's (which
    bounds every case by its worst); the uniform mean's is larger (0.922 against 0.9115)."""
    weights = {"cases.nominal_weight": 1e-3,
               "cases.grid_weights": {c: 1.0 if c == WORST else 1e-3 for c in
                                      ("m2-20%_k2r-20%", "m2-20%_k2r+20%", WORST, "m2+20%_k2r+20%")}}
    r = Study.from_yaml(root / "configs/modelA_robust_mean.yaml").with_overrides({**QUICK, **weights}).optimise(workers=1)
    worst = Result.load(root / "results" / "robust" / "modelA_robust")
    assert r.verified and worst.cases is not None and r.cases is not None
    ratio = {c.name: c.ratio for c in r.cases.list}[WORST]
    assert ratio <= {c.name: c.ratio for c in worst.cases.list}[WORST] == worst.objective.value
