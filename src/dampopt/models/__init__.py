"""Absorber models, by the name a study config uses."""

from .base import Model, Ports
from .baseline import Baseline
from .external import External
from .model_a import ModelA
from .model_b import ModelB

MODELS: dict[str, type[Model]] = {m.name: m for m in (Baseline, ModelA, ModelB, External)}

__all__ = ["MODELS", "Model", "Ports", "Baseline", "ModelA", "ModelB", "External"]
