"""Suspension working space on the free vehicle: the peak relative motion of
body and wheel per unit road input, max |X2 − X1|/|Xr| over a band ≤ a limit
(the rattle space a design may use; the thesis bounds only the decoupler's
travel). Reported only where a study bounds it."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..models.peaks import refine
from ..physics.response import magnitude
from pydantic import BaseModel, Field

from .base import FEASIBILITY_MARGIN, Entries, Measurement, Plot, Quantity, Setting, limit_note


class WorkingSpaceResult(BaseModel):
    """``constraints.working_space`` in result.json."""

    max: float = Field(description="the largest |X2 − X1|/|Xr| over the band (-), refined on the continuous frequency")
    at_hz: float | None = Field(description="where the largest is (Hz)")
    limit: float | None = Field(description="its limit (null: measured, not bounded)")
    band_hz: tuple[float, float] = Field(description="the band (Hz)")
    definition: str


class WorkingSpaceEntries(Entries):
    """The working space's entry in result.json's ``constraints`` (absent where the study has none)."""

    working_space: WorkingSpaceResult | None = None

DEFINITION = "|X2 − X1|/|Xr|"


def _relative(r) -> np.ndarray:
    return magnitude(r.X2 - r.X1)


@dataclass(frozen=True)
class WorkingSpace(Quantity):
    """max |X2 − X1|/|Xr| (-) over ``band_hz`` (Hz), sampled by the NLP at
    ``points`` geometrically spaced frequencies: the body mode's peak (near
    1.5 Hz) is sharp, and even points 0.3 Hz apart let a start look
    feasible between them that the exchange then finds is not."""

    band_hz: tuple[float, float]
    points: int

    key = "working_space"
    label = "working space"
    order = 25
    points_key = "working_space_points"
    entries_model = WorkingSpaceEntries
    front_key = "limit"

    @classmethod
    def reported(cls, doc: dict) -> float | None:
        ws = doc["constraints"].get("working_space")
        return None if ws is None else ws["max"]

    @classmethod
    def read(cls, section: Any, setting: Setting) -> tuple[Quantity | None, float | None]:
        if section in (None, "off", False):
            return None, None
        setting.needs_free("constraints.working_space", "the working space |X2 − X1|",
                           "the grounded quarter car has no body motion")
        band = setting.within(section.band_hz or setting.grid_range_hz, "constraints.working_space.band_hz")
        return cls(band, section.points), section.limit

    def varies_with_vehicle(self) -> bool:
        return True

    def grid_hz(self) -> np.ndarray:
        return np.geomspace(*self.band_hz, self.points)

    def dense_edges_hz(self):
        return (self.band_hz,)

    def level(self, limit: float) -> float:
        return (limit * (1 - FEASIBILITY_MARGIN)) ** 2

    def transfers(self, ports, vehicle_response):
        return {"working_space": [vehicle_response.X2 - vehicle_response.X1]}

    def rows(self, fns, x, freqs_hz, level):
        return fns.abs2_rows(x, "working_space", 2 * np.pi * freqs_hz) / level

    def measure(self, fns, x, freqs_hz, modified, limit):
        sel = (freqs_hz >= self.band_hz[0]) & (freqs_hz <= self.band_hz[1])
        p = refine(lambda q: _relative(fns.evaluate(x, q)), freqs_hz[sel], _relative(modified)[sel], limit)
        return Measurement(p.max, p.at_hz, p)

    def entries(self, m, limit):
        return {"working_space": {"max": m.value, "at_hz": m.at_hz, "limit": limit, "band_hz": list(self.band_hz),
                                  "definition": DEFINITION}}

    @classmethod
    def summary(cls, doc: dict) -> list[str]:
        w = doc["constraints"].get("working_space")
        if w is None:
            return []
        return [f"  working space max {DEFINITION} {w['max']:.4f} at {w['at_hz']:.2f} Hz{limit_note(w['limit'])}"]

    def plot(self, modified, limit):
        return Plot(name="working_space", title="suspension working space", ylabel=f"{DEFINITION} (-)", figure="cf. Fig. 3-6",
                    curve=_relative(modified), curve_label="Modified", limit=limit)


KIND = WorkingSpace
