"""Every shipped study, optimised (with a reduced multistart, to keep the
suite short): the exchange converges, every constraint holds to 1e-6
relative on the continuous frequency, the search evidence is there; every
related pair of configs/related.yaml is monotone when the pair seeds each
other; and the looser Model B problem (no harshness bound) finds, with its
default multistart and without being handed it, an optimum at least as good
as the bounded one."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest

from dampopt import load_study, optimise
from dampopt.campaign.related import load_relations, optimise_related, violations
from dampopt.optimise.verify import FEASIBILITY_RTOL

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = sorted(p for p in [*ROOT.glob("configs/*.yaml"), *ROOT.glob("configs/embodiments/*.yaml")]
                 if p.name != "related.yaml")
RELATIONS = load_relations(ROOT / "configs/related.yaml")
REDUCED = {"starts": 4, "unscreened_starts": 2, "tunnel_starts": 4}


def reduced(study):
    return replace(study, **REDUCED)


def run(study):
    o = optimise(study, workers=2)
    return o.verification.objective_value, dict(zip((t.name for t in study.tuned), map(float, o.x))), o


@pytest.fixture(scope="module")
def outcomes():
    """Each shipped study once; the related ones seeded by each other until stable."""
    studies = {p.stem: reduced(load_study(p)) for p in CONFIGS}
    related = {n for r in RELATIONS for n in (r.strict, r.relaxed)}
    done = optimise_related({n: s for n, s in studies.items() if n in related}, RELATIONS, run)
    done.update({n: run(s) for n, s in studies.items() if n not in related})
    return done


@pytest.mark.parametrize("config", [p.stem for p in CONFIGS])
def test_shipped_optimum_is_verified(outcomes, config):
    o = outcomes[config][2]
    ex = o.exchange
    assert ex.converged, ex.to_dict()
    v = o.verification
    assert v.feasible, [str(x) for x in v.violations]
    s = o.study
    if s.travel_limit is not None:
        assert v.travel_max <= s.travel_limit * (1 + FEASIBILITY_RTOL)
    if s.rod_area_k is not None and v.rod_area_ratio is not None:
        assert v.rod_area_ratio <= s.rod_area_k * (1 + FEASIBILITY_RTOL)
    if s.harshness_epsilon is not None:
        assert v.harshness["value"] <= (1 + s.harshness_epsilon) * (1 + FEASIBILITY_RTOL)
    assert all(x >= -1e-9 for x in v.validity.values()), v.validity
    assert o.basins and o.evidence is not None


def test_related_pairs_are_monotone(outcomes):
    objectives = {n: r[0] for n, r in outcomes.items()}
    assert not violations(RELATIONS, objectives)
    assert {r.strict for r in RELATIONS} | {r.relaxed for r in RELATIONS} <= set(objectives)


@pytest.fixture(scope="module")
def model_b_bounded():
    """modelB_relaxed (harshness ≤ 1.01) with its default multistart."""
    return optimise(load_study(ROOT / "configs/modelB_relaxed.yaml"), workers=2).verification.objective_value


@pytest.mark.parametrize("seed", [1, 2, 3, 4, 5])
def test_looser_model_b_finds_the_bounded_optimum_unaided(model_b_bounded, seed):
    """With harshness off, modelB_relaxed's default multistart used to stop
    at a worse basin (0.97 %) than the harshness-bounded optimum, which is
    feasible for it. Now its default run, with no initial points, reaches an
    objective at least as good, for seeds 1–5."""
    bounded = model_b_bounded
    assert bounded == pytest.approx(4.3743, rel=1e-4)
    study = load_study(ROOT / "configs/modelB_relaxed_no_harshness.yaml")
    assert study.harshness_epsilon is None and not study.initial_points
    o = optimise(replace(study, seed=seed), workers=2)
    assert o.verification.objective_value <= bounded * (1 + 1e-6), (o.verification.objective_value, bounded)
