"""The result of a study, computed first and presented after: a typed
document (what result.json holds; its JSON Schema is published beside the
config's) that saves itself as a results folder, plots itself onto a given
Axes, gives its starts and basins as tables, and reads itself back.

result.json is a stable contract: keys are added, never renamed; sections
may gain keys (``extra="allow"``), the top level lists every key it has.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Iterable, Literal

from pydantic import BaseModel, ConfigDict, Field, PrivateAttr

from . import report
from .output import CsvAppender, save_folder, write_json
from .plots import draw, kinds, new_axes, write_plots

Number = float | None


class _Section(BaseModel):
    model_config = ConfigDict(extra="allow", populate_by_name=True)


class ObjectiveResult(_Section):
    metric: str
    band_hz: tuple[float, float]
    aggregate: str
    power: float
    value: float = Field(description="the objective at the design (continuous frequency)")
    baseline_value: float


class ConstraintsResult(_Section):
    travel_ratio_max: Number
    travel_ratio_definition: str | None
    travel_ratio_at_hz: Number
    travel_ratio_limit: Number
    travel_range_hz: tuple[float, float] | None
    rod_area_ratio: Number
    rod_area_limit: Number
    tolerance: float
    validity_tolerance: float
    satisfied: bool = Field(description="every constraint met to `tolerance` relative")
    violations: list[str]
    violation_sizes: list[dict[str, Any]]


class HarshnessResult(_Section):
    value: float
    at_hz: Number
    band_hz: tuple[float, float]
    limit: Number


class PassiveResult(_Section):
    passive: bool
    worst_hz: Number


class FairnessResult(_Section):
    fair: bool
    reasons: list[str]
    static_stiffness_rule: Literal["hold", "free"]


class RoadResult(_Section):
    road_class: str = Field(alias="class")
    speed_m_s: float
    valid: bool
    modified: dict[str, float]
    baseline: dict[str, float]
    improvement_pct: dict[str, float]


class MultistartResult(_Section):
    starts: int
    converged: int
    at_best: int
    wall_s: float
    workers: int


class Table(list):
    """Rows (dicts) with named columns; ``to_frame()`` gives a pandas DataFrame
    (pandas is optional: ``pip install dampopt[frames]``)."""

    def __init__(self, rows: Iterable[dict], columns: list[str]):
        super().__init__(rows)
        self.columns = columns

    def to_frame(self):
        import pandas as pd

        return pd.DataFrame(list(self), columns=self.columns)


class Result(BaseModel):
    """One study's result: every result.json section as a typed field.

    Built by :func:`dampopt.results.postprocess.summarise` (or ``Study.optimise`` /
    ``Study.evaluate``), or read back by :meth:`load`. A result computed in
    this process also holds the response curves and the start records, for
    :meth:`plot` and :attr:`starts`.
    """

    model_config = ConfigDict(extra="forbid", populate_by_name=True)

    schema_version: int = report.RESULT_SCHEMA_VERSION
    study: str
    model: str
    variant: str | None
    model_title: str
    model_source: str
    mode: Literal["optimise", "evaluate"]
    config: str
    description: str
    vehicle: Literal["grounded", "free"]
    parameters: dict[str, float] = Field(description="every parameter of the design, SI units")
    units: dict[str, str]
    tuned: list[str]
    bounds: dict[str, dict[str, Any]]
    params_outside_bounds: list[str]
    objective: ObjectiveResult
    improvement_pct: dict[str, float] = Field(description="100·(1 − modified/baseline) per metric")
    constraints: ConstraintsResult
    harshness: HarshnessResult
    passive: PassiveResult
    quasi_static_damping_Ns_per_m: float
    fairness: FairnessResult
    fair: bool
    sizing: dict[str, Any] | None = Field(description="the hardware sizing, where the model has a layout")
    road: RoadResult
    verification: dict[str, Any]
    multistart: MultistartResult
    basins: list[dict[str, Any]]
    search: dict[str, Any] | None
    reference: dict[str, Any]
    versions: dict[str, str]
    plots: list[str] = []
    #: added by characterise
    orifice: dict[str, Any] | None = None
    dynamometer: dict[str, Any] | None = None

    _outcome: Any = PrivateAttr(default=None)

    @classmethod
    def of(cls, document: dict, outcome: Any = None) -> "Result":
        """A result from its result.json document (and the outcome it came from)."""
        r = cls.model_validate(document)
        r._outcome = outcome
        return r

    @classmethod
    def load(cls, folder: str | Path) -> "Result":
        """Read a results folder's result.json (curves are not stored: to plot a
        loaded result, evaluate its study at ``result.parameters``)."""
        return cls.of(json.loads((Path(folder) / "result.json").read_text()))

    # ------------------------------------------------------------------ presenting
    def to_dict(self) -> dict[str, Any]:
        """The result.json document (keys in their contract order)."""
        doc = self.model_dump(mode="json", by_alias=True)
        for key in ("orifice", "dynamometer"):
            if doc[key] is None:
                del doc[key]
        return doc

    @property
    def verified(self) -> bool:
        """Every constraint met, and for an optimum the exchange converged."""
        ex = self.verification.get("exchange")
        return self.constraints.satisfied and (ex is None or bool(ex["converged"]))

    def _computed(self, what: str):
        if self._outcome is None:
            raise ValueError(f"{what} needs the computed result (this one was read from result.json): "
                             f"evaluate its study at result.parameters")
        return self._outcome

    @property
    def plot_kinds(self) -> list[str]:
        o = self._computed("the plot kinds")
        return kinds(o.verification, o.study.metrics())

    def plot(self, kind: str = "relative_position", ax=None):
        """Draw one response plot (a metric, ``dynamic_stiffness``,
        ``dynamic_damping`` or ``travel``) onto ``ax`` (a new Figure's Axes when
        None); returns the Axes."""
        o = self._computed("plot()")
        if kind not in self.plot_kinds:
            raise ValueError(f"no plot {kind!r}; this result has: {', '.join(self.plot_kinds)}")
        if ax is None:
            ax = new_axes()
        s = o.study
        return draw(ax, o.verification, kind, s.name, s.objective.band_hz, s.travel_limit)

    @property
    def starts(self) -> Table:
        """One row per start of the multistart (as starts.csv)."""
        o = self._computed("the start table")
        header = report.starts_header(self.tuned)
        return Table((dict(zip(header, report.starts_row(r))) for r in o.records), header)

    @property
    def basins_table(self) -> Table:
        """One row per distinct local optimum, best first."""
        columns = ["objective", "converged_objective", "exchange_converged", "starts", "active"] + self.tuned
        return Table(({**{k: b[k] for k in columns[:5]}, **b["representative"]} for b in self.basins), columns)

    def write(self, folder: Path, document: bool = True) -> None:
        """Write the folder's files into ``folder`` (no staging: see :meth:`save`),
        starts.csv in start order; ``document=False`` leaves result.json to a
        caller that extends it."""
        o = self._computed("write()")
        if o.records:
            csv = CsvAppender(folder / "starts.csv", report.starts_header(self.tuned))
            for r in o.records:
                csv.append(report.starts_row(r))
            csv.close()
        self.plots = write_plots(folder, o.study.name, o.verification, o.study.objective.band_hz,
                                 o.study.travel_limit, o.study.metrics())
        if document:
            write_json(folder / "result.json", self.to_dict())

    def save(self, folder: str | Path) -> Path:
        """Write a results folder (result.json, starts.csv, the plots, the
        manifest) atomically; refused (``TargetError``) if ``folder`` holds
        anything dampopt did not write."""
        return save_folder(folder, self.write)

    def summary(self, folder: str = "") -> str:
        """The lines the command line prints."""
        return report.summary(self.to_dict(), folder)
