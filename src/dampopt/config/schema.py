"""The one schema of every input: study configs, model files, sweep files and
``--params`` files.

Validation, defaults, the caps on sizes, ``docs/config.md`` and the published
JSON Schema (``dampopt schema``) all come from these classes (pydantic v2,
``extra="forbid"``). The checks that need a model (parameter names, physical
validity, bands inside the grid) follow in :mod:`dampopt.config.reader`, on the
validated object. Every optional constraint is switched off by ``off``; an
empty or null section is an error, never a silent default.
"""

from __future__ import annotations

import itertools
import math
from typing import TYPE_CHECKING, Annotated, Any, Literal, TypeVar, Union

import numpy as np
from pydantic import (AfterValidator, BaseModel, BeforeValidator, ConfigDict, Discriminator, Field, RootModel,
                      Strict, StringConstraints, Tag, model_validator)
from pydantic_core import PydanticCustomError

from ..constraints import harshness
from ..constraints.event import NOT_CONSTRAINABLE
from ..optimise.kkt import LINEAR_SOLVERS
from ..physics.events import DEFAULT_EVENTS, METRICS as EVENT_METRICS
from ..physics.orifice import Orifice
from ..physics.quarter_car import METRICS, VEHICLES
from ..physics.road import CLASSES, Road
from ..study import MAX_BAND_POINTS
from .errors import KINDS, short, suggest

# ----------------------------------------------------------------------------- caps
#: caps on sizes, checked before any work (stated in docs/config.md)
MAX_VALUE = 1e15                 # |any parameter value or bound|, SI units
MAX_LOG_DECADES = 12.0           # a log-scaled tuned range: upper/lower <= 1e12
MAX_FREQUENCY_HZ = 1e5           # any frequency
MIN_FREQUENCY_HZ = 1e-6          # any frequency (1e-300 Hz divided by zero in the verifier)
MAX_BAND_DECADES = 8.0           # any band: high/low <= 1e8
MAX_GRID_POINTS = 20_000
MAX_HARSHNESS_POINTS = 2_000
MAX_STARTS = 10_000              # each of starts, unscreened, tunnelling
MAX_SCREEN_FACTOR = 100
MAX_ITERATIONS = 3_000
MAX_INITIAL_POINTS = 1_000
MAX_TUNED = 100
MAX_ENTRIES = 1_000              # parameters, outputs, fixed values
MAX_UNKNOWNS = 100               # unknowns and equations of a model file (reading 200 took 12 s; see docs/models.md)
MAX_TEXT = 10_000                # characters of a description or source
MAX_EXPRESSION = 2_000           # characters of one model-file expression
MAX_CASES = 10_000               # cases of a sweep (the product, computed before expansion)
MAX_AXIS_VALUES = 1_000
MAX_AXES = 10
MAX_SEED = 2**32 - 1

NAME_PATTERN = r"^[A-Za-z_][A-Za-z0-9_]*$"
KEY_PATTERN = r"^[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*$"


# ----------------------------------------------------------------------------- value types
def _fail(message: str, key: str | None = None) -> PydanticCustomError:
    """A schema error with our own message; ``key`` names the sub-key it is
    about (the error is raised by the section holding it)."""
    if key is None:
        return PydanticCustomError("custom", message)
    return PydanticCustomError("keyed", message, {"key": str(key)[:40]})


def _increasing(band: tuple[float, float]) -> tuple[float, float]:
    lo, hi = band
    if not hi > lo:
        raise _fail(f"expected [low, high] with low < high, got {list(band)}")
    if math.log10(hi / lo) > MAX_BAND_DECADES:
        raise _fail(f"{list(band)} Hz spans more than {MAX_BAND_DECADES:g} decades (a cap, see docs/config.md)")
    return band


def _number_text(value: Any) -> Any:
    return repr(value) if isinstance(value, (int, float)) and not isinstance(value, bool) else value


Number = Annotated[float, Strict(), Field(allow_inf_nan=False, ge=-MAX_VALUE, le=MAX_VALUE)]
Positive = Annotated[float, Strict(), Field(allow_inf_nan=False, gt=0, le=MAX_VALUE)]
NonNegative = Annotated[float, Strict(), Field(allow_inf_nan=False, ge=0, le=MAX_VALUE)]
Hz = Annotated[float, Strict(), Field(allow_inf_nan=False, ge=MIN_FREQUENCY_HZ, le=MAX_FREQUENCY_HZ)]
Band = Annotated[tuple[Hz, Hz], AfterValidator(_increasing),
                 Field(description="[low, high] in Hz")]
