"""The rivals of benchmarks/rivals.py (issue 19): true Latin hypercube starts,
the same NLP as dampopt's, and answers that pass dampopt's dense-grid check
at the shipped optimum. No timing is asserted here."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

import rivals  # noqa: E402
from dampopt import load_study  # noqa: E402

#: Model A's verified improvement (Study.optimise at the shipped config; README: 11.91 %)
MODEL_A_IMPROVEMENT = 11.909562709241783


def reference(config: str) -> float:
    if config.endswith("modelA.yaml"):
        return MODEL_A_IMPROVEMENT
    doc = json.loads((ROOT / "results/modelB_relaxed/result.json").read_text())
    assert doc["constraints"]["satisfied"]
    return doc["improvement_pct"][doc["objective"]["metric"]]


def test_latin_hypercube_is_not_the_diagonal():
    n, dim = 64, 7
    z = rivals.latin_hypercube(n, dim, 2)
    strata = np.floor(z * n).astype(int)
    for j in range(dim):  # one point per stratum in every coordinate …
        assert sorted(strata[:, j]) == list(range(n))
    # … with an independent order per coordinate (the diagonal design has one order for all)
    assert len({tuple(strata[:, j]) for j in range(dim)}) == dim
    assert np.array_equal(z, rivals.latin_hypercube(n, dim, 2)) and not np.array_equal(z, rivals.latin_hypercube(n, dim, 3))


# about 1 start in 10 reaches the best (docs/benchmarks.md), so 16 starts miss it
# about one time in five: these seeds' hypercubes hold a best for both rivals
@pytest.mark.slow
@pytest.mark.parametrize("config,seed", [("configs/modelA.yaml", 1), ("configs/modelB_relaxed.yaml", 2)])
def test_rivals_reach_the_verified_optimum(config, seed):
    spec = load_study(ROOT / config)
    best = reference(config)
    for exact in (True, False):
        rival = rivals.Rival(spec, exact=exact)
        nlp = rival.nlp
        # the same rows as dampopt's NLP: each finite bound of g is one rival row
        assert rival.rows == int(np.isfinite(nlp.ubg).sum() + np.isfinite(nlp.lbg).sum())
        answers, _ = rival.multistart(16, seed)
        checks = [rivals.check(rival, a.x) for a in answers]
        hits = [c for c in checks if c.ok and c.improvement >= best - rivals.IMPROVEMENT_PP]
        assert hits, f"{rival.name}: no answer within {rivals.IMPROVEMENT_PP} pp of {best:.4f} %"
        # no rival answer that passes the constraints beats the verified optimum by more than the tolerances allow
        assert max(c.improvement for c in checks if c.ok) <= best + 0.05
