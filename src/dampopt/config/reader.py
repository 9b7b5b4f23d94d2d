"""Reading a study config into the typed :class:`~dampopt.study.StudySpec`:
the schema first (:mod:`dampopt.config.schema`), then the checks that need
the model (parameter names, physical validity, bands inside the grid), and
the canonical form a sweep hashes. Every problem is one ``ConfigError``
naming the file and the key (``tuned.AL.lower``) and what was expected.
"""

from __future__ import annotations

import math
from functools import lru_cache
from pathlib import Path
from typing import Any

from ..constraints import KINDS, Constraint, Setting
from ..models import MODELS, Model
from ..models.declared import ModelFileError, declared_model
from ..physics.modelcheck import check_model
from ..models.parameters import VEHICLE, Parameter
from ..physics.orifice import Orifice
from ..physics.quarter_car import METRICS, metrics_available
from ..physics.road import Road
from ..objectives import KINDS as OBJECTIVES
from ..study import NOMINAL, CaseAggregate, FrequencyGrid, SearchSettings, StudySpec, Tuned, VehicleCase
from .errors import ConfigError, suggest, validate
from .schema import CASE_VALUES, Cases, Constraints, ModelFile, Params, StudyConfig
from .yamlfile import read_json_file, read_yaml_file

__all__ = ["load_study", "parse_study", "canonical_study", "read_model_file", "load_model_file"]


def load_study(path: str | Path) -> StudySpec:
    """Read and validate a study config; raise ConfigError on the first problem."""
    return parse_study(read_yaml_file(path, "study"), path)


def read_model_file(path: str | Path) -> ModelFile:
    """A model file, read and validated by the schema (not yet built)."""
    if not Path(path).exists():
        raise ConfigError(path, "", "no such model file")
    return validate(ModelFile, read_yaml_file(path, "model"), path)


def load_model_file(path: str | Path) -> type[Model]:
    """The Model class a model file declares; ConfigError naming the file and key."""
    try:
        return _checked(declared_model(read_model_file(path), path))
    except ModelFileError as err:
        raise ConfigError(path, err.key, str(err)) from None


def _checked(model: type[Model]) -> type[Model]:
    """A declared model once its responses pass the sampled checks (``physics.modelcheck``)."""
    check_model(model())
    return model


def _model_class(ref: str | ModelFile, path: str | Path) -> type[Model]:
    """The model a config names: built-in, a model file relative to it, or inline."""
    if isinstance(ref, ModelFile):
        try:
            return _checked(declared_model(ref, f"{path} (inline)"))
        except ModelFileError as err:
            raise ConfigError(path, f"model.{err.key}" if err.key else "model", str(err)) from None
    if ref.endswith((".yaml", ".yml")):
        return load_model_file(Path(path).parent / ref)
    if ref in MODELS:
        return MODELS[ref]
    raise ConfigError(path, "model", f"unknown model {ref!r}{suggest(ref, list(MODELS))}; expected one of: "
                      f"{', '.join(MODELS)}, or a model file (*.yaml)")


@lru_cache(maxsize=None)
def _builtin_model(name: str, variant: str | None) -> Model:
    """One instance of a built-in model and variant in a process: a model is
    immutable, so the expressions it derives on first use (its elimination
    and the damping rule's form) are derived once, not for every study parsed
    (a sweep parses each case; docs/benchmarks.md)."""
    return MODELS[name](variant)