Text = Annotated[str, Strict(), StringConstraints(max_length=MAX_TEXT)]
Name = Annotated[str, Strict(), StringConstraints(pattern=NAME_PATTERN, max_length=64)]
def _folder_name(name: str) -> str:
    if name in ("", ".", "..") or any(c in name for c in "/\\\x00"):
        raise _fail(f"expected a folder name (not empty, '.' or '..', no '/' or '\\'), got {short(name)}")
    return name


FolderName = Annotated[str, Strict(), StringConstraints(max_length=200), AfterValidator(_folder_name)]
DottedKey = Annotated[str, Strict(), StringConstraints(pattern=KEY_PATTERN, max_length=200)]
Expression = Annotated[str, BeforeValidator(_number_text, json_schema_input_type=Union[str, float]), Strict(), StringConstraints(max_length=MAX_EXPRESSION),
                       Field(description="arithmetic in numbers, names, + - * / and ** or ^")]
Flag = Annotated[bool, Strict()]
#: an integer (YAML's 1e8 is a float and is refused: write 100000000); each use
#: bounds it, ``Annotated[Integer, Field(ge=low, le=high)]``
Integer = Annotated[int, Strict()]
# the choices of a key, as Literals of the one list each is kept in; mypy cannot
# read a Literal built at run time, so to it they are text
if TYPE_CHECKING:
    Metric = str
    Vehicle = str
    RoadClass = str
    LinearSolver = str
    EventName = str
else:
    Metric, Vehicle, RoadClass, LinearSolver, EventName = (
        Literal[tuple(choices)] for choices in (METRICS, VEHICLES, CLASSES, LINEAR_SOLVERS,
                                                [e.name for e in DEFAULT_EVENTS]))


def _tag(kinds: dict[type, str], default: str):
    """A discriminator choosing a union member by the input's Python type."""
    def pick(value: Any) -> str:
        for kind, tag in kinds.items():
            if isinstance(value, kind) and not isinstance(value, bool):
                return tag
        return default
    return Discriminator(pick)


# ----------------------------------------------------------------------------- sections
class Section(BaseModel):
    """A mapping of known keys: an unknown key is named with the nearest known
    one; an empty mapping is an error (it means nothing)."""

    model_config = ConfigDict(extra="forbid", frozen=True, populate_by_name=True)

    @model_validator(mode="before")
    @classmethod
    def _known_keys(cls, data: Any) -> Any:
        if isinstance(data, dict):
            if not data:
                raise _fail("empty: give its entries, or remove the key")
            known = [f.alias or n for n, f in cls.model_fields.items()]
            for key in data:
                if key not in known:
                    other = _other_kind(cls, data)  # a model file given as a study, …
                    if other:
                        raise _fail(other)
                    raise _fail(f"unknown key{suggest(key, known)}; expected one of: {', '.join(known)}", key)
        return data


def _other_kind(cls: type, data: dict) -> str | None:
    """``this is a model file; expected a study config`` when ``cls`` is a
    kind of input file and ``data`` is a valid-looking file of another kind
    (every key known to it, its required keys present)."""
    kinds = {s: k for k, s in SCHEMAS.items() if issubclass(s, Section)}
    if cls not in kinds:
        return None
    for other, kind in kinds.items():
        fields = other.model_fields.items()
        known = {f.alias or n for n, f in fields}
        if other is not cls and {f.alias or n for n, f in fields if f.is_required()} <= set(data) <= known:
            return f"this is {KINDS[kind]}; expected {KINDS[kinds[cls]]}"
    return None


Off = Annotated[Literal["off", False], Field(description="off (the constraint is not imposed)")]


S = TypeVar("S", bound=Section)
#: a constraint's settings ``S``, or ``off`` (YAML reads a bare off as false)
Switchable = Annotated[Union[Annotated[S, Tag("~on")], Annotated[Off, Tag("~off")]],
                       Discriminator(lambda v: "~off" if v is False or v == "off" else "~on")]


