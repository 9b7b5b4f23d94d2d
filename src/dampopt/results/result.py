"""The result of a study, computed first and presented after: a typed
document (what result.json holds; its JSON Schema is published beside the
config's) that saves itself as a results folder, plots itself onto a given
Axes, gives its starts and basins as tables, and reads itself back.

result.json is a stable contract: keys are added, never renamed; sections
may gain keys (``extra="allow"``), the top level lists every key it has.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar, Iterable, Literal, Mapping

from pydantic import BaseModel, ConfigDict, Field, PrivateAttr, ValidationError, create_model

from . import report
from ..constraints import KINDS
from ..constraints.harshness import HarshnessEntries
from ..optimise.basins import StopReason, meets_rule
from ..optimise.runner import evaluate
from ..config.reader import parse_study
from .. import arguments, executors
from ..config.errors import ConfigError, translate
from ..config.yamlfile import read_json_file
from ..errors import argument_error
from ..executors import Executor
from .output import CsvAppender, api_call, save_folder, write_json
from .events import event_runs
from .plots import draw, draw_event, event_kind, kinds, new_axes, plot_jobs, write_all, write_event_plot, write_plot

Number = float | None


class _Section(BaseModel):
    model_config = ConfigDict(extra="allow", populate_by_name=True)


class _Sparse(_Section):
    """A section whose keys are written only where they apply (no nulls: ``Result.to_dict``)."""


class ObjectiveResult(_Section):
    metric: str
    band_hz: tuple[float, float]
    aggregate: str
    power: float
    value: float = Field(description="the objective at the design (continuous frequency)")
    baseline_value: float


class ViolationSize(_Section):
    """One violated constraint, measured."""

    constraint: str
    value: float
    limit: Number
    at_hz: Number = Field(description="where (Hz), for a quantity over frequency")
    excess_relative: float = Field(description="(value − limit)/limit")


def _kind_fields(section: str) -> dict[str, Any]:
    """The fields of the kinds whose entries go in ``section`` (``Quantity.entries_model``), in ``KINDS`` order."""
    return {name: (f.annotation, f) for kind in KINDS if kind.section == section
            for name, f in kind.entries_model.model_fields.items()}


class _ConstraintsCommon(_Section):
    tolerance: float
    validity_tolerance: float
    satisfied: bool = Field(description="every constraint met to `tolerance` relative")
    violations: list[str]
    violation_sizes: list[ViolationSize]


#: the constraints section's keys written only where they apply: those of a kind result.json does not
#: always state (``Result.to_dict`` leaves them out where null)
_OPTIONAL_ENTRIES = frozenset(name for kind in KINDS if kind.section == "constraints" and not kind.always_reported
                              for name in kind.entries_model.model_fields)


if TYPE_CHECKING:  # mypy sees the common fields; the kinds' are composed at run time
    class ConstraintsResult(_ConstraintsCommon):
        def __getattr__(self, name: str) -> Any: ...
else:
    #: ``constraints``: each kind's entries (its ``entries_model``, in NLP row order), then the verdict
    ConstraintsResult = create_model("ConstraintsResult", __base__=_Section, __doc__=(
        "result.json's constraints: each constraint kind's entries, then the verdict"),
        **_kind_fields("constraints"), **{n: (f.annotation, f) for n, f in _ConstraintsCommon.model_fields.items()})


class PassiveResult(_Section):
    passive: bool
    worst_hz: Number
    band_hz: tuple[float, float] | None = None
    points: int | None = None
    refined: bool | None = None
    worst_eigenvalue_Ns_per_m: Number = None
    worst_relative_eigenvalue: Number = None
    tolerance_relative: Number = None
    min_grounded_damping_Ns_per_m: Number = None
    min_grounded_damping_at_hz: Number = None


class FairnessResult(_Sparse):
    fair: bool
    reasons: list[str]
    static_stiffness_rule: Literal["hold", "free"]
    tolerance_relative: Number = None
    quasi_static_damping_Ns_per_m: Number = None
    baseline_damping_Ns_per_m: Number = None
    absorber_static_stiffness_N_per_m: Number = None
    coil_spring_N_per_m: Number = None
    total_static_stiffness_N_per_m: Number = None
    baseline_static_stiffness_N_per_m: Number = None
    damping_rule: str | None = Field(None, description="where b12 is tuned: the rule the design's quasi-static "
                                     "damping is held to (its own b12), in place of the baseline's")


class RoadResult(_Section):
    road_class: str = Field(alias="class")
    speed_m_s: float
    valid: bool
    modified: dict[str, float]
    baseline: dict[str, float]
    improvement_pct: dict[str, float]
    band_hz: tuple[float, float] | None = None
    vehicle: str | None = None


class EventHalfSteps(_Section):
    modified: dict[str, float]
    baseline: dict[str, float]


class EventResult(_Section):
    """One road event (``physics.events``) at the design and at the baseline."""

    name: str
    shape: str = Field(description="bump: H/2·(1 − cos 2πx/L); step: H/2·(1 − cos πx/L), then H")
    height_m: float = Field(description="H (negative: a dip)")
    length_m: float = Field(description="L")
    speed_m_s: float
    window_s: float = Field(description="the time simulated from rest")
    step_s: float = Field(description="the BDF2 step over the input")
    modified: dict[str, float] = Field(description="the design's metrics, SI units in their names")
    baseline: dict[str, float]
    half_step_difference: EventHalfSteps = Field(description="each metric at step_s minus at step_s/2")


class EventsResult(_Section):
    """The road events of a free-vehicle study (the nominal vehicle of a robust one)."""

    vehicle: str
    valid: bool = Field(description="false (and no events) where the absorber is not passive")
    definition: str
    list: list[EventResult]


class Bound(_Section):
    lower: float
    upper: float
    scale: Literal["log", "linear"]


class DecouplerBand(_Section):
    """A radial decoupler band at one gap (thesis Eqs. 4.18-4.19), m."""

    gap_m: float
    circumference_m: float
    height_m: float


class DecouplerPlate(_Section):
    """A vertical decoupler plate of steel."""

    diameter_m: float
    steel_thickness_m: float
    steel_density_kg_m3: float


class SizingResult(_Sparse):
    """The hardware sizing of a design (``physics.sizing``), m."""

    bore_diameter_m: float
    rod_diameter_m: float
    decoupler_band: list[DecouplerBand] | None = None
    decoupler_band_2: list[DecouplerBand] | None = None
    decoupler_plate: DecouplerPlate | None = None


class ExchangeResult(_Section):
    """The exchange on the continuous frequency (``optimise.exchange``)."""

    converged: bool
    iterations: int
    objective_gap_relative: float
    constraint_excess_relative: dict[str, float] = Field(description="per constraint, (max − limit)/limit")
    tolerance_relative: float
    added_hz: dict[str, list[float]] = Field(description="the frequencies it added to each grid (Hz)")
    grid_points: dict[str, int]
    ipopt_statuses: list[str]


class VerificationResult(_Section):
    grid_points: int
    grid_range_hz: tuple[float, float]
    peaks_refined: str
    optimiser_grid: dict[str, int] = Field(description="the NLP's points per grid")
    exchange: ExchangeResult | None = Field(description="null for an evaluation")
    refinements_hz: list[dict[str, list[float]]] = Field(description="each exchange round's added frequencies")
    validity: dict[str, float] = Field(description="each validity condition's margin (> 0 where it holds)")


class MultistartResult(_Section):
    starts: int
    converged: int
    at_best: int
    wall_s: float
    workers: int
    candidates_screened: int | None = None
    screen_iterations: int | None = None
    unscreened_starts: int | None = None
    initial_points: int | None = None
    tunnelling_starts: int | None = None
    median_start_s: Number = None
    seed: int | None = None


class BasinResult(_Section):
    """One distinct local optimum of the multistart, best first."""

    objective: float = Field(description="its objective on the NLP's grid")
    converged_objective: Number = Field(description="after the exchange on the continuous frequency")
    exchange_converged: bool | None
    starts: int
    screened_starts: int
    unscreened_starts: int
    initial_starts: int
    tunnelling_starts: int
    active: list[str] = Field(description="the constraints and bounds active there")
    representative_start: int
    representative: dict[str, float] = Field(description="its design (tuned values, SI)")


class TunnellingRound(_Section):
    below: float = Field(description="the level its bounded solves searched below")
    starts: int
    found: int


class StopResult(_Section):
    batch: int = Field(description="unscreened starts per batch (multistart.batch)")
    budget: int = Field(description="at most this many unscreened starts (multistart.unscreened)")
    batches: int = Field(description="the batches run")
    reason: StopReason = Field(description="why the sample stopped there")


#: added with the adaptive stop: absent from result.json written before it
_SINCE_STOP = "; absent in result.json written before the adaptive stop"


class SearchResult(_Section):
    estimator: str
    sample: str
    sample_starts: int = Field(description="n: the independent (unscreened) starts that finished feasible")
    sample_basins: int = Field(description="w: the basins they reached")
    unseen_probability: float = Field(description=(
        "Boender-Rinnooy Kan's posterior expected share of the space in basins not yet seen, w(w+1)/(n(n-1)): "
        "a share, not the chance that a better design exists (the name is kept as a contract)"))
    expected_basins: Number = Field(description="posterior expected number of basins, w(n-1)/(n-w-2)")
    limit: float = Field(description="the largest expected unseen share of a conclusive search")
    conclusive: bool = Field(description="the rule (`rule`) holds")
    sample_starts_needed: int = Field(description="the smallest sample at which w basins would be conclusive")
    rule: str | None = Field(None, description="the rule a conclusive search meets, with its numbers" + _SINCE_STOP)
    detect_share: Number = Field(None, description="the share of the space of the basin a conclusive sample "
                                                   "would have seen" + _SINCE_STOP)
    detect_probability: Number = Field(None, description="… with this probability" + _SINCE_STOP)
    seen_probability: Number = Field(None, description="the probability that this sample would have seen a basin "
                                                       "of `detect_share`, 1 - (1 - detect_share)^n" + _SINCE_STOP)
    detectable_share: Number = Field(None, description=(
        "the smallest share of the space a basin must have for this sample to have seen it with "
        "`detect_probability`, 1 - (1 - detect_probability)^(1/n)" + _SINCE_STOP))
    stop: StopResult | None = Field(None, description="where the batched sample stopped" + _SINCE_STOP)
    tunnelling: list[TunnellingRound]


#: added with the weighted mean over cases: absent from result.json written before it
_SINCE_MEAN = "; absent in result.json written before the weighted mean over cases"


class CaseResult(_Section):
    """One vehicle case of a robust study."""

    name: str
    overrides: dict[str, float] = Field(description="the vehicle values it changes (m1, m2 kg; k2r N/m)")
    value: float = Field(description="its peak of the objective metric over the band, refined")
    baseline_value: float = Field(description="its baseline's peak")
    ratio: float = Field(description="value / baseline_value")
    weight: Number = Field(None, description="its weight in the weighted mean (cases.aggregate: mean), normalised "
                           "so that the cases' weights sum to 1 (equal unless the config gives weights)" + _SINCE_MEAN)
    improvement_pct: dict[str, float]
    quantities: dict[str, float] = Field(description="each design quantity measured in this case")
    satisfied: bool = Field(description="every constraint met in this case")
    violations: list[str]


class CasesResult(_Section):
    """The vehicle cases of a robust study (``cases:`` of the config)."""

    aggregate: Literal["max", "mean"] = Field(description="max: the objective is the worst case's ratio; mean: "
                                              "the ratios' weighted mean")
    worst: str = Field(description="the case of the largest ratio (the objective under max)")
    weighted_mean_ratio: Number = Field(None, description="Σ weight·ratio over the cases (the objective under mean)"
                                        + _SINCE_MEAN)
    definition: str
    list: list[CaseResult]


class ReferenceResult(_Sparse):
    """The thesis' figures for the study (``reference`` of the config), where it has them."""

    source: str | None = None
    improvement_pct: dict[str, float] | None = None
    optimum: dict[str, float] | None = None
    travel_ratio_max: Number = None
    ours_minus_thesis_pct_points: dict[str, float] | None = Field(None, description="ours − the thesis', per metric")


