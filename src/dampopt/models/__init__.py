"""Absorber models, by the name a study config uses."""

from .base import Model, Ports
from .baseline import Baseline
from .external import External
from .model_b import ModelB
from .monotube import ModelA, ModelC, ModelD, ModelE, ModelF, ModelG, ModelH, ModelI

MODELS: dict[str, type[Model]] = {m.name: m for m in (
    Baseline, ModelA, ModelB, ModelC, ModelD, ModelE, ModelF, ModelG, ModelH, ModelI, External)}

__all__ = ["MODELS", "Model", "Ports", "Baseline", "ModelA", "ModelB", "ModelC", "ModelD", "ModelE",
           "ModelF", "ModelG", "ModelH", "ModelI", "External"]