class Bounds(Section):
    """A tuned parameter's range."""

    lower: Number
    upper: Number
    scale: Literal["auto", "log", "linear"] = Field(
        "auto", description="auto: log when lower > 0 and upper/lower >= 10")

    @model_validator(mode="after")
    def _ordered(self) -> "Bounds":
        if not self.lower < self.upper:
            raise _fail(f"expected lower < upper, got {self.lower:g} >= {self.upper:g}", "lower")
        if self.scale == "log" and not self.lower > 0:
            raise _fail(f"log scale needs lower > 0, got {self.lower:g}", "scale")
        if self.lower > 0 and math.log10(self.upper / self.lower) > MAX_LOG_DECADES and self.scale != "linear":
            raise _fail(f"spans more than {MAX_LOG_DECADES:g} decades (a cap, see docs/config.md)")
        return self


def _pair(value: Any) -> Any:
    if isinstance(value, (list, tuple)):
        if len(value) != 2:
            raise _fail(f"expected [lower, upper] or a mapping with lower and upper, got {short(value)}")
        return {"lower": value[0], "upper": value[1]}
    return value


TunedBounds = Annotated[Bounds, BeforeValidator(_pair, json_schema_input_type=Union[Bounds, tuple[Number, Number]]),
                        Field(description="[lower, upper], or {lower, upper, scale}")]


class ObjectiveSpec(Section):
    """What is minimised: the metric's peak (max), mean (sum) or road RMS over a band."""

    metric: Metric = Field(description="; ".join(f"{k}: {v}" for k, v in METRICS.items()))
    band_hz: Band
    aggregate: Literal["max", "sum", "road_rms"] = "max"
    power: Positive = Field(1.0, description="the metric is raised to this power")


class TravelRatio(Section):
    """Decoupler travel per unit stroke (or road input) bounded over a range."""

    limit: Positive
    range_hz: Band | None = Field(None, description="default: the grid's range")


class RodArea(Section):
    """The piston rod no larger than a fraction of the piston: Ar <= k·Ap."""

    k: Annotated[float, Strict(), Field(allow_inf_nan=False, gt=0, lt=1)]


class Harshness(Section):
    """Transmitted force above the wheel hop, relative to the baseline: <= 1 + epsilon."""

    # ε < 0 asks for a design quieter than the baseline (a harshness front's tight levels); 1 + ε stays > 0
    epsilon: Annotated[float, Strict(), Field(allow_inf_nan=False, gt=-1, le=MAX_VALUE)] = Field(
        harshness.EPSILON, description="allowed relative increase over the baseline (negative: a decrease required)")
    band_hz: Band = harshness.BAND_HZ
    points: Annotated[Integer, Field(ge=2, le=MAX_HARSHNESS_POINTS)] = Field(
        harshness.POINTS, description="NLP points (verification refines every peak)")


class WorkingSpace(Section):
    """Suspension working space on the free vehicle: max |X2 − X1|/|Xr| over a band <= limit."""

    limit: Positive
    band_hz: Band | None = Field(None, description="default: the grid's range")
    points: Annotated[Integer, Field(ge=2, le=MAX_GRID_POINTS)] = Field(
        100, description="NLP points over the band (verification refines every peak)")


class RoadRMSLimit(Section):
    """An RMS response of the free vehicle on the study's ISO 8608 road (``road:``) <= limit."""

    response: Literal["body_acceleration", "tyre_load", "suspension_travel"] = Field(
        description="body acceleration |s²X1/Xr| (m/s²), dynamic tyre load k2r·|X2/Xr − 1| (N), or suspension "
        "travel |X2 − X1|/|Xr| (m)")
    limit: Positive = Field(description="in the response's unit: m/s², N or m")
    points: Annotated[Integer, Field(ge=17, le=MAX_GRID_POINTS)] = Field(
        401, description="NLP quadrature points, geometric over the road band (verification doubles them until "
        "the RMS converges)")


