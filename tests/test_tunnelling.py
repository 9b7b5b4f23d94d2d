"""Tunnelling's feasibility solves (``multistart.tunnel``): a search with no
design below the level in reach ends once it has spent
``TUNNEL_RESTORATION_ITERATIONS`` successive iterations in IPOPT's restoration
phase, instead of running to its iteration cap or to IPOPT's infeasibility
verdict; what a search finds is unchanged (embodiment G's 4.47417 basin,
found only by tunnelling: tests/test_embodiments.py, studies/verdict_check.py)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from dampopt import Study
from dampopt.optimise import problem
from dampopt.optimise.multistart import latin_hypercube
from dampopt.optimise.problem import FEASIBLE_ATOL, TUNNEL_ITERATIONS, StudyFunctions
from dampopt.optimise.runner import Grids, study_nlp

ROOT = Path(__file__).resolve().parents[1]
#: Model A's verified optimum (results/thesis/modelA), and tunnelling's level 1 % below it
BEST = 3.99563282


def _searches(spec) -> list[problem.Solve]:
    """The coarse NLP's tunnelling solves from 8 Latin-hypercube points, bounded 1 % below Model A's best."""
    nlp = study_nlp(StudyFunctions(spec), Grids(spec), compile=False)
    level = (0.99 * BEST / nlp.baseline_peak) ** 2
    return [nlp.coarse.solve(z, stage="tunnel", t_max=level) for z in latin_hypercube(8, nlp.n, (1, 2, 0))]


def test_a_search_with_nothing_in_reach_ends_in_restoration(monkeypatch):
    spec = Study.from_yaml(ROOT / "configs/modelA.yaml").spec
    limited = _searches(spec)
    monkeypatch.setattr(problem, "TUNNEL_RESTORATION_ITERATIONS", 3_000_000)  # IPOPT's default
    unlimited = _searches(spec)
    found = [r.success and r.violation <= FEASIBLE_ATOL for r in limited + unlimited]
    assert not any(found)  # nothing better than Model A's optimum, with the limit or without
    assert all(a.iterations <= b.iterations <= TUNNEL_ITERATIONS for a, b in zip(limited, unlimited))
    # the limit ends them: each limited search stops short of where the unlimited one does, and
    # IPOPT reports it as the iteration limit (its restoration limit's status)
    shorter = [a.iterations < b.iterations for a, b in zip(limited, unlimited)]
    assert sum(shorter) >= len(shorter) // 2, [(a.iterations, b.iterations) for a, b in zip(limited, unlimited)]
    assert {a.status for a, s in zip(limited, shorter) if s} == {"Maximum_Iterations_Exceeded"}
    assert np.mean([a.iterations for a in limited]) < np.mean([b.iterations for b in unlimited])
