"""The screening NLP (every other grid point) and the warm continuation from
it onto the study's full NLP, which the multistart relies on."""

import time

import numpy as np
import pytest

from dampopt import load_study
from dampopt.optimise import multistart
from dampopt.optimise.multistart import latin_hypercube
from dampopt.optimise.problem import NLP, Rows, StudyFunctions
from dampopt.optimise.runner import Grids, study_nlp


_SCREEN = multistart._screen


def build(path) -> NLP:
    study = load_study(path)
    return study_nlp(StudyFunctions(study), Grids(study))


# Model A (band + travel + rod area + validity), corrected Model B (+ harshness),
# Model H (two decouplers: two travel rows per frequency)
@pytest.mark.slow
@pytest.mark.parametrize("config", ["configs/modelA.yaml", "configs/modelB.yaml", "configs/embodiments/modelH.yaml"])
def test_coarse_constraints_are_the_full_ones_at_shared_points(root, config):
    nlp = build(root / config)
    coarse = nlp.coarse
    assert len(coarse.lbg) < 0.8 * len(nlp.lbg)
    rows = nlp.shared_rows(coarse)
    assert len(set(rows)) == len(rows)
    np.testing.assert_array_equal(nlp.lbg[rows], coarse.lbg)
    np.testing.assert_array_equal(nlp.ubg[rows], coarse.ubg)
    t = 0.7  # any epigraph level: the band rows are h2 − t in both
    for z in latin_hypercube(5, nlp.n, seed=0):
        v = np.append(z, t) if nlp.epigraph else z
        g_full = np.array(nlp.functions(v)[1]).ravel()
        g_coarse = np.array(coarse.functions(v)[1]).ravel()
        np.testing.assert_allclose(g_full[rows], g_coarse, rtol=1e-12, atol=1e-14)
    if nlp.block("travel ratio"):  # both grid ends are kept
        freqs, full = coarse.block("travel ratio").freqs_hz, nlp.block("travel ratio").freqs_hz
        assert freqs[0] == full[0] and freqs[-1] == full[-1]


@pytest.mark.slow
def test_continuation_from_a_screened_start_reaches_the_cold_optimum(root):
    nlp = build(root / "configs/modelA.yaml")
    band = nlp.block(Rows.BAND).span
    same = succeeded = 0
    for z0 in latin_hypercube(16, nlp.n, seed=1):
        short = nlp.coarse.solve(z0, stage="screen")
        short = nlp.coarse.solve(z0, warm=short.warm, stage="resume")
        warm = nlp.warm_from(nlp.coarse, short.warm)
        g = np.array(nlp.functions(warm.x)[1]).ravel()
        assert np.all(g[band] <= 1e-12)  # t lifted to the full band's peak
        cont, cold = nlp.solve(warm=warm), nlp.solve(z0)
        assert cont.violation <= 1e-6  # every continuation ends feasible
        succeeded += cont.success
        # the optimum is flat along CL (z differs by ~1e-2 at equal peaks), so
        # "the same optimum" is judged by its peak
        same += cold.success and abs(cont.objective / cold.objective - 1) < 1e-5
    # IPOPT's restoration phase can give up at the "decoupler off" point (peak
    # 4.533) although it is feasible: 1 of 16 here, 0 of 64 on seed 7, and as
    # often with IPOPT's default refinement (1 of 64 on seed 7)
    assert succeeded >= 15
    assert same >= 12  # most starts end where a cold solve from them ends (16 of 16 when written)


def _first_group_last(state, job):
    """Screening with the first group held back, so that the second ends first."""
    if job[0] == 0:
        time.sleep(0.3)
    return _SCREEN(state, job)


@pytest.mark.slow
def test_multistart_does_not_depend_on_the_number_of_workers(root, monkeypatch):
    """Screening groups are fixed by the candidate order: one worker and two
    screen, select and solve the same starts to the same results, under the
    same start indices whichever group is screened first."""
    nlp = build(root / "configs/modelA.yaml")
    serial, n_serial = multistart.solve_starts(nlp, 32, seed=2, factor=3, workers=1)
    monkeypatch.setattr(multistart, "_screen", _first_group_last)
    parallel, n_parallel = multistart.solve_starts(nlp, 32, seed=2, factor=3, workers=2)
    assert n_serial == n_parallel == 96 and len(serial) == len(parallel) == 32
    for a, b in zip(serial, parallel):
        np.testing.assert_array_equal(a.x0, b.x0)
        np.testing.assert_array_equal(a.x, b.x)
        assert (a.iterations, a.status) == (b.iterations, b.status)


def test_a_non_finite_response_is_a_failed_start_never_a_result(root, monkeypatch):
    """Issue 12, item 6: a start whose metric is not finite is recorded as failed."""
    nlp = build(root / "configs/modelA.yaml")
    z0 = np.full(nlp.n, 0.5)
    ok = nlp.solve(z0)
    assert ok.success and np.isfinite(ok.objective)
    monkeypatch.setattr(nlp, "merit", lambda z: (np.nan, 0.0))
    bad = nlp.solve(z0)
    assert not bad.success and bad.status == "Non_Finite_Response"
    assert bad.objective == np.inf and bad.violation == np.inf