class EventConstraint(Section):
    """A peak metric of a road event on the free vehicle <= limit (physics.events; verified with its half-step
    margin)."""

    event: EventName = Field(description="one of the default road events: " + ", ".join(
        f"{e.name} ({1000 * e.height_m:g} mm × {e.length_m:g} m at {e.speed_m_s:g} m/s)" for e in DEFAULT_EVENTS))
    metric: Name = Field(
        description="a peak metric of the event with its SI unit in the name: " + ", ".join(
            f"{k} ({v})" for k, v in EVENT_METRICS.items() if k not in NOT_CONSTRAINABLE)
        + ", or {y}_peak_m for a travel output y of the model (XL_peak_m: the decoupler's peak travel)")
    limit: Positive = Field(description="in the metric's unit")


class Constraints(Section):
    """Optional constraints; each is switched off by ``off``."""

    travel_ratio: Switchable[TravelRatio] = "off"
    rod_area: Switchable[RodArea] = "off"
    harshness: Switchable[Harshness] | None = Field(
        None, description="default: on (its defaults) for models whose thesis study bounds it (Model B), "
        "else off")
    working_space: Switchable[WorkingSpace] = "off"
    road_rms: Switchable[RoadRMSLimit] = "off"
    event: Switchable[EventConstraint] = "off"

    @model_validator(mode="before")
    @classmethod
    def _no_null(cls, data: Any) -> Any:
        if isinstance(data, dict):
            for key, value in data.items():
                if value is None:
                    raise _fail("null means nothing here: write off to turn the constraint off, or give "
                                "its settings", key)
        return data


class Fairness(Section):
    """What the comparison with the baseline holds equal."""

    static_stiffness: Literal["hold", "free"] = Field(
        "hold", description="hold: the coil spring is re-specified so that the static wheel rate stays k12; "
        "free: the absorber's static stiffness adds to k12 (the thesis' tables)")


class Grid(Section):
    """The frequency grid the NLP starts from (refined by the exchange)."""

    range_hz: Band = (0.1, 30.0)
    points: Annotated[Integer, Field(ge=10, le=MAX_GRID_POINTS)] = Field(
        100, description="geometric grid over range_hz (plots, travel)")
    band_points: Annotated[Integer, Field(ge=3, le=MAX_BAND_POINTS)] = Field(
        41, description="points in the objective band (refined by the exchange)")


InitialPoint = Annotated[Union[Annotated[Text, Tag("~file")],
                               Annotated[dict[Name, Number], Tag("~values")]],
                         _tag({str: "~file"}, "~values"),
                         Field(description="a result.json file (relative to the config) or {name: value}")]


#: the default budget of unscreened starts (``multistart.unscreened``) and their batch (``multistart.batch``)
UNSCREENED_BUDGET = 16
UNSCREENED_BATCH = 16


class Multistart(Section):
    """Starts of the search and its evidence."""

    starts: Annotated[Integer, Field(ge=1, le=MAX_STARTS)] = Field(
        32, description="screened Latin-hypercube starts solved to the end")
    seed: Annotated[Integer, Field(ge=0, le=MAX_SEED)] = Field(
        0, description="seed of the Latin hypercubes and tunnelling points")
    screen_factor: Annotated[Integer, Field(ge=1, le=MAX_SCREEN_FACTOR)] = Field(
        3, description="candidates screened per start")
    screen_iterations: Annotated[Integer, Field(ge=1, le=MAX_ITERATIONS)] = Field(
        20, description="IPOPT iterations of each screening solve")
    unscreened: Annotated[Integer, Field(ge=0, le=MAX_STARTS)] = Field(UNSCREENED_BUDGET, description=(
        "the budget of unscreened starts, the basin estimate's independent sample: at most this many, run in "
        "batches until the search is conclusive"))
    batch: Annotated[Integer, Field(ge=1, le=MAX_STARTS)] = Field(UNSCREENED_BATCH, description=(
        "unscreened starts per batch: after each, the search stops if it is conclusive"))
    tunnelling: Annotated[Integer, Field(ge=0, le=MAX_STARTS)] = Field(
        64, description="starts per tunnelling round (0: none)")
    initial_points: Annotated[list[InitialPoint], Field(max_length=MAX_INITIAL_POINTS)] = []


