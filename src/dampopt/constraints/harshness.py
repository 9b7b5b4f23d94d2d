"""Harshness (thesis Section 4.5): the dynamic stiffness the wheel sees,
D = Z22, relative to the baseline's over a band above the wheel hop,
max |D(jω)|/|D_baseline(jω)| ≤ 1 + ε; for a design whose ports include the
spring k12 (the external mount), the baseline is k12 + b12·s. Measured on
every design (30–150 Hz by default); bounded where the study says so, or
by default for a model whose thesis study bounds it (Model B)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..models.peaks import refine
from ..physics.response import magnitude
from pydantic import Field

from .base import FEASIBILITY_MARGIN, Entries, Measurement, Quantity, Setting, limit_note


class HarshnessEntries(Entries):
    """result.json's ``harshness`` section."""

    value: float = Field(description="max |D|/|D_baseline| over the band (-), refined on the continuous frequency")
    at_hz: float | None = Field(description="where the largest is (Hz)")
    band_hz: tuple[float, float] = Field(description="the band (Hz)")
    points: int | None = Field(None, description="the geometric grid it is measured on before refinement")
    refined: bool | None = Field(None, description="peaks refined on the continuous frequency")
    limit: float | None = Field(description="1 + ε (null: measured, not bounded)")

#: verification's samples of the harshness band (every peak then refined)
HARSHNESS_POINTS = 2001
#: the defaults of ``constraints.harshness`` (the schema's, and the band measured where it is off)
EPSILON = 0.01
BAND_HZ = (30.0, 150.0)
POINTS = 40


@dataclass(frozen=True)
class Harshness(Quantity):
    """max |D|/|D_baseline| (-) over ``band_hz`` (Hz), sampled by the NLP at
    ``points`` geometrically spaced frequencies."""

    band_hz: tuple[float, float]
    points: int

    key = "harshness"
    label = "harshness"
    order = 20
    points_key = "harshness_points"
    always_reported = True
    section = "harshness"
    entries_model = HarshnessEntries
    front_key, front_offset, baseline_level = "epsilon", 1.0, 1.0  # the limit is 1 + ε; the baseline's is 1

    @classmethod
    def reported(cls, doc: dict) -> float | None:
        return doc["harshness"]["value"]

    @classmethod
    def read(cls, section: Any, setting: Setting) -> tuple[Quantity | None, float | None]:
        if section is None:  # the model's default: on (with the defaults) or off
            return cls(BAND_HZ, POINTS), (1 + EPSILON if setting.model.harshness_by_default else None)
        if section in ("off", False):
            return cls(BAND_HZ, POINTS), None
        return cls(section.band_hz, section.points), 1 + section.epsilon

    def grid_hz(self) -> np.ndarray:
        return np.geomspace(*self.band_hz, self.points)

    def level(self, limit: float) -> float:
        return (limit * (1 - FEASIBILITY_MARGIN)) ** 2  # ((1 + ε)·(1 − margin))²

    def rows(self, fns, x, freqs_hz, level):
        return fns.abs2_rows(x, "stiffness", 2 * np.pi * freqs_hz) / (level * fns.baseline_stiffness_abs2(freqs_hz))

    def probe_band_hz(self):
        return self.band_hz

    def measure(self, fns, x, freqs_hz, modified, limit):
        fh = np.geomspace(*self.band_hz, HARSHNESS_POINTS)

        def ratio(q: np.ndarray, baseline=None) -> np.ndarray:
            base = fns.baseline([], q) if baseline is None else baseline
            return np.abs(fns.evaluate(x, q).stiffness) / magnitude(base.stiffness)
        # the samples' baseline once per grid (``baseline_on``): the same at every design
        p = refine(ratio, fh, ratio(fh, fns.baseline_on(fh)), limit)
        return Measurement(p.max, p.at_hz, p)

    def entries(self, m, limit):
        return {"value": m.value, "at_hz": m.at_hz, "band_hz": list(self.band_hz), "points": HARSHNESS_POINTS,
                "refined": True, "limit": limit}

    @classmethod
    def summary(cls, doc: dict) -> list[str]:
        h = doc["harshness"]
        return [f"  harshness max |D|/|D_baseline| {h['value']:.4f} over {h['band_hz'][0]:g}-{h['band_hz'][1]:g} Hz"
                f"{limit_note(h.get('limit'))}"]


KIND = Harshness