class OrificeResult(_Section):
    """The orifice law of a characterisation (``physics.orifice``), SI units."""

    low_speed_rate: float
    high_speed_rate: float
    changeover_velocity: float
    rebound_ratio: float
    smoothing: float
    opening_velocity: Number = None
    opening_gain: Number = None


class DynamometerResult(_Section):
    """How a characterisation's F–v points were simulated (``physics.dynamometer``)."""

    amplitudes_m: list[float]
    frequency_range_hz: tuple[float, float]
    points: int
    method: str
    max_relative_difference_time_vs_frequency: Number
    time_domain_unstable: str | None
    nonlinear_orifice_unstable: str | None


#: what installs pandas for ``to_frame()`` (pyproject.toml's extra of that name)
DATAFRAME_EXTRA = "pip install 'dampopt[dataframe]'"


class Table(list):
    """Rows (dicts) with named columns; ``to_frame()`` gives a pandas DataFrame
    (pandas is optional: ``pip install 'dampopt[dataframe]'``)."""

    def __init__(self, rows: Iterable[dict], columns: list[str]):
        super().__init__(rows)
        self.columns = columns

    def to_frame(self):
        """The rows as a pandas DataFrame; needs pandas (``pip install 'dampopt[dataframe]'``)."""
        try:
            import pandas as pd
        except ImportError:
            raise ImportError(f"to_frame() needs pandas: {DATAFRAME_EXTRA}") from None
        return pd.DataFrame(list(self), columns=self.columns)