class OrificeSpec(Section):
    """The four-zone orifice of the time-domain dynamometer and road (thesis Eq. 2.2)."""

    low_speed_rate: Positive | None = Field(None, description="b1, N·s/m (default: b12)")
    high_speed_rate: Positive | None = Field(None, description="b2, N·s/m (default: b12/2)")
    changeover_velocity: Positive = Field(Orifice.changeover_velocity, description="v', m/s")
    rebound_ratio: Positive = Orifice.rebound_ratio
    smoothing: Positive | None = Field(None, description="ε, m/s (default: 1 % of v')")
    opening_velocity: Positive | None = Field(None, description="v_open, m/s: a semi-active valve when set")
    opening_gain: Positive = Field(Orifice.opening_gain, description="k, 1/(m/s)")


class RoadSpec(Section):
    """The ISO 8608 random road of the road_rms objective and the time-domain road."""

    road_class: RoadClass = Field(Road.road_class, alias="class")
    speed_m_s: Positive = Road.speed_m_s
    band_hz: Band = Road.band_hz


#: the vehicle values a case may override (SI): body and wheel masses, tyre stiffness
CASE_VALUES = ("m1", "m2", "k2r")
MAX_VEHICLE_CASES = 64


#: a vehicle case's name: a name, or one as the grid makes them (``m2+20%_k2r-20%``)
CaseName = Annotated[str, Strict(), StringConstraints(pattern=r"^[A-Za-z_][A-Za-z0-9_+\-%.]*$", max_length=64)]


class NamedCase(Section):
    """One vehicle case: a name and overrides of the vehicle's masses and tyre (SI; absent: nominal)."""

    name: CaseName
    m1: Positive | None = Field(None, description="body (sprung) mass, kg (a free-vehicle study's)")
    m2: Positive | None = Field(None, description="wheel (unsprung) mass, kg")
    k2r: Positive | None = Field(None, description="tyre stiffness, N/m")
    weight: Positive | None = Field(None, description="its weight in aggregate: mean (default 1)")


class CaseRange(Section):
    """A generated axis: the nominal value times 1 + [−span … +span], ``points`` values (2: the ends)."""

    span: Annotated[float, Strict(), Field(allow_inf_nan=False, gt=0, lt=1)]
    points: Annotated[Integer, Field(ge=2, le=9)] = 2


class Cases(Section):
    """Vehicle cases the absorber must serve: one physical part (its parameters, Rh included, are the
    nominal case's), the min–max over frequencies and, by ``aggregate``, the worst case or the weighted
    mean over the cases, every constraint in every case."""

    aggregate: Literal["max", "mean"] = Field(
        "max", description="max: the worst case, max over cases of peak_c/baseline_peak_c; mean: the weighted "
        "mean of those ratios, Σ w_c·peak_c/baseline_peak_c, the weights normalised to sum 1")
    nominal_weight: Positive | None = Field(None, description="the nominal case's weight in aggregate: mean "
                                            "(default 1)")
    named: Annotated[list[NamedCase], Field(min_length=1, max_length=MAX_VEHICLE_CASES)] | None = Field(
        None, description="named cases, beside the nominal one")
    grid: Annotated[dict[Literal["m1", "m2", "k2r"], CaseRange], Field(min_length=1)] | None = Field(
        None, description="generated cases: every combination of the axes' values (relative to nominal)")
    grid_weights: Annotated[dict[CaseName, Positive], Field(min_length=1)] | None = Field(
        None, description="weights in aggregate: mean of generated cases, by their names (m2+20%_k2r-20%; "
        "each > 0, default 1)")

    @model_validator(mode="after")
    def _some(self) -> "Cases":
        if self.named is None and self.grid is None:
            raise _fail("expected `named`, `grid` or both: the cases beside the nominal one")
        names = [c.name for c in self.named or []]
        if "nominal" in names or len(set(names)) != len(names):
            raise _fail("case names must be unique and not 'nominal' (the nominal case is always there)", "named")
        n = len(names) + (math.prod(r.points for r in self.grid.values()) if self.grid else 0)
        if n > MAX_VEHICLE_CASES:
            raise _fail(f"{n} cases; at most {MAX_VEHICLE_CASES} (a cap, see docs/config.md)")
        return self

    @model_validator(mode="after")
    def _weights(self) -> "Cases":
        """Weights only where they count (a weighted mean), and each on a case there is."""
        given = ((["nominal_weight"] if self.nominal_weight is not None else [])
                 + [f"named[{i}].weight" for i, c in enumerate(self.named or []) if c.weight is not None]
                 + (["grid_weights"] if self.grid_weights is not None else []))
        if given and self.aggregate != "mean":
            raise _fail("a weight counts only in a weighted mean over the cases: give aggregate: mean, or "
                        "remove the weights", given[0])
        generated = [name for name, _ in self.grid_cases()]
        for name in self.grid_weights or {}:
            if name not in generated:
                raise _fail(f"no generated case {name!r}{suggest(name, generated)}; expected one of: "
                            f"{', '.join(generated) or 'none (no grid)'}", f"grid_weights.{name}")
        return self

    def grid_cases(self) -> list[tuple[str, dict[str, float]]]:
        """The generated cases, each a name (``m2+20%_k2r-20%``) and its values relative to the nominal's
        (the nominal one times 1 + each): every combination of the axes' values but the all-nominal one."""
        axes: dict[str, list[float]] = {k: [float(v) for v in np.linspace(-r.span, r.span, r.points)]
                                        for k, r in (self.grid or {}).items()}
        out = []
        for combo in itertools.product(*axes.values()):
            if not all(v == 0 for v in combo):
                out.append(("_".join(f"{k}{100 * v:+.0f}%" for k, v in zip(axes, combo)), dict(zip(axes, combo))))
        return out