def parse_study(raw: Any, path: str | Path = "<config>") -> StudySpec:
    """Validate a parsed config (schema first, then the checks that need the
    model) and build the StudySpec; raise ConfigError on the first problem."""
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
    model = _builtin_model(cls.name, cfg.variant) if MODELS.get(cls.name) is cls else cls(cfg.variant)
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
        tuned.append(Tuned(name=name, lower=b.lower, upper=b.upper, log=b.scale == "log" or (b.scale == "auto" and spans)))

    grid = cfg.grid

    def within(band: tuple[float, float], key: str) -> tuple[float, float]:
        if band[0] < grid.range_hz[0] or band[1] > grid.range_hz[1]:
            raise fail(key, f"{list(band)} Hz lies outside the frequency grid grid.range_hz {list(grid.range_hz)} Hz")
        return band

    obj = cfg.objective
    if obj.metric not in metrics_available(cfg.vehicle):
        raise fail("objective.metric", f"{obj.metric} needs vehicle: free (the grounded quarter car has no body motion)")
    band = within(obj.band_hz, "objective.band_hz")
    road = Road(cfg.road.road_class, cfg.road.speed_m_s, cfg.road.band_hz)
    objective = OBJECTIVES[obj.aggregate].of(obj.metric, band, obj.power, road)

    cons = cfg.constraints or Constraints.model_construct()
    setting = Setting(model=model, vehicle=cfg.vehicle, values=values, params=frozenset(params), tuned=frozenset(t.name for t in tuned),
                      grid_range_hz=grid.range_hz, grid_points=grid.points, road=road, fail=fail, within=within)
    quantities, constraints = [], []
    for kind in KINDS:  # each reads its own section
        quantity, limit = kind.read(getattr(cons, kind.key), setting)
        if quantity is not None:
            quantities.append(quantity)
            if limit is not None:
                constraints.append(Constraint(quantity, limit))

    ms = cfg.multistart
    initial_points = tuple(_initial_point(p, f"multistart.initial_points[{i}]", tuned, path)
                           for i, p in enumerate(ms.initial_points))
    # a damping rule normalise cannot solve exactly: Rh a variable of the NLP, the rule its equality
    damping_in_nlp = model.normalised is not None and not model.damping_rule_affine
    given = initial_points  # the canonical form's: the config's own
    if model.normalised is not None and damping_in_nlp:
        lo, hi, rh = *RH_BOUNDS, model.normalised.name
        tuned.append(Tuned(name=rh, lower=lo, upper=hi, log=True))
        initial_points = tuple({**p, rh: math.sqrt(lo * hi)} for p in initial_points)
    orf = cfg.orifice
    orifice = Orifice(**{k: v for k, v in orf.model_dump().items() if v is not None}
                      | {"low_speed_rate": orf.low_speed_rate or values["b12"],
                         "high_speed_rate": orf.high_speed_rate or values["b12"] / 2})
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
    cases = _cases(cfg.cases, values, cfg.vehicle, fail) if cfg.cases is not None else None
    if cases and not objective.epigraph:
        raise fail("cases", f"a study of several vehicle cases minimises the worst case's peak: it needs "
                   f"objective.aggregate: max, got {obj.aggregate}")
    return StudySpec(name=cfg.study or Path(path).stem, path=str(path), model=model, vehicle=cfg.vehicle,
                 values=values, tuned=tuple(tuned), objective=objective, quantities=tuple(quantities),
                 constraints=tuple(constraints), grid=FrequencyGrid(**grid.model_dump()),
                 multistart=SearchSettings(**ms.model_dump(exclude={"initial_points"})),
                 orifice=orifice, road=road, reference=reference,
                 description=cfg.description, static_stiffness=cfg.fairness.static_stiffness,
                 initial_points=initial_points,
                 linear_solver=cfg.linear_solver, canonical=_canonical(cfg, path, given),
                 damping_in_nlp=damping_in_nlp,
                 case_aggregate=CaseAggregate.MAX if cfg.cases is None else CaseAggregate(cfg.cases.aggregate),
                 **({"cases": cases} if cases is not None else {}))


def _cases(spec: Cases, values: dict[str, float], vehicle: str, fail) -> tuple[VehicleCase, ...]:
    """The nominal case, the named ones, then the grid's combinations (``Cases.grid_cases``), each
    with its weight (1 unless given; it counts in ``cases.aggregate: mean``)."""
    out = [VehicleCase(name=NOMINAL, overrides={}, weight=spec.nominal_weight or 1.0)]
    for i, c in enumerate(spec.named or []):
        overrides = {k: float(v) for k in CASE_VALUES if (v := getattr(c, k)) is not None}
        if not overrides:
            raise fail(f"cases.named[{i}]", f"{c.name} overrides nothing: give m1, m2 or k2r")
        out.append(VehicleCase(name=c.name, overrides=overrides, weight=c.weight or 1.0))
    for name, relative in spec.grid_cases():
        overrides = {k: values[k] * (1 + v) for k, v in relative.items()}
        out.append(VehicleCase(name=name, overrides=overrides, weight=(spec.grid_weights or {}).get(name, 1.0)))
    if vehicle != "free" and any("m1" in c.overrides for c in out):
        raise fail("cases", "m1 (the body mass) needs vehicle: free (the grounded quarter car has no body)")
    return tuple(out)


#: the bounds of the normalised parameter (Rh, N·s/m^5) where the NLP holds the damping rule as an
#: equality: 8 decades around the orifice resistances of the thesis' designs (~1e8 – 1e9)
RH_BOUNDS = (1.0e5, 1.0e13)


def _canonical(cfg: StudyConfig, path: str | Path, initial_points: tuple[dict[str, float], ...]) -> dict[str, Any]:
    """The canonical form of a validated config: every default filled in, the
    model file and the initial-point files inlined by content."""
    form = cfg.model_dump(mode="json", by_alias=True, exclude_none=True)
    # a constraint off by default is left out where it is off: a kind added later leaves every
    # existing study's form, and so every sweep case's key, as it was
    off = {name for name, f in Constraints.model_fields.items() if f.default == "off"}
    form["constraints"] = {k: v for k, v in form.get("constraints", {}).items() if not (k in off and v == "off")}
    if isinstance(cfg.model, str) and cfg.model.endswith((".yaml", ".yml")):
        form["model"] = read_model_file(Path(path).parent / cfg.model).model_dump(mode="json", exclude_none=True)
    form["multistart"]["initial_points"] = [dict(p) for p in initial_points]
    return form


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
    return parse_study(raw, path).canonical
