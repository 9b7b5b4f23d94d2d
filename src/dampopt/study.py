"""Study definition: the YAML config, validated before anything runs.

A study names a model, fixes parameters, tunes others within bounds, and
states an objective, constraints, a frequency grid, a multistart and the
thesis reference. Every problem is reported as one ``ConfigError`` naming the
file and the key (``tuned.AL.lower``) and what was expected.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Mapping

from .config.errors import ConfigError, suggest, validate
from .config.schema import Constraints, Harshness, ModelFile, Params, StudyConfig
from .config.yamlfile import read_json_file, read_yaml_file
from .models import MODELS, Model
from .models.declared import ModelFileError, declared_model
from .orifice import Orifice
from .parameters import VEHICLE, Parameter
from .quarter_car import METRICS, metrics_available
from .road import Road

__all__ = ["ConfigError", "Study", "Tuned", "Objective", "load_study", "parse_study", "canonical_study",
           "load_model_file", "read_yaml_file"]


@dataclass(frozen=True)
class Tuned:
    """A tuned parameter with bounds; ``log`` scales it by decades."""

    name: str
    lower: float
    upper: float
    log: bool

    def to_unit(self, value: float) -> float:
        if self.log:
            return (math.log10(value) - math.log10(self.lower)) / (math.log10(self.upper) - math.log10(self.lower))
        return (value - self.lower) / (self.upper - self.lower)


@dataclass(frozen=True)
class Objective:
    metric: str
    band_hz: tuple[float, float]
    aggregate: str = "max"
    power: float = 1.0


@dataclass(frozen=True)
class Study:
    """A validated study. ``values`` holds every parameter's value (defaults,
    then ``fixed`` overrides); tuned ones there are only defaults. Its
    defaults live in the schema (:mod:`dampopt.config.schema`), not here."""

    name: str
    path: str
    model: Model
    vehicle: str
    values: dict[str, float]
    tuned: tuple[Tuned, ...]
    objective: Objective
    travel_limit: float | None
    travel_range_hz: tuple[float, float] | None
    rod_area_k: float | None
    grid_range_hz: tuple[float, float]
    grid_points: int
    band_points: int
    starts: int
    seed: int
    screen_factor: int
    screen_iterations: int
    harshness_band_hz: tuple[float, float]
    harshness_epsilon: float | None  # harshness <= 1 + ε when set, None when off
    harshness_points: int
    orifice: Orifice
    road: Road
    reference: dict[str, Any]
    description: str
    #: the static-stiffness rule: "hold" (the coil spring is re-specified so that
    #: the static wheel rate stays k12) or "free" (the absorber's static
    #: stiffness adds to k12, as the thesis' tables assume)
    static_stiffness: str
    #: extra starting points (tuned name → value), solved to the end unscreened
    initial_points: tuple[dict[str, float], ...]
    #: unscreened Latin-hypercube starts run beside the screened ones: the
    #: independent sample the estimate of unseen basins needs
    unscreened_starts: int
    #: starts of each tunnelling round below the best found (0: none)
    tunnel_starts: int
    #: IPOPT's KKT solver as asked for (``kkt.LINEAR_SOLVERS``: auto, arrow, mumps); ``kkt.resolve`` says which runs
    linear_solver: str

    @property
    def parameters(self) -> dict[str, Parameter]:
        return {q.name: q for q in VEHICLE + self.model.parameters}

    def metrics(self) -> tuple[str, ...]:
        return metrics_available(self.vehicle)

    def seeded(self, points: list[Mapping[str, float]]) -> "Study":
        """The study with ``points`` added to its initial points: each one's
        tuned values (the study's own value where a point lacks one) clipped
        into the tuned bounds."""
        extra = tuple({t.name: min(max(float(pt.get(t.name, self.values[t.name])), t.lower), t.upper)
                       for t in self.tuned} for pt in points)
        return replace(self, initial_points=self.initial_points + extra)

    def resolved(self, p: Mapping[str, Any]) -> dict[str, Any]:
        """Every parameter of a design (numeric or symbolic): ``p`` with the
        fairness rules applied. First the static stiffness (under "hold" the
        coil spring k12 becomes k12 − Z22(0) for an absorber beside it, or is
        solved inside an assembly that includes it so that Z22(0) = k12; a
        resistance does not enter Z22(0)), then the quasi-static damping rule
        (``Model.normalise``, which may depend on that spring)."""
        p = dict(p)
        if self.static_stiffness == "hold":
            k12 = self.values["k12"]
            if self.model.includes_spring:
                p["k12"] = self.model.spring_for_static_stiffness(p, k12)
            else:
                p["k12"] = k12 - self.model.static_stiffness(p)
        return self.model.normalise(p)


# ----------------------------------------------------------------------------- reading
def load_study(path: str | Path) -> Study:
    """Read and validate a study config; raise ConfigError on the first problem."""
    return parse_study(read_yaml_file(path), path)


def read_model_file(path: str | Path) -> ModelFile:
    """A model file, read and validated by the schema (not yet built)."""
    if not Path(path).exists():
        raise ConfigError(path, "", "no such model file")
    return validate(ModelFile, read_yaml_file(path), path)


def load_model_file(path: str | Path) -> type[Model]:
    """The Model class a model file declares; ConfigError naming the file and key."""
    try:
        return declared_model(read_model_file(path), path)
    except ModelFileError as err:
        raise ConfigError(path, err.key, str(err)) from None


def _model_class(ref: str | ModelFile, path: str | Path) -> type[Model]:
    """The model a config names: built-in, a model file relative to it, or inline."""
    if isinstance(ref, ModelFile):
        try:
            return declared_model(ref, f"{path} (inline)")
        except ModelFileError as err:
            raise ConfigError(path, f"model.{err.key}" if err.key else "model", str(err)) from None
    if ref.endswith((".yaml", ".yml")):
        return load_model_file(Path(path).parent / ref)
    if ref in MODELS:
        return MODELS[ref]
    raise ConfigError(path, "model", f"unknown model {ref!r}{suggest(ref, list(MODELS))}; expected one of: "
                      f"{', '.join(MODELS)}, or a model file (*.yaml)")


def parse_study(raw: Any, path: str | Path = "<config>") -> Study:
    """Validate a parsed config (schema first, then the checks that need the
    model) and build the Study; raise ConfigError on the first problem."""
    if raw is None:
        raise ConfigError(path, "", "empty config; expected a mapping with keys " + ", ".join(StudyConfig.model_fields))
    cfg = validate(StudyConfig, raw, path)

    def fail(key: str, message: str) -> ConfigError:
        return ConfigError(path, key, message)

    cls = _model_class(cfg.model, path)
    if cfg.variant is not None and not cls.variants:
        raise fail("variant", f"{cls.name} has no variants")
    if cfg.variant is not None and cfg.variant not in cls.variants:
        raise fail("variant", f"expected one of {', '.join(cls.variants)}, got {cfg.variant!r}"
                   + suggest(cfg.variant, cls.variants))
    model = cls(cfg.variant)
    params = {q.name: q for q in VEHICLE + model.parameters}
    derived = model.normalised.name if model.normalised else None

    def param(name: str, key: str) -> Parameter:
        if name == derived:
            raise fail(key, f"{name} is not set by a study: it is fixed by the quasi-static "
                       f"damping rule (damping at low frequency = b12)")
        if name not in params:
            raise fail(key, f"unknown parameter {name!r} of {model.name}{suggest(name, list(params))}")
        return params[name]

    def valid(q: Parameter, value: float, key: str) -> float:
        why = q.check(value)
        if why:
            raise fail(key, f"{q.description}: {why}")
        return value

    values = {q.name: q.default for q in params.values()}
    for name, value in (cfg.fixed or {}).items():
        values[name] = valid(param(name, f"fixed.{name}"), value, f"fixed.{name}")

    tuned = []
    for name, b in cfg.tuned.items():
        key = f"tuned.{name}"
        q = param(name, key)
        if name in (cfg.fixed or {}):
            raise fail(key, f"{name} is both fixed and tuned")
        if name == "rho":
            raise fail(key, "rho is a fixed property of the fluid, not a tuned parameter")
        valid(q, b.lower, f"{key}.lower")
        spans = b.lower > 0 and b.upper / b.lower >= 10.0
        tuned.append(Tuned(name, b.lower, b.upper, log=b.scale == "log" or (b.scale == "auto" and spans)))

    grid = cfg.grid

    def within(band: tuple[float, float], key: str) -> tuple[float, float]:
        if band[0] < grid.range_hz[0] or band[1] > grid.range_hz[1]:
            raise fail(key, f"{list(band)} Hz lies outside the frequency grid grid.range_hz {list(grid.range_hz)} Hz")
        return band

    obj = cfg.objective
    if obj.metric not in metrics_available(cfg.vehicle):
        raise fail("objective.metric", f"{obj.metric} needs vehicle: free (the grounded quarter car has no body motion)")
    objective = Objective(obj.metric, within(obj.band_hz, "objective.band_hz"), obj.aggregate, obj.power)

    cons = cfg.constraints or Constraints.model_construct()
    travel_limit = travel_range = rod_k = None
    if cons.travel_ratio != "off" and cons.travel_ratio is not False:
        if not model.travel_outputs:
            raise fail("constraints.travel_ratio", f"{model.name} has no decoupler travel output")
        travel_limit = cons.travel_ratio.limit
        travel_range = within(cons.travel_ratio.range_hz or grid.range_hz, "constraints.travel_ratio.range_hz")
    if cons.rod_area != "off" and cons.rod_area is not False:
        if not {"Ar", "Ap"} <= set(params):
            raise fail("constraints.rod_area", f"{model.name} has no piston rod (Ar, Ap)")
        rod_k = cons.rod_area.k
        if not {"Ar", "Ap"} & {t.name for t in tuned} and values["Ar"] > rod_k * values["Ap"]:
            raise fail("constraints.rod_area.k", f"the fixed Ar = {values['Ar']:g} m^2 exceeds "
                       f"{rod_k:g}·Ap = {rod_k * values['Ap']:g} m^2")
    harsh = cons.harshness
    if harsh is None:  # the model's default
        harsh = Harshness.model_construct() if model.harshness_by_default else "off"
    on = harsh != "off" and harsh is not False
    harshness = harsh if on else Harshness.model_construct()

    ms = cfg.multistart
    initial_points = tuple(_initial_point(p, f"multistart.initial_points[{i}]", tuned, path)
                           for i, p in enumerate(ms.initial_points))
    orf = cfg.orifice
    orifice = Orifice(**{k: v for k, v in orf.model_dump().items() if v is not None}
                      | {"low_speed_rate": orf.low_speed_rate or values["b12"],
                         "high_speed_rate": orf.high_speed_rate or values["b12"] / 2})
    road = Road(cfg.road.road_class, cfg.road.speed_m_s, cfg.road.band_hz)
    reference: dict[str, Any] = {}
    if cfg.reference is not None:
        ref = cfg.reference
        if ref.source is not None:
            reference["source"] = ref.source
        if ref.improvement_pct is not None:
            for k in ref.improvement_pct:
                if k not in metrics_available(cfg.vehicle):
                    raise fail(f"reference.improvement_pct.{k}", "unknown metric" + suggest(k, METRICS)
                               + f"; expected one of: {', '.join(metrics_available(cfg.vehicle))}")
            reference["improvement_pct"] = dict(ref.improvement_pct)
        if ref.optimum is not None:
            reference["optimum"] = {}
            for k, v in ref.optimum.items():
                if k not in params:
                    raise fail(f"reference.optimum.{k}", f"unknown parameter of {model.name}{suggest(k, list(params))}")
                reference["optimum"][k] = valid(params[k], v, f"reference.optimum.{k}")
        if ref.travel_ratio_max is not None:
            reference["travel_ratio_max"] = ref.travel_ratio_max
    return Study(name=cfg.study or Path(path).stem, path=str(path), model=model, vehicle=cfg.vehicle,
                 values=values, tuned=tuple(tuned), objective=objective, travel_limit=travel_limit,
                 travel_range_hz=travel_range, rod_area_k=rod_k, grid_range_hz=grid.range_hz,
                 grid_points=grid.points, band_points=grid.band_points, starts=ms.starts, seed=ms.seed,
                 screen_factor=ms.screen_factor, screen_iterations=ms.screen_iterations,
                 harshness_band_hz=harshness.band_hz, harshness_epsilon=harshness.epsilon if on else None,
                 harshness_points=harshness.points, orifice=orifice, road=road, reference=reference,
                 description=cfg.description, static_stiffness=cfg.fairness.static_stiffness,
                 initial_points=initial_points, unscreened_starts=ms.unscreened, tunnel_starts=ms.tunnelling,
                 linear_solver=cfg.linear_solver)


def _initial_point(item: str | dict, key: str, tuned: list[Tuned], path: str | Path) -> dict[str, float]:
    """One ``multistart.initial_points`` entry: a result.json file (its tuned
    values) or a {name: value} map, clipped into the tuned bounds."""
    if isinstance(item, str):
        file = Path(path).parent / item
        try:
            data = read_json_file(file)
            where = "parameters" if isinstance(data, dict) and "parameters" in data else ""
            item = validate(Params, data[where] if where else data, file, where).root
        except ConfigError as err:
            raise ConfigError(path, key, str(err)) from None
    point = {}
    for t in tuned:
        if t.name not in item:
            raise ConfigError(path, key, f"no value for the tuned parameter {t.name}")
        point[t.name] = min(max(item[t.name], t.lower), t.upper)
    return point


def canonical_study(raw: Any, path: str | Path) -> dict[str, Any]:
    """The canonical form of a study config: validated, every default filled
    in, the model file and the initial-point files inlined by content, so that
    it parses anywhere (``parse_study(canonical, path)``) and two configs that
    mean the same study have the same form (what a sweep's store hashes)."""
    study = parse_study(raw, path)  # every check first
    cfg = validate(StudyConfig, raw, path)
    form = cfg.model_dump(mode="json", by_alias=True, exclude_none=True)
    if isinstance(cfg.model, str) and cfg.model.endswith((".yaml", ".yml")):
        form["model"] = read_model_file(Path(path).parent / cfg.model).model_dump(mode="json", exclude_none=True)
    form["multistart"]["initial_points"] = [dict(p) for p in study.initial_points]
    return form
