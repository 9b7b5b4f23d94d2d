"""An RMS response of the free quarter car on the study's ISO 8608 road
(``road:``): body acceleration (ride), dynamic tyre load (road holding) or
suspension travel (working space), σ = √∫|H(j2πf)|²·G(f) df over the road
band (``physics.road``) ≤ a limit. The ride–handling trade-off of the free
vehicle is a front against the tyre load (``campaign.front``).

The NLP holds the quadrature on ``points`` geometric frequencies (composite
Simpson in ln f, ``physics.frequency.quadrature_weights``); verification
doubles them until the RMS changes by less than ``QUADRATURE_RTOL``
(relative), so the value reported and judged is the converged integral, and
the NLP's own is reported beside it. Reported only where a study bounds it."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import casadi as ca
import numpy as np
from pydantic import BaseModel, Field

from ..physics.frequency import road_rms, road_weights
from ..physics.response import magnitude
from ..physics.road import Road
from .base import FEASIBILITY_MARGIN, Entries, Measurement, Quantity, Setting, limit_note

#: the doubling of verification's quadrature stops when the RMS changes by less than this (relative)
QUADRATURE_RTOL = 1e-9
#: and gives up (reporting the last change) beyond this many points
MAX_POINTS = 2**16 + 1

#: response → (what it is, unit); its transfer per unit road input is ``transfer``
RESPONSES: dict[str, tuple[str, str]] = {
    "body_acceleration": ("body acceleration |s²X1/Xr|", "m/s²"),
    "tyre_load": ("dynamic tyre load k2r·|X2/Xr − 1|", "N"),
    "suspension_travel": ("suspension travel |X2 − X1|/|Xr|", "m"),
}
Response = Literal["body_acceleration", "tyre_load", "suspension_travel"]


def transfer(response: str, r: Any) -> Any:
    """The response's transfer per unit road input, without the tyre rate
    (``gain``), from a vehicle response (symbolic, ``quarter_car.VehicleResponse``)
    or a numeric one (``physics.response.Response``): both hold X1, X2 and the metrics."""
    if response == "body_acceleration":
        return r.metrics["body_acceleration"]
    if response == "tyre_load":
        return r.metrics["relative_position"]
    return r.X2 - r.X1


class RoadRMSResult(BaseModel):
    """``constraints.road_rms`` in result.json."""

    response: str = Field(description="body_acceleration, tyre_load or suspension_travel")
    definition: str
    unit: str
    rms: float = Field(description="the design's RMS on the road (the unit), the converged quadrature")
    baseline_rms: float = Field(description="the baseline's, the same quadrature")
    limit: float | None = Field(description="its limit (null: measured, not bounded)")
    road: str = Field(description="the ISO 8608 road: class, speed, band")
    nlp_points: int = Field(description="the NLP's quadrature points (geometric over the road band)")
    nlp_rms: float = Field(description="the RMS on the NLP's points")
    converged_points: int = Field(description="the points of the reported RMS")
    quadrature_change_relative: float = Field(description="the RMS's change at the last doubling")


class RoadRMSEntries(Entries):
    """The road RMS's entry in result.json's ``constraints`` (absent where the study has none)."""

    road_rms: RoadRMSResult | None = None


@dataclass(frozen=True)
class RoadMeasurement(Measurement):
    """A road RMS measured: the converged value, the baseline's, the NLP's and the quadrature's evidence."""

    baseline: float = 0.0
    nlp_value: float = 0.0
    points: int = 0
    change: float = 0.0