def _read_starts(path: Path, header: list[str]) -> list[dict]:
    """starts.csv's rows as ``Result.starts`` gives them (the integer columns as
    integers, the rest as written); none where the folder has no starts.csv."""
    if not path.is_file():
        return []
    with path.open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    return [{k: int(row[k]) if k in _INTEGER_COLUMNS else row[k] for k in header} for row in rows]


#: the columns of starts.csv written as integers (``report.starts_row``)
_INTEGER_COLUMNS = frozenset({"start", "success", "iterations"})


def _non_finite(node: Any, key: str = "") -> str | None:
    """The dotted key of the first NaN or infinity in a JSON document, if any."""
    if isinstance(node, float):
        return None if math.isfinite(node) else key
    items = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else ()
    for k, v in items:
        found = _non_finite(v, f"{key}[{k}]" if isinstance(k, int) else f"{key}.{k}" if key else str(k))
        if found is not None:
            return found
    return None


def _breaches(doc: dict) -> list[tuple[str, str]]:
    """(key, why) for each number of a result.json document that breaks its
    limit by more than the document's own ``constraints.tolerance`` (or, for
    a validity margin, ``validity_tolerance``): what "satisfied" must mean."""
    c = doc["constraints"]
    tol, out = 1 + c["tolerance"], []
    for key, value, limit in (("constraints.travel_ratio_max", c["travel_ratio_max"], c["travel_ratio_limit"]),
                              ("constraints.rod_area_ratio", c["rod_area_ratio"], c["rod_area_limit"]),
                              ("harshness.value", doc["harshness"]["value"], doc["harshness"]["limit"])):
        if value is not None and limit is not None and value > limit * tol:
            out.append((key, f"{value:.7g} is above its limit {limit:.7g}"))
    for name, margin in (doc["verification"].get("validity") or {}).items():
        if margin < -c["validity_tolerance"]:
            out.append((f"verification.validity.{name}", f"{margin:.3g} < 0: the design is not physical"))
    return out


