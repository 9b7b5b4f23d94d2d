"""A quadrature objective's band in mapped chunks (``NLP(chunked=True)``, the
exchange's refined bands) is the same problem as the band inline: the same
merit, rows and derivatives to rounding, at designs across the box; the
exchange builds it for a refined band only; it pickles (a spawned worker)."""

from __future__ import annotations

import pickle
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from dampopt import load_study
from dampopt.optimise.exchange import Exchange
from dampopt.optimise.problem import NLP, QUADRATURE_CHUNK, StudyFunctions
from dampopt.optimise.runner import Grids, study_nlp


pytestmark = pytest.mark.slow  # builds NLPs of 241 band points and their IPOPT instances (docs/development.md)

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def road():
    spec = load_study(ROOT / "configs/modelA_road.yaml")
    return study_nlp(StudyFunctions(spec), Grids(spec))


def _pair(base: NLP, band: np.ndarray) -> tuple[NLP, NLP]:
    args = (base.fns, band, base.grids, base.baseline_peak, base.screen_iterations, base.linear_solver)
    return NLP(*args, slots=4), NLP(*args, slots=4, chunked=True)


def test_chunks_are_the_inline_band_to_rounding(road):
    band = road.quadrature.doubled(road.band_hz)  # 241 points: one whole chunk and one padded
    assert len(band) % QUADRATURE_CHUNK
    inline, chunked = _pair(road, band)
    assert not inline.chunked and chunked.chunked and inline.scale == chunked.scale
    p = inline.inputs()["p"]  # the slots' default frequencies and the case's numbers, the same for both
    assert np.array_equal(np.array(p), np.array(chunked.inputs()["p"]))
    grads = []
    for nlp in (inline, chunked):
        v, q = ca.MX.sym("x", nlp.n), ca.MX.sym("p", nlp.n_params)
        f, g = nlp._oracle(v, q)
        grads.append(ca.Function("d", [v, q], [f, g, ca.gradient(f, v), ca.jacobian(g, v), ca.hessian(f, v)[0]]))
    for z in np.random.default_rng(3).random((5, road.n)):
        a, b = (tuple(np.array(o) for o in d(z, p)) for d in grads)
        scale = max(1.0, float(np.abs(a[0]).max()))  # the merit's: the sums' terms are of its order
        for u, w in zip(a, b):  # (the gradient cancels to ~1e-7 near the optimum: rounding is absolute)
            assert np.allclose(u, w, rtol=1e-9, atol=1e-12 * scale), (u, w)
        assert inline.merit(z) == pytest.approx(chunked.merit(z), rel=1e-12)


def test_the_exchange_chunks_its_refined_bands_only(road):
    ex = Exchange(road, 100)
    assert not ex.slot_nlp().chunked and not ex.slot_nlp(road.band_hz, slots=8).chunked
    assert ex.slot_nlp(road.quadrature.doubled(road.band_hz)).chunked


def test_a_chunked_nlp_pickles_and_solves_alike(road):
    _, chunked = _pair(road, road.quadrature.doubled(road.band_hz))
    again = pickle.loads(pickle.dumps(chunked))
    z = np.full(road.n, 0.4)
    assert again.merit(z) == chunked.merit(z)
    warm = road.solve(z).warm
    a = chunked.solve(warm=chunked.warm_from(road, warm), stage="exchange")
    b = again.solve(warm=again.warm_from(road, warm), stage="exchange")
    assert a.success and a.objective == b.objective
