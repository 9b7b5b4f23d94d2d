"""The study's objective: one metric over the objective band, aggregated as
its peak (the thesis' min–max, stated as an epigraph), its mean of
|H|^power, or its RMS on the study's ISO 8608 road; one class per
aggregate (``KINDS``), each saying how the NLP states it (``merit``), how
verification measures it (``value``), and how the exchange refines its
band when it is a quadrature (``doubled``)."""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any, ClassVar

import casadi as ca
import numpy as np

from .physics.frequency import mean_weights, road_rms, road_weights
from .physics.road import Road


@dataclass(frozen=True)
class Objective(ABC):
    """``metric`` (``quarter_car.METRICS``) over ``band_hz`` (Hz)."""

    metric: str
    band_hz: tuple[float, float]

    #: its name in the config (``objective.aggregate``) and in result.json
    aggregate: ClassVar[str]
    #: the NLP minimises an epigraph variable t ≥ |H(ω)|² at every band point (a min–max)
    epigraph: ClassVar[bool] = False
    #: the power of |H| a mean averages (1 but for ``Mean``), as result.json states it
    power: float = 1.0

    @classmethod
    def of(cls, metric: str, band_hz: tuple[float, float], power: float, road: Road) -> "Objective":
        """The objective of a config section's values; ``road``: the study's
        road, for an objective that integrates over it."""
        return cls(metric, band_hz, power)

    def band_grid(self, points: int) -> np.ndarray:
        """The NLP's band points (Hz)."""
        return np.linspace(*self.band_hz, points)

    @abstractmethod
    def value(self, values: np.ndarray, freqs_hz: np.ndarray) -> float:
        """The objective over samples ``values`` = |H| at ``freqs_hz`` (Hz)."""

    @abstractmethod
    def denormalise(self, merit: float, baseline_peak: float, scale: float) -> float:
        """The physical objective from the NLP's merit."""


@dataclass(frozen=True)
class Peak(Objective):
    """max |H| over the band (thesis Eq. 4.8's min–max): the NLP's epigraph t,
    exchanged by its peaks on the continuous frequency."""

    aggregate = "max"
    epigraph = True

    def value(self, values, freqs_hz):
        return float(np.max(values))

    def denormalise(self, merit, baseline_peak, scale):
        return math.sqrt(max(merit, 0.0)) * baseline_peak


@dataclass(frozen=True)
class Quadrature(Objective):
    """An objective that is a quadrature over the band: the NLP minimises its
    merit, and the exchange doubles the band until the quadrature converges."""

    @abstractmethod
    def merit(self, h2: Any, band_hz: np.ndarray, baseline: np.ndarray, baseline_peak: float) -> tuple[Any, float]:
        """The NLP's objective from |H|²/peak² at the band points ``band_hz``
        (symbols; peak: the baseline's ``baseline_peak``), and the scale that
        turns it back into the physical value (``denormalise``); ``baseline``:
        |H| of the baseline at the band points."""

    def doubled(self, freqs_hz: np.ndarray) -> np.ndarray:
        """The band with its midpoints added (the exchange's test of a converged quadrature)."""
        f = freqs_hz
        return np.sort(np.concatenate([f, (f[1:] + f[:-1]) / 2]))


@dataclass(frozen=True)
class Mean(Quadrature):
    """The mean of |H|^power over the band (composite Simpson)."""

    aggregate = "sum"

    def merit(self, h2, band_hz, baseline, baseline_peak):
        return ca.dot(ca.DM(mean_weights(band_hz)), h2 ** (self.power / 2)), 1.0

    def value(self, values, freqs_hz):
        return float(np.sum(mean_weights(freqs_hz) * values ** self.power))

    def denormalise(self, merit, baseline_peak, scale):
        return merit * baseline_peak ** self.power


@dataclass(kw_only=True, frozen=True)
class RoadRMS(Quadrature):
    """√∫|H|²·G df over the band on ``road`` (ISO 8608), normalised in the NLP
    by the baseline's; its band points are geometric (G ∝ 1/f² weights the
    low frequencies and the body mode)."""

    road: Road | None = None

    aggregate = "road_rms"

    @classmethod
    def of(cls, metric, band_hz, power, road):
        return cls(metric=metric, band_hz=band_hz, power=power, road=road)

    def band_grid(self, points):
        return np.geomspace(*self.band_hz, points)

    def merit(self, h2, band_hz, baseline, baseline_peak):
        wts = road_weights(band_hz, self.road)
        scale = float(np.sum(wts * baseline**2))
        return baseline_peak**2 * ca.dot(ca.DM(wts), h2) / scale, scale

    def value(self, values, freqs_hz):
        return road_rms(values, freqs_hz, self.road)

    def denormalise(self, merit, baseline_peak, scale):
        return math.sqrt(max(merit, 0.0) * scale)

    def doubled(self, freqs_hz):
        f = freqs_hz
        return np.sort(np.concatenate([f, np.sqrt(f[1:] * f[:-1])]))


#: the objective kinds by their config name
KINDS: dict[str, type[Objective]] = {k.aggregate: k for k in (Peak, Mean, RoadRMS)}
