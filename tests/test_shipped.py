"""Every shipped study, optimised (with a reduced multistart, to keep the
suite short): the exchange converges, every constraint holds to 1e-6
relative on the continuous frequency, the search evidence is there; and
every related pair of configs/related.yaml is monotone when the pair seeds
each other (the looser Model B problem's unaided search: test_unaided.py)."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from dampopt import Result, Study
from dampopt.campaign.related import load_relations, optimise_related, violations
from dampopt.optimise.verify import FEASIBILITY_RTOL, VALIDITY_ATOL
from test_working_space import dense_max

pytestmark = pytest.mark.slow  # every test here takes seconds (docs/development.md)

ROOT = Path(__file__).resolve().parents[1]


def _shipped(path: Path) -> bool:
    """A study this file optimises: not the relations, a robust study or one bounding an event (read as
    YAML: every test process collects this module, and parsing each study there was slow)."""
    raw = yaml.safe_load(path.read_text()) if path.name != "related.yaml" else None
    return isinstance(raw, dict) and "cases" not in raw and "event" not in (raw.get("constraints") or {})


#: the robust studies (``cases:``) are optimised by tests/test_robust.py and checked there, case by case,
#: against the independent solve; a study bounding a road event (minutes on a limited-memory Hessian,
#: docs/events.md) by tests/test_event_constraint.py, from its committed optimum
CONFIGS = sorted(p for p in [*ROOT.glob("configs/*.yaml"), *ROOT.glob("configs/embodiments/*.yaml")] if _shipped(p))
RELATIONS = load_relations(ROOT / "configs/related.yaml")
REDUCED = {"multistart.starts": 4, "multistart.unscreened": 2, "multistart.tunnelling": 4}


def run(study: Study) -> tuple[float, dict[str, float], Result]:
    r = study.optimise(workers=1)  # one core each: the suite runs two test processes
    return r.objective.value, {t: r.parameters[t] for t in r.tuned}, r


@pytest.fixture(scope="module")
def outcomes():
    """Each shipped study once; the related ones seeded by each other until stable."""
    studies = {p.stem: Study.from_yaml(p).with_overrides(REDUCED) for p in CONFIGS}
    related = {n for r in RELATIONS for n in (r.strict, r.relaxed)}
    done = optimise_related({n: s for n, s in studies.items() if n in related}, RELATIONS, run)
    done.update({n: run(s) for n, s in studies.items() if n not in related})
    return done


@pytest.mark.parametrize("config", [p.stem for p in CONFIGS])
def test_shipped_optimum_is_verified(outcomes, config):
    r = outcomes[config][2]
    ex = r.verification.exchange
    assert ex is not None and ex.converged, ex
    c = r.constraints
    assert c.satisfied and r.verified, c.violations
    if c.travel_ratio_limit is not None:
        assert c.travel_ratio_max <= c.travel_ratio_limit * (1 + FEASIBILITY_RTOL)
    if c.rod_area_limit is not None and c.rod_area_ratio is not None:
        assert c.rod_area_ratio <= c.rod_area_limit * (1 + FEASIBILITY_RTOL)
    if r.harshness.limit is not None:
        assert r.harshness.value <= r.harshness.limit * (1 + FEASIBILITY_RTOL)
    validity = r.verification.validity
    assert all(x >= -VALIDITY_ATOL for x in validity.values()), validity
    assert r.basins and r.search is not None and len(r.starts) >= 1


def test_related_pairs_are_monotone(outcomes):
    objectives = {n: r[0] for n, r in outcomes.items()}
    assert not violations(RELATIONS, objectives)
    assert {r.strict for r in RELATIONS} | {r.relaxed for r in RELATIONS} <= set(objectives)


def test_working_space_optimum_meets_its_limit_on_the_independent_grid(outcomes):
    """The optimum under the working space constraint meets it on the
    independent dense grid (tests/test_working_space.py), bound."""
    r = outcomes["modelA_working_space"][2]
    ws = r.to_dict()["constraints"]["working_space"]
    peak, _ = dense_max(r.parameters, ws["band_hz"])
    assert r.verified and peak <= ws["limit"] * (1 + 1e-6)
    assert peak == pytest.approx(ws["limit"], rel=1e-4)  # bound: the limit decides the design
    assert "working space" in r.to_dict()["verification"]["exchange"]["constraint_excess_relative"]