def _exchange_converged(exchange: dict | None) -> bool:
    """The exchange's verdict as its numbers give it (None: no exchange ran)."""
    return exchange is None or bool(exchange["converged"]) and \
        exchange["objective_gap_relative"] <= exchange["tolerance_relative"]


def _inconsistency(doc: dict) -> tuple[str, str] | None:
    """The first verdict of a result.json document that does not follow from its numbers."""
    c, fairness = doc["constraints"], doc["fairness"]
    if c["satisfied"] != (not c["violations"]):
        return "constraints.satisfied", f"{c['satisfied']} does not match its violations ({len(c['violations'])})"
    if c["satisfied"] and _breaches(doc):
        return _breaches(doc)[0][0], _breaches(doc)[0][1] + ", yet constraints.satisfied is true"
    if not (doc["fair"] == fairness["fair"] == (not fairness["reasons"])):
        return "fair", f"{doc['fair']} does not match fairness.fair and its reasons"
    se = doc["search"]
    # results written before the rule have no detect_share, and their own verdict
    if se is not None and se.get("detect_share") is not None and se["conclusive"] != meets_rule(
            se["sample_starts"], se["unseen_probability"], se["detect_share"], se["detect_probability"], se["limit"]):
        return "search.conclusive", (f"{str(se['conclusive']).lower()}, yet its rule gives the opposite for "
                                     f"{se['sample_starts']} starts and an unseen share {se['unseen_probability']:.3g}")
    ex = doc["verification"].get("exchange")
    if ex is not None and ex.get("converged") and not _exchange_converged(ex):
        return ("verification.exchange.converged", f"true, yet its gap {ex['objective_gap_relative']:.3g} is "
                f"above its tolerance {ex['tolerance_relative']:g}")
    return None


