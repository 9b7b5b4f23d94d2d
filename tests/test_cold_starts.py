"""benchmarks/cold_starts.py (issue 19, item 2's lever): every local solver
runs from the same points on dampopt's NLP, and none of them finds a design
on the NLP's grid better than the verified Model A optimum. No timing is
asserted here."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

import cold_starts  # noqa: E402

pytestmark = pytest.mark.slow  # builds 8 solvers (docs/development.md)

#: the best grid objective of Model A's shipped multistart (benchmarks/rivals.py: "dampopt starts within
#: 1e-06 of its best 3.99398838"); a start may use the 1e-6 of excess FEASIBLE_ATOL allows
MODEL_A_GRID_BEST = 3.99398838


def test_every_solver_runs_from_the_same_points_and_none_beats_the_verified_optimum(capsys):
    rows, best = cold_starts.bench(str(ROOT / "configs/modelA.yaml"), starts=4, seed=11, jit=False)
    assert set(rows) == {"IPOPT shipped", *(f"IPOPT + {k}" for k in cold_starts.IPOPT_VARIANTS),
                         *(f"SQP {k}" for k, o in cold_starts.SQP_VARIANTS.items() if "jit" not in o), "SLSQP-exact"}
    for r in rows.values():
        assert len(r.ends) == 4 and r.seconds > 0, r.name
        assert len(r.polished) == (4 if r.name.startswith("SQP") else 0), r.name
    assert any(o < float("inf") for o, _ in rows["IPOPT shipped"].ends)
    assert best >= MODEL_A_GRID_BEST * (1 - 1e-6)
    cold_starts.report(rows, best)
    out = capsys.readouterr().out
    assert all(name in out for name in rows) and "item 2 needs" in out
