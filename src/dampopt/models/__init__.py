"""Absorber models, by the name a study config uses, and the arithmetic they
are written in: the vehicle parameters (Table 3-2), complex numbers and
fractions in s on CasADi expressions, the elimination of root equations into
rational transfers, the two-port passivity check and peak refinement."""

from .base import Model, Ports
from .baseline import Baseline, BaselineWithSpring
from .external import External
from .model_b import ModelB
from .monotube import ModelA, ModelC, ModelD, ModelE, ModelF, ModelG, ModelH, ModelI

MODELS: dict[str, type[Model]] = {m.name: m for m in (
    Baseline, ModelA, ModelB, ModelC, ModelD, ModelE, ModelF, ModelG, ModelH, ModelI, External)}

__all__ = ["MODELS", "Model", "Ports", "Baseline", "BaselineWithSpring", "ModelA", "ModelB", "ModelC", "ModelD", "ModelE",
           "ModelF", "ModelG", "ModelH", "ModelI", "External"]
