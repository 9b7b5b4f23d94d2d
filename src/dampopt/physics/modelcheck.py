"""Sampled checks of a model's responses, run when a model file is read.

A declared model (``models.declared``) is refused unless, at its defaults and
at random points around them (each parameter ×0.5…×2): the static problem
A(0) is regular, the normalised parameter (Rh) is finite, every transfer of
every output (F1, F2, each travel) is finite, the responses over
0.01–1000 Hz (ports, travel, metrics) are finite (``response``), and the absorber is passive
there (``models.passivity``, the test every result gets), unless the file
says ``expect_passive: false``.
"""

from __future__ import annotations

import numpy as np

from ..models.base import Model
from ..models.declared import ModelFileError
from ..models.parameters import VEHICLE
from ..models.passivity import worst_sample
from .response import ResponseFunction

#: the frequencies (Hz) a model's responses are sampled at
CHECK_HZ = np.geomspace(0.01, 1000, 400)


def check_model(model: Model, samples: int = 5, seed: int = 0) -> None:
    """Raise ``ModelFileError`` naming the key at fault when a sample fails."""
    try:
        _check_samples(model, samples, seed)
    except ValueError as err:
        raise ModelFileError("equations", str(err)) from None
    except (ZeroDivisionError, OverflowError, FloatingPointError):
        raise ModelFileError("equations", "an expression divides by zero or overflows at the defaults") from None


def _check_samples(model: Model, samples: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    base = {q.name: q.default for q in VEHICLE + model.parameters}
    own = {q.name for q in model.parameters}
    for k in range(samples):
        p = dict(base) if k == 0 else {n: v * (2.0 ** rng.uniform(-1, 1) if n in own else 1.0)
                                       for n, v in base.items()}
        trial = {**p, model.normalised.name: 1.0} if model.normalised else p
        M, _ = model.transfer_polys(trial)
        m0 = float(M[0]) if M else 0.0
        if not np.isfinite(m0) or m0 == 0.0:
            raise ModelFileError("equations", "the static problem A(0) is singular: write the unknowns as "
                                 "displacements, volumes and pressures, not rates")
        where = "the defaults" if k == 0 else "a sample point"
        p = {n: float(v) for n, v in model.normalise(p).items()}
        bad = [n for n, v in p.items() if not np.isfinite(v)]
        if bad:
            raise ModelFileError("normalised", f"{bad[0]} is not finite at {where}: an expression divides "
                                 "by zero")
        # every output, not only the equations: CasADi folds XL/(Ap - Ap) or a NaN
        # power into a transfer that is silently 0 or NaN (issue 18)
        M, N = model.transfer_polys(p)
        if not all(np.isfinite(float(c)) for c in M):
            raise ModelFileError("equations", f"det A(s) is not finite at {where}: an expression divides by zero")
        for (y, _), n in N.items():
            if not all(np.isfinite(float(c)) for c in n):
                raise ModelFileError(f"outputs.{y}", f"not finite at {where}: an expression divides by zero "
                                     "or takes a power of a negative number")
        r = ResponseFunction(model, p)([], CHECK_HZ)
        what = r.nonfinite()
        if what:
            raise ModelFileError("equations", f"{what} is not finite at {where}: det A(jω) vanishes")
        if model.expect_passive:
            passive, worst_hz = worst_sample(r.Z, CHECK_HZ)
            if not passive:
                raise ModelFileError("equations", f"not passive at {where}: "
                                     f"delivers power at {worst_hz:.3g} Hz (set expect_passive: false "
                                     f"to study such a model anyway)")
