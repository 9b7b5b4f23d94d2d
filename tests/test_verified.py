"""The verified optimum's parts, each on a case that would have caught its
hole: continuous peaks, the exchange, "satisfied" meaning satisfied, the basin
evidence, extra starting points and the fairness rules."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from dampopt import load_study
from dampopt.optimise.runner import evaluate, optimise
from dampopt.config.errors import ConfigError
from dampopt.config.reader import parse_study
from dampopt.models.peaks import refine
from dampopt.optimise.basins import DETECT_STARTS, UNSEEN_LIMIT, SearchEvidence
from dampopt.optimise.verify import FEASIBILITY_RTOL, Violation

ROOT = Path(__file__).resolve().parents[1]

# Model B corrected at the "fair" optimum that dampopt reported before the
# static-stiffness rule (Table 4-6 bounds): decoupler locked (RL near its
# upper bound, CL at its lower), so rod and gas spring add D(0) = 4237 N/m
MODEL_B_LOCKED = {"AL": 0.0015244343640699921, "Ap": 0.0016000032929582289, "Ar": 0.000999998161252567,
                  "CL": 2.000007143469271e-10, "kT": 9999.792036872606, "mL": 8.499378688751904e-06,
                  "RL": 368751749.4488348}


def test_refine_finds_a_peak_between_samples():
    """A resonance far narrower than the sampling step: the sampled maximum
    is 30 % low; refined, the peak is exact to 1e-12."""
    f0, width = 13.7312345, 1e-3

    def fun(f):
        return 1.0 / np.sqrt(1.0 + ((np.asarray(f) - f0) / width) ** 2)

    f = np.linspace(10, 20, 2001)  # step 5e-3 Hz, five widths
    y = fun(f)
    assert y.max() < 0.8
    p = refine(fun, f, y)
    assert p.max == pytest.approx(1.0, abs=1e-12)
    assert p.at_hz == pytest.approx(f0, abs=1e-6)


def test_violation_is_reported_with_its_size():
    v = Violation(constraint="travel ratio", value=2.0034, limit=2.0, at_hz=14.1)
    assert v.excess == pytest.approx(0.0017)
    assert "2.0034" in str(v) and "+0.17 %" in str(v) and "14.1 Hz" in str(v)
    assert Violation(constraint="validity: Rh >= 0", value=-1e-6, limit=0.0).to_dict()["excess_relative"] == pytest.approx(1e-6)


def test_boender_rinnooy_kan_estimate():
    """Boender & Rinnooy Kan (1987): posterior expected unseen share
    w(w+1)/(n(n-1)) and expected number of basins w(n-1)/(n-w-2); a share
    within the limit is not enough for a verdict on 16 starts."""
    e = SearchEvidence(16, 2)
    assert e.unseen_probability == pytest.approx(6 / 240) and e.unseen_probability <= UNSEEN_LIMIT
    assert e.expected_basins == pytest.approx(2 * 15 / 12)
    assert not e.conclusive and e.starts_needed() == 299
    e = SearchEvidence(16, 4)
    assert e.unseen_probability == pytest.approx(20 / 240) and not e.conclusive
    assert SearchEvidence(1, 1).unseen_probability == 1.0
    assert SearchEvidence(5, 3).expected_basins is None


def test_conclusive_only_when_a_one_percent_basin_would_have_been_seen():
    """The rule: 1 − 0.99^n ≥ 0.95, i.e. n ≥ 299 (0.99^298 = 0.05004), and the
    expected unseen share within its limit; 16 starts see a 1 % basin with
    15 % probability and only basins of 17 % of the space with 95 %."""
    assert DETECT_STARTS == 299
    assert not SearchEvidence(298, 1).conclusive and SearchEvidence(299, 1).conclusive
    assert SearchEvidence(298, 1).seen_probability == pytest.approx(1 - 0.99 ** 298)
    assert SearchEvidence(298, 1).seen_probability < 0.95 <= SearchEvidence(299, 1).seen_probability
    assert SearchEvidence(299, 1).detectable_share == pytest.approx(1 - 0.05 ** (1 / 299))
    assert SearchEvidence(299, 1).detectable_share <= 0.01
    assert SearchEvidence(298, 1).detectable_share > 0.01
    assert SearchEvidence(16, 1).seen_probability == pytest.approx(0.1485, abs=1e-4)
    assert SearchEvidence(16, 1).detectable_share == pytest.approx(0.1707, abs=1e-4)
    assert SearchEvidence(0, 0).detectable_share == 1.0 and SearchEvidence(0, 0).seen_probability == 0.0
    # enough starts, too many basins: 70·71/(299·298) = 5.6 % > 5 %, conclusive from 316 on
    many = SearchEvidence(299, 70)
    assert many.unseen_probability > UNSEEN_LIMIT and not many.conclusive
    assert many.starts_needed() == 316 and SearchEvidence(316, 70).conclusive
    assert not SearchEvidence(315, 70).conclusive
    d = SearchEvidence(16, 1).to_dict()
    assert d["sample_starts_needed"] == 299 and "299" in d["rule"] and "1 %" in d["rule"] and "95 %" in d["rule"]
    assert d["detectable_share"] == SearchEvidence(16, 1).detectable_share


@pytest.fixture(scope="module")
def model_a():
    return optimise(load_study(ROOT / "configs/modelA.yaml"), workers=1)


@pytest.mark.slow
def test_model_a_optimum_is_verified(model_a):
    """Exchange converged on the continuous frequency, every constraint to
    1e-6, the basins, the expected unseen share and the verdict reported."""
    o = model_a
    ex = o.exchange
    assert ex.converged and ex.iterations >= 1
    assert ex.objective_gap <= 1e-6 and all(e <= 1e-6 for e in ex.constraint_excess.values())
    v = o.verification
    assert v.feasible
    assert v.measured["travel_ratio"].value <= 2 * (1 + FEASIBILITY_RTOL)
    assert v.measured["rod_area"].value <= 0.625 * (1 + FEASIBILITY_RTOL)
    assert v.objective_value == pytest.approx(3.995629, rel=1e-5)  # 11.91 %
    best = o.basins[0]
    assert best.exchanged is ex and best.starts >= 30
    assert "travel ratio" in best.active and "rod area" in best.active
    assert o.evidence.n >= 12 and 0 < o.evidence.unseen_probability < 1
    # the default budget of 16 unscreened starts is far below the rule's 299: one batch, then tunnelling
    assert not o.evidence.conclusive and o.evidence.starts_needed() == 299
    assert o.stop.to_dict() == {"batch": 16, "budget": 16, "batches": 1, "reason": "budget spent"}


@pytest.mark.slow
def test_tightened_travel_limit_is_met_exactly(root):
    """Before the exchange, modelA_relaxed reported travel 3.0034 against a
    limit of 3 as satisfied (0.5 % tolerance); now the limit holds to 1e-6."""
    study = load_study(root / "configs/modelA_relaxed.yaml")
    o = optimise(study.searching(starts=8, unscreened=4, tunnelling=8), workers=1)
    assert o.exchange.converged
    assert o.verification.measured["travel_ratio"].value <= 3 * (1 + FEASIBILITY_RTOL)


@pytest.mark.slow
def test_initial_points_are_solved_as_extra_starts(root, tmp_path, model_a):
    study = load_study(root / "configs/modelA.yaml")
    point = {t.name: float(x) for t, x in zip(study.tuned, model_a.x)}
    (tmp_path / "r.json").write_text(json.dumps({"parameters": {**point, "AL": 10.0}}))  # AL beyond its bound
    cfg = {"model": "modelA", "tuned": {t.name: [t.lower, t.upper] for t in study.tuned},
           "objective": {"metric": "relative_position", "band_hz": [12, 16]},
           "constraints": {"travel_ratio": {"limit": 2}, "rod_area": {"k": 0.625}},
           "multistart": {"starts": 2, "unscreened": 0, "tunnelling": 0, "screen_factor": 1,
                          "initial_points": ["r.json", point]}}
    s = parse_study(cfg, tmp_path / "s.yaml")
    assert s.initial_points[0]["AL"] == study.tuned[0].upper  # mapped into the bounds
    o = optimise(s, workers=1)
    initial = [r for r in o.records if r.origin.value == "initial"]
    assert len(initial) == 2 and len(o.records) == 4
    assert o.verification.objective_value == pytest.approx(model_a.verification.objective_value, rel=1e-6)
    bad = {**cfg, "multistart": {"initial_points": [{"AL": 0.01}]}}
    with pytest.raises(ConfigError, match=r"initial_points\[0\].*no value for the tuned parameter Ap"):
        parse_study(bad, tmp_path / "s.yaml")


def test_static_stiffness_loophole_is_closed(root):
    """A locked decoupler adds a parallel static spring through rod and gas
    (D(0) = 4237 N/m); without the static rule that spring alone is worth
    0.85 %. With the coil spring re-specified to k12 − D(0) the design is the
    baseline damper: within 0.01 percentage point of it."""
    study = load_study(root / "configs/modelB.yaml")
    assert study.static_stiffness == "hold"
    held = evaluate(study, MODEL_B_LOCKED).verification
    free = evaluate(replace(study, static_stiffness="free"), MODEL_B_LOCKED).verification
    assert held.derived["static_stiffness"] == pytest.approx(4237.2, rel=1e-4)
    assert held.derived["coil_spring"] == pytest.approx(35000 - held.derived["static_stiffness"], rel=1e-12)
    assert free.improvement_pct["relative_position"] == pytest.approx(0.848, abs=1e-3)
    for m, x in held.improvement_pct.items():
        assert abs(x) <= 0.01, (m, x)


def test_published_variants_are_flagged_not_fair(root):
    from dampopt.results.report import fairness

    for config in ("modelB_published", "external"):
        study = load_study(root / f"configs/{config}.yaml")
        v = evaluate(study, study.reference["optimum"]).verification
        f = fairness(study, v.derived)
        assert not f["fair"] and any("quasi-static damping" in r for r in f["reasons"]), config
    study = load_study(root / "configs/modelA.yaml")
    assert fairness(study, evaluate(study, study.reference["optimum"]).verification.derived)["fair"]


def test_spring_inside_an_assembly_is_solved_for_the_static_rate(root):
    """The external mount includes the coil spring: the rule solves for the
    spring that gives the assembly the baseline's static rate k12."""
    study = load_study(root / "configs/external_fair.yaml")
    v = evaluate(study, {"C1": 5.0098e-10, "md": 0.1264}).verification
    assert v.derived["static_stiffness"] == pytest.approx(35000.0, rel=1e-9)
    free = evaluate(replace(study, static_stiffness="free"), {"C1": 5.0098e-10, "md": 0.1264}).verification
    assert free.derived["static_stiffness"] < 0.95 * 35000.0  # the mount in series softens it