@dataclass(frozen=True)
class RoadRMSLimit(Quantity):
    """σ of ``response`` (``RESPONSES``, its unit) on ``road``, the NLP's
    quadrature on ``points`` geometric frequencies over the road band."""

    response: str
    road: Road
    points: int

    key = "road_rms"
    label = "road RMS"
    order = 27
    gridded = False
    entries_model = RoadRMSEntries
    front_key = "limit"

    @classmethod
    def read(cls, section: Any, setting: Setting) -> tuple[Quantity | None, float | None]:
        if section in (None, "off", False):
            return None, None
        setting.needs_free("constraints.road_rms", "a road RMS", "the ISO 8608 road moves the whole quarter car")
        return cls(section.response, setting.road, section.points), section.limit

    @classmethod
    def reported(cls, doc: dict) -> float | None:
        r = doc["constraints"].get("road_rms")
        return None if r is None else r["rms"]

    @classmethod
    def reported_baseline(cls, doc: dict) -> float | None:
        r = doc["constraints"].get("road_rms")
        return None if r is None else r["baseline_rms"]

    def varies_with_vehicle(self) -> bool:
        return True

    def unit(self) -> str:
        return RESPONSES[self.response][1]

    def front_axis(self) -> tuple[str, str]:
        what, unit = RESPONSES[self.response]
        return f"RMS {what.split(' |')[0].split(' k2r')[0]} on the road", unit

    def of_damper(self, damper_at, values):
        return self.converged(damper_at, values)[0]

    def grid(self, points: int | None = None) -> np.ndarray:
        """The quadrature's frequencies (Hz): the NLP's, or ``points`` of them."""
        return np.geomspace(*self.road.band_hz, points or self.points)

    def level(self, limit: float) -> float:
        return (limit * (1 - FEASIBILITY_MARGIN)) ** 2

    def transfers(self, ports, vehicle_response):
        return {"road_rms": [transfer(self.response, vehicle_response)]}

    def _gain(self, values: dict) -> float:
        """The response per unit of its transfer: the tyre rate k2r (N/m) for the tyre load, else 1."""
        return values["k2r"] if self.response == "tyre_load" else 1.0

    def rows(self, fns, x, freqs_hz, level):
        f = self.grid()
        weights = road_weights(f, self.road) * self._gain(fns.study.values) ** 2
        return ca.dot(ca.DM(weights), fns.abs2_rows(x, "road_rms", 2 * np.pi * f)) / level

    def rms(self, response_at: Any, values: dict, points: int) -> float:
        """σ on ``points`` quadrature frequencies, ``response_at(f)`` the responses there (``Response``)."""
        f = self.grid(points)
        return self._gain(values) * road_rms(magnitude(transfer(self.response, response_at(f))), f, self.road)

    def converged(self, response_at: Any, values: dict) -> tuple[float, float, int, float]:
        """(σ converged by doubling the points, σ on the NLP's points, the points, the last change)."""
        n, first = self.points, self.rms(response_at, values, self.points)
        value, change = first, np.inf
        while change > QUADRATURE_RTOL and 2 * n - 1 <= MAX_POINTS:
            n = 2 * n - 1
            finer = self.rms(response_at, values, n)
            change, value = abs(finer - value) / abs(finer), finer
        return value, first, n, change

    def measure(self, fns, x, freqs_hz, modified, limit):
        values = fns.study.values
        value, nlp_value, points, change = self.converged(lambda f: fns.evaluate(x, f), values)
        baseline = self.converged(fns.baseline_on, values)[0]
        return RoadMeasurement(value, baseline=baseline, nlp_value=nlp_value, points=points, change=change)

    def entries(self, m, limit):
        assert isinstance(m, RoadMeasurement)
        what, unit = RESPONSES[self.response]
        road = self.road
        return {"road_rms": {
            "response": self.response, "definition": f"RMS of the {what} on the road", "unit": unit,
            "rms": m.value, "baseline_rms": m.baseline, "limit": limit,
            "road": f"ISO 8608 class {road.road_class} at {road.speed_m_s:g} m/s over "
                    f"{road.band_hz[0]:g}-{road.band_hz[1]:g} Hz",
            "nlp_points": self.points, "nlp_rms": m.nlp_value, "converged_points": m.points,
            "quadrature_change_relative": m.change}}

    @classmethod
    def summary(cls, doc: dict) -> list[str]:
        r = doc["constraints"].get("road_rms")
        if r is None:
            return []
        return [f"  road RMS {r['response'].replace('_', ' ')} {r['rms']:.6g} {r['unit']} (baseline "
                f"{r['baseline_rms']:.6g}){limit_note(r['limit'])}, {r['road']}"]


KIND = RoadRMSLimit
