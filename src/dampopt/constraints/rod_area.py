"""The piston rod no larger than a fraction of the piston (thesis Table 4-1):
Ar ≤ k·Ap, measured as Ar/Ap on every design of a model with a rod."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from pydantic import Field

from .base import FEASIBILITY_MARGIN, Entries, Measurement, Quantity, Setting, limit_note


class RodAreaEntries(Entries):
    """The rod area's entries in result.json's ``constraints`` (null where the model has no rod)."""

    rod_area_ratio: float | None = Field(description="Ar/Ap (-)")
    rod_area_limit: float | None = Field(description="its limit k (null: measured, not bounded)")


@dataclass(frozen=True)
class RodArea(Quantity):
    """Ar/Ap (-), the rod area over the piston area."""

    key = "rod_area"
    label = "rod area"
    violation_name = "rod area ratio"
    order = 30
    gridded = False
    bound = 0.0  # (Ar − k·Ap)/Ap ≤ 0
    always_reported = True
    entries_model = RodAreaEntries

    @classmethod
    def read(cls, section: Any, setting: Setting) -> tuple[Quantity | None, float | None]:
        on = section not in (None, "off", False)
        has_rod = {"Ar", "Ap"} <= setting.params
        if on and not has_rod:
            raise setting.fail("constraints.rod_area", f"{setting.model.name} has no piston rod (Ar, Ap)")
        if on and not {"Ar", "Ap"} & setting.tuned and setting.values["Ar"] > section.k * setting.values["Ap"]:
            raise setting.fail("constraints.rod_area.k", f"the fixed Ar = {setting.values['Ar']:g} m^2 exceeds "
                               f"{section.k:g}·Ap = {section.k * setting.values['Ap']:g} m^2")
        return (cls() if has_rod else None), (section.k if on else None)

    def level(self, limit: float) -> float:
        return limit * (1 - FEASIBILITY_MARGIN)

    def rows(self, fns, x, freqs_hz, level):
        p = dict(fns.study.values)
        p.update({nm: x[i] for i, nm in enumerate(fns.names)})
        return (p["Ar"] - level * p["Ap"]) / p["Ap"]

    def measure(self, fns, x, freqs_hz, modified, limit):
        values = {**fns.study.values, **dict(zip(fns.names, map(float, x)))}
        return Measurement(values["Ar"] / values["Ap"])

    def entries(self, m, limit):
        return {"rod_area_ratio": m.value, "rod_area_limit": limit}

    @classmethod
    def absent_entries(cls) -> dict:
        return {"rod_area_ratio": None, "rod_area_limit": None}

    @classmethod
    def summary(cls, doc: dict) -> list[str]:
        c = doc["constraints"]
        return [] if c["rod_area_ratio"] is None else [
            f"  rod area Ar/Ap {c['rod_area_ratio']:.4f}{limit_note(c['rod_area_limit'])}"]


KIND = RodArea