class Reference(Section):
    """The thesis' reported numbers, compared in the report."""

    source: Text | None = None
    improvement_pct: Annotated[dict[Name, Number], Field(min_length=1)] | None = None
    optimum: Annotated[dict[Name, Number], Field(min_length=1)] | None = None
    travel_ratio_max: Number | None = None


def _model_ref(value: Any) -> Any:
    if isinstance(value, (str, dict)):
        return value
    raise _fail("expected a built-in model name, a model file (*.yaml) or an inline model mapping, "
                f"got {short(value)}")


class ParameterSpec(Section):
    unit: Text
    default: Number
    description: Text | None = None
    sign: Literal["positive", "nonnegative", "any"] = "positive"


class NormalisedSpec(Section):
    name: Name
    unit: Text = ""
    description: Text | None = None


class ModelFile(Section):
    """A model declared by its root equations (see docs/models.md)."""

    name: Name
    title: Text | None = None
    source: Text | None = None
    parameters: Annotated[dict[Name, ParameterSpec], Field(min_length=1, max_length=MAX_ENTRIES)]
    normalised: NormalisedSpec | Literal["none"] = Field(
        description="the resistance the quasi-static damping rule fixes, or none")
    unknowns: Annotated[list[Name], Field(min_length=1, max_length=MAX_UNKNOWNS)]
    equations: Annotated[list[Expression], Field(min_length=1, max_length=MAX_UNKNOWNS)] = Field(
        description="residuals, or 'lhs = rhs'")
    outputs: Annotated[dict[Name, Expression], Field(min_length=1, max_length=MAX_ENTRIES)]
    travel: Annotated[list[Name], Field(max_length=MAX_ENTRIES)] = []
    travel_reference: Literal["stroke", "road"] = "stroke"
    includes_spring: Flag = False
    validity: Annotated[dict[Annotated[str, Strict(), StringConstraints(max_length=200)], Expression],
                        Field(min_length=1, max_length=MAX_ENTRIES)] | None = None
    expect_passive: Flag = True
    decoupler_layout: Text | None = None

    @model_validator(mode="before")
    @classmethod
    def _normalised_required(cls, data: Any) -> Any:
        if isinstance(data, dict) and "normalised" not in data and not _other_kind(cls, data):
            raise _fail("missing (required): name the parameter the quasi-static damping rule fixes, e.g. "
                        "{name: Rh, unit: N·s/m^5}, or write 'normalised: none' (the results are then fair only "
                        "if the model keeps b12 by itself)", "normalised")
        return data


ModelRef = Annotated[Annotated[Union[Annotated[Text, Tag("~name")], Annotated[ModelFile, Tag("~inline")]],
                               _tag({str: "~name"}, "~inline")],
                     BeforeValidator(_model_ref),
                     Field(description="a built-in model (modelA, modelB, …), a model file (*.yaml, relative "
                           "to the config) or an inline model")]


