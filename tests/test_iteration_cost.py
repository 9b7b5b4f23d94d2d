"""benchmarks/iteration_cost.py (issue 19, item 5) cannot rot: the Model H
family's configs, the counts of a tiny study and both commands' output. No
timing is asserted here."""

from __future__ import annotations

import ctypes
import re
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

import iteration_cost  # noqa: E402
from dampopt import load_study  # noqa: E402
from dampopt.models import ModelH  # noqa: E402
from dampopt.optimise import kkt  # noqa: E402
from dampopt.optimise.problem import StudyFunctions  # noqa: E402
from dampopt.optimise.runner import Grids, study_nlp  # noqa: E402


@pytest.fixture(scope="module")
def model_a():
    study = load_study(ROOT / "configs/modelA.yaml")
    nlp = study_nlp(StudyFunctions(study), Grids(study))
    twin = iteration_cost.twin(nlp, iteration_cost.TIMING)
    return nlp, twin, iteration_cost.count(nlp, twin)


def test_the_model_h_family_tunes_5_to_11_of_model_h_parameters():
    names = {p.name for p in ModelH.parameters}
    full = {t.name for t in load_study(ROOT / "configs/embodiments/modelH.yaml").tuned}
    tuned = []
    for n, path in zip(range(5, 12), iteration_cost.FAMILY):
        study = load_study(ROOT / path)
        assert study.model.name == "modelH" and len(study.tuned) == n
        tuned.append([t.name for t in study.tuned])
        assert set(tuned[-1]) <= names
    assert all(a == b[:len(a)] for a, b in zip(tuned, tuned[1:]))  # each member adds one parameter
    assert set(tuned[-1]) == full


def test_counts_are_positive_and_the_same_from_the_twin(model_a):
    nlp, twin, counted = model_a
    for name in ("nlp_g", "nlp_jac_g", "nlp_hess_l"):
        assert 0 < counted.flops[name] <= counted.instructions[name]
    assert all(v > 0 for v in counted.kkt())
    # the twin the counts fall back on (compiled instances) has the instance's SX algorithms
    solver = nlp.solver("full")
    for name in iteration_cost.FUNCTIONS:
        assert solver.get_function(name).is_a("SXFunction")
        assert iteration_cost.flops(twin.get_function(name)) == counted.flops[name]


@pytest.mark.skipif(kkt.library() is None, reason="the arrowhead solver was not built")
def test_the_kkt_count_is_the_arrowhead_solvers_own(model_a):
    """kkt_flops' factorisation equals the OPS ma27ad_ of arrow_ldl.c reports
    for IPOPT's augmented system of Model A (x; per inequality row s, y)."""
    nlp, _, counted = model_a
    solver = nlp.solver("full")
    jr, jc = solver.get_function("nlp_jac_g").sparsity_out(1).get_triplet()
    hr, hc = solver.get_function("nlp_hess_l").sparsity_out(0).get_triplet()
    nx, m = nlp.n + int(nlp.epigraph), len(nlp.lbg)
    assert iteration_cost.kkt_size(nlp) == (nx, nx + 2 * m)
    assert not np.any(nlp.lbg == nlp.ubg)  # inequality rows only: nodes s_i = nx + 2i, y_i = nx + 2i + 1
    s, y = nx + 2 * np.arange(m), nx + 2 * np.arange(m) + 1
    irn = np.concatenate([np.arange(nx), hr, s, y, y, y[jr]])
    icn = np.concatenate([np.arange(nx), hc, s, s, y, jc])
    n = nx + 2 * m
    ints = lambda k: (ctypes.c_int * k)()  # noqa: E731
    ikeep, iw1, info, icntl, iw = ints(3 * n), ints(2 * n), ints(20), ints(30), ints(1)
    cntl, ops = (ctypes.c_double * 5)(), ctypes.c_double()
    lib = ctypes.CDLL(kkt.library())
    lib.ma27ad_(ctypes.byref(ctypes.c_int(n)), ctypes.byref(ctypes.c_int(len(irn))),
                (ctypes.c_int * len(irn))(*(irn + 1)), (ctypes.c_int * len(icn))(*(icn + 1)), iw,
                ctypes.byref(ctypes.c_int(1)), ikeep, iw1, ctypes.byref(ctypes.c_int()), ctypes.byref(ctypes.c_int()),
                icntl, cntl, info, ctypes.byref(ops))
    assert info[0] == 0
    assert ops.value == pytest.approx(counted.kkt()[0], rel=1e-12)


@pytest.mark.slow
def test_the_commands_print_their_checks(capsys):
    iteration_cost.main(["--quick", str(ROOT / "configs/modelA.yaml")])
    out = capsys.readouterr().out
    assert re.search(r"modelA: model-dependent part within 3× of its count: (met|NOT met) \(ratio \d+\.\d+\)", out)
    iteration_cost.main(["--growth", "--quick", *(str(ROOT / p) for p in iteration_cost.FAMILY[:2])])
    out = capsys.readouterr().out
    assert re.search(r"growth exponent of the time per start: n\^-?\d+\.\d+; no worse than n\^1\.5: (met|NOT met)", out)
