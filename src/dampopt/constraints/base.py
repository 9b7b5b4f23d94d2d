"""What a constraint is: a design quantity that verification measures on
every design it applies to (``Quantity``), and a limit on it (``Constraint``).

One kind per module of this package (its ``KIND``): it reads its section of
the study config (``constraints.<key>``; the section's pydantic class lives in
``config.schema``), states its rows of the NLP (``rows``, at grid frequencies
or at the exchange's slot frequencies), measures itself on the verified
response (``measure``), and writes its result.json entries, its summary
line and its plot. The NLP, the exchange, verification, the report and the
plots loop over the study's quantities and constraints; a constraint that is
off is absent.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any, Callable, ClassVar, Protocol

import numpy as np
from pydantic import BaseModel, ConfigDict

from ..models.base import Model
from ..models.peaks import Peaks
from ..physics.response import Response, ResponseFunction
from ..physics.road import Road

#: the NLP's limits are backed off by this (relative, on magnitudes), so that a
#: solution within IPOPT's constraint tolerance still meets every limit to 1e-6
FEASIBILITY_MARGIN = 1e-7
#: a constraint holds when its converged maximum is ≤ limit·(1 + FEASIBILITY_RTOL)
FEASIBILITY_RTOL = 1e-6


class StudyFunctions(Protocol):
    """What a kind's rows and measurement use of a study's functions
    (``optimise.problem.StudyFunctions``, which the optimiser builds)."""

    study: Any
    names: list[str]
    baseline: ResponseFunction

    def abs2_rows(self, x: Any, response: str, omega: Any) -> Any:
        """|response(jω)|² rows at tuned values x (symbols) and ω (rad/s)."""

    def baseline_stiffness_abs2(self, freqs_hz: Any) -> Any:
        """|Z22(jω)|² of the baseline at frequencies (Hz)."""

    def evaluate(self, x: np.ndarray, freqs_hz: np.ndarray) -> Response:
        """The study's responses at tuned values x over a grid (Hz)."""


@dataclass(kw_only=True, frozen=True)
class Setting:
    """What a kind reads its config section with: the study's model, vehicle,
    parameter values and names, tuned names, frequency grid (Hz), and the
    reader's error (``fail(key, message)``) and band check (``within``)."""

    model: Model
    vehicle: str
    values: dict[str, float]
    params: frozenset[str]
    tuned: frozenset[str]
    grid_range_hz: tuple[float, float]
    grid_points: int
    road: Road
    fail: Callable[[str, str], Exception]
    within: Callable[[tuple[float, float], str], tuple[float, float]]

    def needs_free(self, key: str, what: str, because: str) -> None:
        """Refuse the section at ``key`` unless the study's vehicle is the free quarter car:
        "{what} needs vehicle: free ({because})"."""
        if self.vehicle != "free":
            raise self.fail(key, f"{what} needs vehicle: free ({because})")


class Entries(BaseModel):
    """A kind's result.json entries, typed: what ``Result`` reads them back as
    (its section's model is built from its kinds' ``entries_model``). Entries
    may gain keys, never lose or rename one."""

    model_config = ConfigDict(extra="allow")


@dataclass(frozen=True)
class Measurement:
    """A quantity on a verified design: its converged value (a maximum over
    frequency refined on the continuous frequency, for a gridded quantity),
    where (Hz), and the refined local maxima (what the exchange adds)."""

    value: float
    at_hz: float | None = None
    peaks: Peaks | None = None
    #: what the value must stay below its limit by: the bound on its own discretisation error
    #: (a time-domain metric's, from its half-step re-simulation); 0 where it is converged
    margin: float = 0.0


@dataclass(kw_only=True, frozen=True)
class Plot:
    """A quantity's plot over the verification grid: file stem, title, y
    label, the thesis figure it mirrors, the design's curve and its legend
    label, and its limit."""

    name: str
    title: str
    ylabel: str
    figure: str
    curve: np.ndarray
    curve_label: str
    limit: float | None