class StudyConfig(Section):
    """A study: a model, fixed and tuned parameters, an objective, constraints,
    a grid, a multistart."""

    study: FolderName | None = Field(None, description="the results folder's name (default: the file's stem)")
    description: Text = Field("", description="free text, shown in the report")
    model: ModelRef
    variant: Name | None = Field(None, description="a named variant of the model's equations (default: its first)")
    vehicle: Vehicle = Field("grounded", description="grounded chassis, or free (with body mass m1)")
    fixed: Annotated[dict[Name, Number], Field(min_length=1, max_length=MAX_ENTRIES)] | None = Field(
        None, description="parameter values replacing the model's defaults (SI units)")
    tuned: Annotated[dict[Name, TunedBounds], Field(min_length=1, max_length=MAX_TUNED)] = Field(
        description="the parameters the optimiser sets, each within [lower, upper] (SI units)")
    objective: ObjectiveSpec
    constraints: Constraints | None = Field(None, description="default: none, except the model's default "
                                            "harshness bound")
    fairness: Fairness = Fairness.model_construct()
    grid: Grid = Grid.model_construct()
    multistart: Multistart = Multistart.model_construct()
    linear_solver: LinearSolver = Field(
        "auto", description="IPOPT's KKT solver: auto (the arrowhead solver where it was built at install "
        "and IPOPT is a version it was verified on, else MUMPS, with a warning saying why), arrow (an error "
        "where auto would not use it) or mumps; the --linear-solver option overrides it")
    orifice: OrificeSpec = OrificeSpec.model_construct()
    road: RoadSpec = RoadSpec.model_construct()
    reference: Reference | None = Field(None, description="the thesis' numbers to compare with")
    cases: Cases | None = Field(None, description="vehicle cases for a robust design (default: the nominal vehicle only)")

    @model_validator(mode="before")
    @classmethod
    def _null_sections(cls, data: Any) -> Any:
        if isinstance(data, dict):
            for key, value in data.items():
                if value is None and key in cls.model_fields:
                    raise _fail("empty (null): give its entries, or remove the key", key)
        return data


# ----------------------------------------------------------------------------- sweeps
class Span(Section):
    """An axis range from ``from`` to ``to``."""

    start: Number = Field(alias="from")
    to: Number
    scale: Literal["linear", "log"] = "linear"

    @model_validator(mode="after")
    def _positive_for_log(self) -> "Span":
        if self.scale == "log" and not (self.start > 0 and self.to > 0):
            raise _fail("log needs from and to > 0", "scale")
        return self


class GridSpan(Span):
    points: Annotated[Integer, Field(ge=2, le=MAX_AXIS_VALUES)] = 5


def _study_key(key: str) -> str:
    """An axis key overrides a field of the study config; never ``study``,
    which every case sets to its own name (NAME_3)."""
    head = key.split(".")[0]
    known = [f.alias or n for n, f in StudyConfig.model_fields.items() if n != "study"]
    if head == "study":
        raise _fail("an axis cannot set study: each case is named by the sweep (NAME_3)")
    if head not in known:
        raise _fail(f"{head!r} is not a key of a study config{suggest(head, known)}; expected one of: "
                    f"{', '.join(known)}")
    return key


class Axis(Section):
    """One axis: a dotted key of the base config and its values (a list, a grid, or a sampled range)."""

    key: Annotated[DottedKey, AfterValidator(_study_key)] = Field(
        description="a dotted key of the study config, e.g. tuned.mL.upper")
    values: Annotated[list[Any], Field(min_length=1, max_length=MAX_AXIS_VALUES)] | None = None
    grid: GridSpan | None = None
    range: Span | None = None

    @model_validator(mode="after")
    def _one_kind(self) -> "Axis":
        if sum(x is not None for x in (self.values, self.grid, self.range)) != 1:
            raise _fail("expected a key and exactly one of values, grid or range")
        return self