def read_result_json(folder: str | Path, call: str = "Result.load") -> dict:
    """The result.json document of the results folder ``folder``, checked:
    one line naming the argument (no such folder, a file, a sweep's folder)
    or the file and key (not JSON, not a result, a NaN or infinity anywhere:
    result.json is written strictly, or a verdict its numbers contradict)."""
    folder = arguments.path(call, "folder", folder)
    if folder.is_file():
        raise argument_error(call, "folder", f"{folder} is a file; expected a results folder holding result.json")
    if not folder.is_dir():
        raise argument_error(call, "folder", f"no such folder {folder}")
    path = folder / "result.json"
    if not path.is_file():
        what = ("is a sweep's folder: read it with Sweep.load" if (folder / "sweep.db").exists()
                else "holds no result.json: not a study's results folder")
        raise argument_error(call, "folder", f"{folder} {what}")
    doc = read_json_file(path, "result")
    try:
        Result.model_validate(doc)
    except ValidationError as err:
        raise translate(err, path) from None
    bad = _non_finite(doc)
    if bad is not None:
        raise ConfigError(path, bad, "not a finite number (result.json is written without NaN or infinity)")
    try:
        wrong = _inconsistency(doc)
    except (KeyError, TypeError, AttributeError) as err:  # a section (extra keys allowed) of the wrong shape
        raise ConfigError(path, "verification", f"cannot check its verdicts ({type(err).__name__} {err})") from None
    if wrong is not None:
        raise ConfigError(path, *wrong)
    return doc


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
    config: str = Field(description="the config file the study was read from, as given")
    study_config: dict[str, Any] | None = Field(None, description=(
        "the study's config in canonical form (defaults filled, files inlined): it parses anywhere into the "
        "study, which Result.load re-evaluates to plot; absent in result.json written before 2026-12-24"))
    description: str
    vehicle: Literal["grounded", "free"]
    parameters: dict[str, float] = Field(description="every parameter of the design, SI units")
    units: dict[str, str]
    tuned: list[str]
    bounds: dict[str, Bound]
    params_outside_bounds: list[str]
    objective: ObjectiveResult
    improvement_pct: dict[str, float] = Field(description="100·(1 − modified/baseline) per metric")
    constraints: ConstraintsResult
    harshness: HarshnessEntries
    passive: PassiveResult
    quasi_static_damping_Ns_per_m: float
    fairness: FairnessResult
    fair: bool
    sizing: SizingResult | None = Field(description="the hardware sizing, where the model has a layout")
    road: RoadResult
    events: EventsResult | None = Field(None, description=(
        "the road events of a free-vehicle study (absent: a grounded one, or result.json written before them)"))
    verification: VerificationResult
    cases: CasesResult | None = Field(None, description="a robust study's vehicle cases (absent: the nominal only)")
    multistart: MultistartResult
    basins: list[BasinResult]
    search: SearchResult | None
    reference: ReferenceResult
    versions: dict[str, str]
    plots: list[str] = []
    #: added by characterise
    orifice: OrificeResult | None = None
    dynamometer: DynamometerResult | None = None

    #: the outcome computed in this process (curves, start records), if it was
    _outcome: Any = PrivateAttr(default=None)
    #: the study re-evaluated at the design, for a loaded result's plots
    _evaluated: Any = PrivateAttr(default=None)
    #: the folder a loaded result was read from (its starts.csv)
    _folder: Path | None = PrivateAttr(default=None)
    #: the road events simulated at the design (``results.events``), for their plots
    _events: Any = PrivateAttr(default=None)

    @classmethod
    def of(cls, document: Mapping[str, Any], outcome: Any = None) -> "Result":
        """A result from its result.json document (and the outcome it came from)."""
        if not isinstance(document, Mapping):
            raise argument_error("Result.of", "document", f"expected a result.json mapping, got "
                                 f"{type(document).__name__}", wrong_type=True)
        try:
            r = cls.model_validate(dict(document))
        except ValidationError as err:
            raise translate(err, "Result.of", "document") from None
        r._outcome = outcome
        return r

    @classmethod
    def load(cls, folder: str | Path) -> "Result":
        """Read a results folder's result.json, refused in one line if it is
        not one, holds a NaN or infinity, or states a verdict its numbers
        contradict. It plots: the curves are not stored but re-evaluated from
        the study recorded in it (``study_config``) at its design, the same
        evaluation that verified it; :attr:`starts` reads its starts.csv.

        Raises
        ------
        dampopt.InputError
            Naming the argument ``folder``, or the file and key at fault.
        """
        r = cls.of(read_result_json(folder))
        r._folder = Path(folder)
        return r

    # ------------------------------------------------------------------ presenting
    def to_dict(self) -> dict[str, Any]:
        """The result.json document (keys in their contract order)."""
        doc = self.model_dump(mode="json", by_alias=True)
        # keys written only where they apply (the schema keeps every field; the dump leaves these out)
        for key, section in self:
            if isinstance(section, _Sparse):
                doc[key] = {k: v for k, v in doc[key].items() if v is not None}
        doc["constraints"] = {k: v for k, v in doc["constraints"].items() if v is not None or k not in _OPTIONAL_ENTRIES}
        if doc["cases"] is not None:  # the weighted mean's keys, left out where null (``_SINCE_MEAN``)
            cases = doc["cases"]
            if cases["weighted_mean_ratio"] is None:
                del cases["weighted_mean_ratio"]
            cases["list"] = [{k: v for k, v in c.items() if k != "weight" or v is not None} for c in cases["list"]]
        for key in ("study_config", "events", "cases", "orifice", "dynamometer"):  # absent where they do not apply
            if doc[key] is None:
                del doc[key]
        return doc

    @property
    def verified(self) -> bool:
        """Every constraint met and, for an optimum, the exchange converged,
        as the numbers give it (travel ratio, Ar/Ap and harshness within their
        limits to ``constraints.tolerance``, the exchange's gap within its
        tolerance), not only as the verdicts state it."""
        doc = self.to_dict()
        return (self.constraints.satisfied and not _breaches(doc)
                and _exchange_converged(doc["verification"]["exchange"]))

    def _computed(self, what: str):
        if self._outcome is None:
            raise ValueError(f"{what} needs the computed result (this one was read from result.json): "
                             f"evaluate its study at result.parameters")
        return self._outcome

    def _curves(self, what: str):
        """What the plots draw: the computed outcome, or for a loaded result
        its study (``study_config``) evaluated at its design (the curves are
        not stored: the study and the design define them, and an evaluation
        takes a fraction of a second where the curves would take megabytes
        per folder)."""
        if self._outcome is not None:
            return self._outcome
        if self._evaluated is None:
            if self.study_config is None:
                raise ValueError(f"{what}: this result.json was written before results recorded their study "
                                 f"(study_config): evaluate its study at result.parameters, "
                                 f"Study.from_yaml(...).evaluate({{name: result.parameters[name] for name in "
                                 f"result.tuned}})")
            study = parse_study(self.study_config, self.config)
            self._evaluated = evaluate(study, {name: self.parameters[name] for name in self.tuned})
        return self._evaluated

    def _event_runs(self) -> dict:
        """The road events at the design by name (``results.events``): the
        computed ones, or for a loaded result simulated again at its design."""
        if self._events is None and self.events is not None and self.events.valid:
            self._events = event_runs(self._curves("the event plots").study, self.parameters)
        return self._events or {}

    @property
    def plot_kinds(self) -> list[str]:
        o = self._curves("the plot kinds")
        events = [event_kind(e.name) for e in self.events.list] if self.events is not None else []
        return list(kinds(o.verification, o.study)) + events

    def plot(self, kind: str = "relative_position", ax=None):
        """Draw one response plot (a metric, ``dynamic_stiffness``,
        ``dynamic_damping`` or a quantity's, such as ``travel``) onto ``ax`` (a new Figure's Axes when
        None); returns the Axes. A road event's (``event_bump``, …) time histories take
        three Axes stacked in the place of ``ax``: it returns them, top first."""
        kind, ax = arguments.text("Result.plot", "kind", kind), arguments.axes("Result.plot", "ax", ax)
        o = self._curves("plot()")
        if kind not in self.plot_kinds:
            raise argument_error("Result.plot", "kind", f"no plot {kind!r}; this result has: "
                                 f"{', '.join(self.plot_kinds)}")
        s = o.study
        events = {event_kind(name): pair for name, pair in self._event_runs().items()} if kind.startswith(
            event_kind("")) else {}
        if ax is None:
            ax = new_axes((6.4, 6.0) if events else (6.4, 4.0))
        if kind in events:
            return draw_event(ax, s.name, events[kind])
        return draw(ax, o.verification, kind, s.name, s.objective.band_hz, kinds(o.verification, s)[kind])

    @property
    def starts(self) -> Table:
        """One row per start of the multistart (as starts.csv; a loaded result's read from it)."""
        header = report.starts_header(self.tuned)
        if self._outcome is None and self._folder is not None:
            return Table(_read_starts(self._folder / "starts.csv", header), header)
        o = self._computed("the start table")
        return Table((dict(zip(header, report.starts_row(r))) for r in o.records), header)

    @property
    def basins_table(self) -> Table:
        """One row per distinct local optimum, best first."""
        columns = ["objective", "converged_objective", "exchange_converged", "starts", "active"] + self.tuned
        return Table(({**{k: getattr(b, k) for k in columns[:5]}, **b.representative} for b in self.basins), columns)

    def save(self, folder: str | Path, command: str | None = None) -> Path:
        """Write a results folder (result.json, starts.csv, the plots, the
        manifest) atomically; refused (``TargetError``) if ``folder`` holds
        anything dampopt did not write. ``command``: what the manifest records
        as the writer (default: this call, ``Result.save('FOLDER')``)."""
        folder = arguments.path("Result.save", "folder", folder)
        command = arguments.command("Result.save", command) or api_call("Result.save", folder)
        self._computed("save()")
        return save_folder(folder, lambda stage: write_folder(self, stage), command)

    def summary(self, folder: str | Path = "") -> str:
        """The lines the command line prints (``folder``: where they say the results are)."""
        return report.summary(self.to_dict(), arguments.label("Result.summary", "folder", folder))