class Quantity(ABC):
    """A design quantity a study reports and may bound. Subclasses declare
    their config ``key`` (``constraints.<key>``), their ``label`` (their rows'
    name in the NLP, the exchange and the violations), their rows' ``order``
    in the NLP, and whether they are ``gridded`` (sampled over frequency and
    exchanged) or a design ratio."""

    key: ClassVar[str]
    label: ClassVar[str]
    order: ClassVar[int]
    gridded: ClassVar[bool] = True
    #: its rows' upper bound in the NLP (each row ≤ it where the constraint holds)
    bound: ClassVar[float] = 1.0
    #: the name a violation is reported under (default: the label)
    violation_name: ClassVar[str | None] = None
    #: result.json's ``verification.optimiser_grid`` key for its NLP points, if it has one
    points_key: ClassVar[str | None] = None
    #: its entries are written for every study (null where it does not apply), a contract of result.json
    always_reported: ClassVar[bool] = False
    #: IPOPT may take its rows' exact second derivatives; False: a study bounding it runs IPOPT on a
    #: limited-memory (L-BFGS) Hessian of the Lagrangian, its rows' being too dear to evaluate
    exact_hessian: ClassVar[bool] = True

    @classmethod
    @abstractmethod
    def read(cls, section: Any, setting: Setting) -> tuple["Quantity | None", float | None]:
        """From its config section (``off``, settings, or None when absent):
        the quantity the study reports (None: not this study's) and its
        limit (None: no constraint)."""

    def varies_with_vehicle(self) -> bool:
        """Its value depends on the vehicle's masses and tyre, so a study of
        several vehicle cases bounds and measures it in each; a quantity of
        the absorber alone is the same in every case (bounded once)."""
        return False

    # ---------------------------------------------------------------- the NLP
    def grid_hz(self) -> np.ndarray:
        """The NLP's frequencies (Hz) of a gridded quantity's rows."""
        raise NotImplementedError(f"{self.label} is not sampled over frequency")

    @abstractmethod
    def level(self, limit: float) -> float:
        """The NLP's number for ``limit`` (a parameter of the graph, so that
        studies of one structure share it), backed off by ``FEASIBILITY_MARGIN``."""

    @abstractmethod
    def rows(self, fns: StudyFunctions, x: Any, freqs_hz: Any, level: Any) -> Any:
        """Its rows of the NLP, each ≤ ``bound`` where it holds, at tuned values x
        (symbols) and the ``level`` symbol: at frequencies ``freqs_hz`` (a grid,
        or the exchange's slot symbols) for a gridded quantity."""

    def transfers(self, ports: Any, vehicle_response: Any) -> dict[str, list]:
        """Responses its rows need beyond the study's own (the metrics, the
        travel, Z22), by name for ``StudyFunctions.abs2_rows``."""
        return {}

    def dense_edges_hz(self) -> tuple[tuple[float, float], ...]:
        """Bands whose edges verification's dense grid holds exactly (the
        bands it measures over on that grid)."""
        return ()

    def probe_band_hz(self) -> tuple[float, float] | None:
        """A band verification evaluates beyond the grid range (a design's
        responses there must be finite), if any."""
        return None

    # ----------------------------------------------------------- verification
    @abstractmethod
    def measure(self, fns: StudyFunctions, x: np.ndarray, freqs_hz: np.ndarray, modified: Response,
                limit: float | None) -> Measurement:
        """Its value on the design x, from the design's responses ``modified``
        on the dense grid ``freqs_hz`` (each peak near the largest or the
        ``limit`` refined on the continuous frequency)."""

    # ----------------------------------------------------------------- report
    @abstractmethod
    def entries(self, m: Measurement, limit: float | None) -> dict:
        """Its result.json entries."""

    @classmethod
    def absent_entries(cls) -> dict:
        """Its entries for a study it does not apply to (``always_reported``)."""
        return {}

    #: where its entries go in result.json: ``constraints`` or a section of its own
    section: ClassVar[str] = "constraints"
    #: the pydantic model of its entries (``entries`` and ``absent_entries`` write its fields)
    entries_model: ClassVar[type[Entries]]
    #: a trade-off front against it (``campaign.front``): the key of its config section whose number
    #: sets the limit (None: no front), the limit minus that number, and the baseline's value, if any
    front_key: ClassVar[str | None] = None
    front_offset: ClassVar[float] = 0.0
    baseline_level: ClassVar[float | None] = None

    @classmethod
    def reported(cls, doc: dict) -> float | None:
        """Its measured value in a result.json document (None where the study does not report it)."""
        return None

    def front_axis(self) -> tuple[str, str]:
        """(what it is, its unit): a front's axis against it."""
        return self.label, "-"

    def of_damper(self, damper_at: Callable[[np.ndarray], Response], values: dict[str, float]) -> float | None:
        """Its value for a plain damper (a front's conventional-damper curve,
        b12 varied) whose responses on a grid (Hz) ``damper_at`` gives, on a
        vehicle of ``values`` (SI); None where it means nothing for a damper."""
        return None

    @classmethod
    def reported_baseline(cls, doc: dict) -> float | None:
        """The baseline's value in a result.json document (``baseline_level`` where it is one number)."""
        return cls.baseline_level

    @classmethod
    def summary(cls, doc: dict) -> list[str]:
        """Its lines of the printed summary, from a result.json document."""
        return []

    def plot(self, modified: Response, limit: float | None) -> Plot | None:
        """Its plot over the verification grid, if it has one."""
        return None


def limit_note(limit: float | None) -> str:
    """`` (limit L)`` after a summary line's value, or nothing for a quantity not bounded."""
    return f" (limit {limit:g})" if limit is not None else ""


@dataclass(frozen=True)
class Constraint:
    """A limit on a quantity: holds when the measured value plus its margin ≤ limit·(1 + FEASIBILITY_RTOL)."""

    quantity: Quantity
    limit: float

    @property
    def label(self) -> str:
        return self.quantity.label

    def excess(self, m: Measurement) -> float:
        """(measured + margin − limit)/limit: ≤ 0 where it holds."""
        return (m.value + m.margin) / self.limit - 1

    def holds(self, m: Measurement) -> bool:
        return m.value + m.margin <= self.limit * (1 + FEASIBILITY_RTOL)