class WarmStarts(Section):
    """Warm starts across a sweep's cases (optimise mode): the first
    ``first`` cases by case order search as their study says (the first
    wave), the rest follow in waves of ``wave``; a case of a later wave starts
    from the optima of its ``seeds`` nearest cases of earlier waves (by axis
    values, each axis scaled to its range) with the search ``multistart``
    gives (overrides of its study's ``multistart``)."""

    first: Annotated[Integer, Field(ge=1, le=MAX_CASES)] = Field(
        2, description="cases of the first wave, each a full search (at least the workers, or some wait)")
    wave: Annotated[Integer, Field(ge=1, le=MAX_CASES)] = Field(
        4, description="cases per later wave (raise it to at least the workers of a cluster)")
    seeds: Annotated[Integer, Field(ge=1, le=MAX_INITIAL_POINTS)] = Field(
        2, description="optima of earlier cases a case starts from")
    multistart: Annotated[dict[Name, Any], Field(min_length=1)] = Field(
        default_factory=lambda: {"starts": 4, "screen_factor": 1, "unscreened": 0, "tunnelling": 0},
        description="the search of a seeded case (overrides of its study's multistart)")


class SweepConfig(Section):
    """A sweep: a base study and axes of overrides; the cases are the axes' product."""

    sweep: FolderName | None = Field(None, description="the sweep's name (default: the file's stem)")
    base: Text = Field(description="the base study config, relative to the sweep file")
    mode: Literal["optimise", "evaluate"] = "optimise"
    params: Text = Field("thesis", description="evaluate mode: thesis or a JSON file of tuned values")
    set: Annotated[dict[Name, Any], Field(min_length=1)] | None = Field(
        None, description="overrides applied to every case")
    axes: Annotated[list[Axis], Field(min_length=1, max_length=MAX_AXES)]
    samples: Annotated[Integer, Field(ge=1, le=MAX_CASES)] | None = Field(
        None, description="space-filling samples of the range axes")
    seed: Annotated[Integer, Field(ge=0, le=MAX_SEED)] = 0
    warm: Switchable[WarmStarts] = Field(WarmStarts.model_construct(),
                                          description="warm starts from earlier cases (optimise mode), or off")

    @model_validator(mode="after")
    def _distinct_keys(self) -> "SweepConfig":
        """Two axes on one key (or one inside the other: ``tuned.mL`` and
        ``tuned.mL.upper``) would have the later silently override the earlier."""
        for i, a in enumerate(self.axes):
            for j, b in enumerate(self.axes[:i]):
                if a.key == b.key or a.key.startswith(b.key + ".") or b.key.startswith(a.key + "."):
                    same = "is the key of" if a.key == b.key else f"overlaps {b.key!r} of"
                    raise _fail(f"{a.key!r} {same} axes[{j}]: give each key one axis (list its values there)",
                                f"axes[{i}].key")
        if self.set is not None and "study" in self.set:
            raise _fail("set cannot name the study: each case is named by the sweep (NAME_3)", "set.study")
        return self

    @model_validator(mode="after")
    def _cases_capped(self) -> "SweepConfig":
        n = 1
        if any(a.range is not None for a in self.axes):
            if self.samples is None:
                raise _fail("missing: range axes need a number of space-filling samples", "samples")
            n = self.samples
        for a in self.axes:
            n *= len(a.values) if a.values is not None else a.grid.points if a.grid is not None else 1
        if n > MAX_CASES:
            raise _fail(f"the axes give {n} cases, more than {MAX_CASES} (a cap, see docs/config.md)")
        return self


# ----------------------------------------------------------------------------- --params
class Params(RootModel[Annotated[dict[Name, Number], Field(min_length=1, max_length=MAX_ENTRIES)]]):
    """Tuned values: a flat mapping name → value (a result.json's ``parameters``)."""


# ----------------------------------------------------------------------------- related studies
class Pair(Section):
    """Two studies (config stems under configs/) where ``relaxed`` loosens a bound of ``strict``."""

    strict: Name
    relaxed: Name
    what: Text = Field(description="the bound relaxed, for the report")
    equal: Flag = Field(False, description="the same problem stated two ways: optima equal either way")


class RelatedConfig(Section):
    """configs/related.yaml: the pairs whose optima the thesis campaign checks for monotonicity."""

    pairs: Annotated[list[Pair], Field(min_length=1, max_length=MAX_ENTRIES)]


SCHEMAS: dict[str, type[BaseModel]] = {"study": StudyConfig, "model": ModelFile, "sweep": SweepConfig,
                                       "params": Params, "related": RelatedConfig}
