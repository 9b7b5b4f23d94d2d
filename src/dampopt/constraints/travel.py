"""The decoupler travel ratio (thesis Section 4.4, Table 4-1: |X_L/δ| ≤ 2 over
the grid range): the largest |X_L/δ| (or |X_L/Xr| for a model whose travel is
per unit road input) over the model's decouplers, bounded over a range."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from ..models.peaks import refine
from ..physics.frequency import band_grid
from pydantic import Field

from .base import FEASIBILITY_MARGIN, Entries, Measurement, Plot, Quantity, Setting, limit_note


class TravelEntries(Entries):
    """The travel ratio's entries in result.json's ``constraints`` (null where the model has no decoupler)."""

    travel_ratio_max: float | None = Field(description="the largest travel ratio over the range (-), refined "
                                                       "on the continuous frequency")
    travel_ratio_definition: str | None = Field(description="what the ratio is, e.g. '|XL/δ|; δ = x2 − x1'")
    travel_ratio_at_hz: float | None = Field(description="where the largest is (Hz)")
    travel_ratio_limit: float | None = Field(description="its limit (null: measured, not bounded)")
    travel_range_hz: tuple[float, float] | None = Field(description="the range it is bounded over (Hz)")


@dataclass(kw_only=True, frozen=True)
class TravelRatio(Quantity):
    """|X_L/δ| (-) of each of the model's travel ``outputs`` (per unit road
    input Xr where ``per_road``) over ``range_hz`` (Hz), sampled by the NLP on
    the study's grid (``grid_range_hz``, ``grid_points``) inside that range."""

    outputs: tuple[str, ...]
    per_road: bool
    range_hz: tuple[float, float]
    grid_range_hz: tuple[float, float]
    grid_points: int

    key = "travel_ratio"
    label = "travel ratio"
    order = 10
    points_key = "travel_points"
    always_reported = True
    entries_model = TravelEntries
    front_key = "limit"

    @classmethod
    def reported(cls, doc: dict) -> float | None:
        return doc["constraints"]["travel_ratio_max"]

    @classmethod
    def read(cls, section: Any, setting: Setting) -> tuple[Quantity | None, float | None]:
        on = section not in (None, "off", False)
        model = setting.model
        if not model.travel_outputs:
            if on:
                raise setting.fail("constraints.travel_ratio", f"{model.name} has no decoupler travel output")
            return None, None
        grid = setting.grid_range_hz
        rng = setting.within(section.range_hz or grid, "constraints.travel_ratio.range_hz") if on else grid
        q = cls(outputs=tuple(model.travel_outputs), per_road=model.travel_reference == "road", range_hz=rng,
                grid_range_hz=grid, grid_points=setting.grid_points)
        return q, section.limit if on else None

    def grid_hz(self) -> np.ndarray:
        f = band_grid(*self.grid_range_hz, self.grid_points, (self.range_hz,))
        return f[(f >= self.range_hz[0]) & (f <= self.range_hz[1])]

    def dense_edges_hz(self):
        return (self.range_hz,)

    def varies_with_vehicle(self) -> bool:
        return self.per_road  # |X_L/δ| is the absorber's; |X_L/Xr| the vehicle's too

    def level(self, limit: float) -> float:
        return (limit * (1 - FEASIBILITY_MARGIN)) ** 2

    def rows(self, fns, x, freqs_hz, level):
        # each frequency's decouplers together
        return ca.vec(fns.abs2_rows(x, "travel", 2 * np.pi * freqs_hz).T) / level

    def measure(self, fns, x, freqs_hz, modified, limit):
        sel = (freqs_hz >= self.range_hz[0]) & (freqs_hz <= self.range_hz[1])
        p = refine(lambda q: fns.evaluate(x, q).travel_max, freqs_hz[sel], modified.travel_max[sel], limit)
        return Measurement(p.max, p.at_hz, p)

    @property
    def definition(self) -> str:
        return (", ".join(f"|{y}/Xr|" if self.per_road else f"|{y}/δ|" for y in self.outputs)
                + ("" if self.per_road else "; δ = x2 − x1"))

    def entries(self, m, limit):
        return {"travel_ratio_max": m.value, "travel_ratio_definition": self.definition,
                "travel_ratio_at_hz": m.at_hz, "travel_ratio_limit": limit,
                "travel_range_hz": list(self.range_hz) if limit is not None else None}

    @classmethod
    def absent_entries(cls) -> dict:
        return dict.fromkeys(("travel_ratio_max", "travel_ratio_definition", "travel_ratio_at_hz",
                              "travel_ratio_limit", "travel_range_hz"))

    @classmethod
    def summary(cls, doc: dict) -> list[str]:
        c = doc["constraints"]
        if c["travel_ratio_max"] is None:
            return []
        what = c["travel_ratio_definition"].split(";")[0]
        return [f"  travel ratio max {what} {c['travel_ratio_max']:.4f} at {c['travel_ratio_at_hz']:.2f} Hz"
                f"{limit_note(c['travel_ratio_limit'])}"]

    def plot(self, modified, limit):
        return Plot(name="travel", title="decoupler travel", ylabel="|XL/δ| (-)", figure="Fig. 4-9", curve=modified.travel_max, curve_label="Decoupler", limit=limit)


KIND = TravelRatio