#: a constraint kind writes its entries in ``constraints`` or in a section of its own, which Result names
_UNSECTIONED = {k.section for k in KINDS} - {"constraints"} - set(Result.model_fields)
if _UNSECTIONED:
    raise TypeError(f"constraint kinds write result.json sections Result has no field for: {sorted(_UNSECTIONED)}")

def write_folder(result: Result, folder: Path, document: bool = True, painter: Executor | None = None) -> None:
    """Write a computed result's files into ``folder``, a folder being staged
    (no safety check of its own: :meth:`Result.save` and the runs that stage
    a folder call it), starts.csv in start order; ``document=False`` leaves
    result.json to a caller that extends it. The plots are drawn by ``painter``
    (an executor whose process imported matplotlib while the search ran,
    ``results.jobs.run_to_folder``; ``plots.write_all``) while the rest is
    written, or here."""
    o = result._computed("writing a results folder")
    jobs: list[tuple[Any, Any]] = [(write_plot, job) for job in plot_jobs(folder, o.verification, o.study)]
    jobs += [(write_event_plot, (folder, o.study.name, pair)) for pair in (result._events or {}).values()]
    drawn = executors.run_all([(write_all, jobs)], painter)
    if o.records:
        csv = CsvAppender(folder / "starts.csv", report.starts_header(result.tuned))
        for r in o.records:
            csv.append(report.starts_row(r))
        csv.close()
    result.plots = drawn()[0]
    if document:
        write_json(folder / "result.json", result.to_dict())
