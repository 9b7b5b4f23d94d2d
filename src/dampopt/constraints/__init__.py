"""Design quantities and the constraints on them, one kind per module
(``base`` says what a kind is): every other module of this package names its
kind as ``KIND``, and ``KINDS`` holds them in the order of their NLP rows."""

from __future__ import annotations

import importlib
import pkgutil

from .base import FEASIBILITY_MARGIN, FEASIBILITY_RTOL, Constraint, Entries, Measurement, Plot, Quantity, Setting


def _kinds() -> tuple[type[Quantity], ...]:
    modules = (importlib.import_module(f"{__name__}.{m.name}") for m in pkgutil.iter_modules(__path__)
               if m.name != "base")
    return tuple(sorted((m.KIND for m in modules), key=lambda k: k.order))


#: every kind, in the order of their rows in the NLP (the committed results' order)
KINDS = _kinds()

__all__ = ["KINDS", "Constraint", "Entries", "Measurement", "Plot", "Quantity", "Setting", "FEASIBILITY_MARGIN",
           "FEASIBILITY_RTOL"]
