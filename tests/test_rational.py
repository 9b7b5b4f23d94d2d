"""The NLP's rows (fractions in s, ``rational``) against the complex arithmetic
per frequency that verification uses, for every model and vehicle configured."""

from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from dampopt import load_study
from dampopt.models.cplx import C, horner, jw
from dampopt.models.rational import Rational, abs2_on_axis
from dampopt.optimise.multistart import latin_hypercube
from dampopt.optimise.problem import StudyFunctions

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = sorted(p.relative_to(ROOT).as_posix() for p in [*ROOT.glob("configs/*.yaml"),
                                                         *ROOT.glob("configs/embodiments/*.yaml")]
                 if p.name != "related.yaml")


def test_rational_arithmetic_matches_complex_values():
    """Sums over shared and distinct factors, products, and quotients that
    cancel factors give the values complex arithmetic gives."""
    rng = np.random.default_rng(3)
    a, b, c = (list(rng.normal(size=k)) for k in (3, 4, 2))
    omega = np.array([0.3, 2.0, 11.0, 70.0])

    def build(s):
        A, B, Cc = horner(a, s), horner(b, s), horner(c, s)
        za, zb = B / A, Cc / A            # a shared denominator
        det = za * zb - (s + 2.0) / A     # its square and itself: one lcm
        return (za + 1.0) / det + s * s / (Cc * B) - 3.0 * (zb / det)

    x = ca.SX.sym("w")
    expr = build(jw(x))
    want = np.array([float(ca.substitute(expr.abs2(), x, w)) for w in omega])
    r = build(Rational.s())
    got = np.array(ca.evalf(abs2_on_axis(*r.fraction(), omega))).ravel()
    np.testing.assert_allclose(got, want, rtol=1e-11)
    # dividing by det (denominator A²) cancels A against the numerator's A: A keeps power 1
    za = horner(b, Rational.s()) / horner(a, Rational.s())
    q = (za / (za * za))
    assert sorted(power for _, power in q.den.values()) == [1]


@pytest.mark.slow
@pytest.mark.parametrize("config", CONFIGS)
def test_nlp_rows_equal_the_complex_path(config):
    """|metric|², |travel|² (each decoupler) and |Z22|² as the NLP computes
    them (fractions in s on the grounded vehicle, complex arithmetic on the
    free one) equal ``StudyFunctions.evaluate`` at random designs. Measured
    worst disagreement of the fractions: 2e-12."""
    study = load_study(ROOT / config)
    fns = StudyFunctions(study)
    x = ca.SX.sym("x", len(fns.names))
    freqs = np.linspace(*study.grid.range_hz, 200)
    w = 2 * np.pi * freqs
    names = [*fns.metrics, "stiffness"] + (["travel"] if fns.has_travel else [])
    rows = ca.Function("rows", [x], [fns.abs2_rows(x, name, w) for name in names])
    tol = 1e-10
    for z in latin_hypercube(8, len(fns.names), seed=4):
        values = fns.physical(z)
        ref = fns.evaluate(values, freqs)
        for name, got in zip(names, rows(values)):
            got = np.array(got)
            if name == "travel":  # the complex path keeps the worst decoupler
                want, got = ref.travel_max ** 2, got.max(axis=1)
            elif name == "stiffness":
                want = np.abs(ref.stiffness) ** 2
            else:
                want = ref.magnitude(name) ** 2
            np.testing.assert_allclose(got.ravel(), want, rtol=tol, err_msg=f"{config}: {name}")


def test_complex_and_rational_share_one_operator_set():
    """C and Rational build the same transfer from the same code (horner)."""
    p = [1.0, 2.0, 3.0]
    assert isinstance(horner(p, jw(1.0)), C)
    r = horner(p, Rational.s())
    assert isinstance(r, Rational) and [float(v) for v in r.num] == p
