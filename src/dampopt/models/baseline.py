"""The baseline shock absorber: a linear damper, D(s) = b12·s (thesis Eq. 2.1)."""

from __future__ import annotations

from typing import Mapping

import casadi as ca

from .base import Model, Ports
from .cplx import C


class Baseline(Model):
    """Conventional shock absorber of rate b12 (Table 3-2); no decoupler."""

    name = "baseline"
    title = "Baseline linear shock absorber"
    source = "thesis Eq. 2.1, Table 3-2"
    parameters = ()

    def equations(self, p: Mapping[str, ca.SX], s: ca.SX):
        force = p["b12"] * s * (self.x2 - self.x1)
        return [], {}, {"F1": force, "F2": force}

    def closed_form(self, p: Mapping[str, ca.SX], s: C) -> Ports:
        return Ports.one_port(s * p["b12"])

    @classmethod
    def vehicle(cls, values: Mapping[str, float]) -> tuple[float, ...]:
        """The values (SI) of the baseline's symbols among ``values``: all its
        responses depend on, so the key of what is computed once per vehicle."""
        return tuple(float(values[name]) for name in cls().symbols)

    @classmethod
    def vehicle_values(cls, vehicle: tuple[float, ...]) -> dict[str, float]:
        """The values (SI) by symbol of a key made by ``vehicle``."""
        return dict(zip(cls().symbols, vehicle))


class BaselineWithSpring(Baseline):
    """The baseline with the coil spring counted in its ports, D(s) = k12 + b12·s:
    what a model whose ports include the spring (the external mount) is
    compared with, so that harshness compares like with like."""

    name = "baseline_with_spring"
    title = "Baseline linear shock absorber and coil spring"
    source = "thesis Eq. 2.1, Table 3-2"
    includes_spring = True

    def equations(self, p: Mapping[str, ca.SX], s: ca.SX):
        force = (p["k12"] + p["b12"] * s) * (self.x2 - self.x1)
        return [], {}, {"F1": force, "F2": force}

    def closed_form(self, p: Mapping[str, ca.SX], s: C) -> Ports:
        return Ports.one_port(s * p["b12"] + p["k12"])
