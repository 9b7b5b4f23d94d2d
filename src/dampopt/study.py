"""Study definition: the YAML config, validated before anything runs.

A study names a model, fixes parameters, tunes others within bounds, and
states an objective, constraints, a frequency grid, a multistart and the
thesis reference. Every problem is reported as one ``ConfigError`` naming the
file and the key (``tuned.AL.lower``) and what was expected.
"""

from __future__ import annotations

import difflib
import json
import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Callable, Mapping

import yaml

from .yamlio import load_yaml

from .models import MODELS, Model
from .orifice import Orifice
from .road import CLASSES, Road
from .models.declared import ModelFileError, load_model_file
from .parameters import VEHICLE, Parameter
from .quarter_car import METRICS, VEHICLES, metrics_available


class ConfigError(Exception):
    """A bad study config: ``str(err)`` is the one line shown to the user."""

    def __init__(self, path: str | Path, key: str, message: str):
        self.path, self.key = str(path), key
        super().__init__(f"{path}: {key}: {message}" if key else f"{path}: {message}")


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
    then ``fixed`` overrides); tuned ones there are only defaults."""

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
    harshness_band_hz: tuple[float, float] = (30.0, 150.0)
    harshness_epsilon: float | None = None  # harshness <= 1 + ε when set
    harshness_points: int = 40
    orifice: Orifice = field(default_factory=Orifice)
    road: Road = field(default_factory=Road)
    reference: dict[str, Any] = field(default_factory=dict)
    description: str = ""
    #: the static-stiffness rule: "hold" (the coil spring is re-specified so that
    #: the static wheel rate stays k12) or "free" (the absorber's static
    #: stiffness adds to k12, as the thesis' tables assume)
    static_stiffness: str = "hold"
    #: extra starting points (tuned name → value), solved to the end unscreened
    initial_points: tuple[dict[str, float], ...] = ()
    #: unscreened Latin-hypercube starts run beside the screened ones: the
    #: independent sample the estimate of unseen basins needs
    unscreened_starts: int = 16
    #: starts of each tunnelling round below the best found (0: none)
    tunnel_starts: int = 64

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


# ----------------------------------------------------------------------------- helpers
class _Reader:
    """Typed access to a config mapping that reports errors by dotted key."""

    def __init__(self, path: str | Path):
        self.path = path

    def fail(self, key: str, message: str) -> ConfigError:
        return ConfigError(self.path, key, message)

    def mapping(self, value: Any, key: str, allowed: tuple[str, ...] | None = None) -> dict:
        if not isinstance(value, dict):
            raise self.fail(key, f"expected a mapping, got {_kind(value)}")
        if allowed is not None:
            for k in value:
                if k not in allowed:
                    raise self.fail(_join(key, str(k)), "unknown key" + _suggest(str(k), allowed)
                                    + f"; expected one of: {', '.join(allowed)}")
        return value

    def number(self, value: Any, key: str, check: Callable[[float], bool] | None = None,
               expect: str = "") -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise self.fail(key, f"expected a number{' ' + expect if expect else ''}, got {_kind(value)}")
        if check is not None and not check(float(value)):
            raise self.fail(key, f"expected a number {expect}, got {value!r}")
        return float(value)

    def integer(self, value: Any, key: str, minimum: int) -> int:
        if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
            raise self.fail(key, f"expected an integer >= {minimum}, got {value!r}")
        return value

    def choice(self, value: Any, key: str, options: tuple[str, ...]) -> str:
        if value not in options:
            raise self.fail(key, f"expected one of {', '.join(options)}, got {value!r}"
                            + (_suggest(value, options) if isinstance(value, str) else ""))
        return value

    def band(self, value: Any, key: str) -> tuple[float, float]:
        if not isinstance(value, (list, tuple)) or len(value) != 2:
            raise self.fail(key, f"expected [low, high] in Hz, got {value!r}")
        lo = self.number(value[0], key + "[0]", lambda v: v > 0, "> 0 Hz")
        hi = self.number(value[1], key + "[1]")
        if not hi > lo:
            raise self.fail(key, f"expected low < high, got {value!r}")
        return lo, hi

    def within(self, band: tuple[float, float], outer: tuple[float, float], key: str, what: str) -> None:
        if band[0] < outer[0] or band[1] > outer[1]:
            raise self.fail(key, f"{list(band)} Hz lies outside the {what} {list(outer)} Hz")


def _kind(value: Any) -> str:
    return "nothing" if value is None else f"{type(value).__name__} {value!r}"


def _join(key: str, sub: str) -> str:
    return f"{key}.{sub}" if key else sub


def _suggest(word: str, options: tuple[str, ...] | list[str]) -> str:
    close = difflib.get_close_matches(word, list(options), n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


TOP_KEYS = ("study", "description", "model", "variant", "vehicle", "fixed", "tuned", "objective",
            "constraints", "fairness", "grid", "multistart", "orifice", "road", "reference")
ORIFICE_KEYS = ("low_speed_rate", "high_speed_rate", "changeover_velocity", "rebound_ratio", "smoothing",
                "opening_velocity", "opening_gain")


# ----------------------------------------------------------------------------- loading
def read_yaml_file(path: str | Path) -> Any:
    """A YAML file's contents; ConfigError naming the file if it is missing,
    unreadable or malformed (study configs and sweep files)."""
    path = Path(path)
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise ConfigError(path, "", "no such file") from None
    except OSError as err:
        raise ConfigError(path, "", f"cannot read ({err.strerror})") from None
    try:
        return load_yaml(text)
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(err, "problem", None) or "could not parse"
        raise ConfigError(path, "", f"malformed YAML{where}: {problem}") from None


def load_study(path: str | Path) -> Study:
    """Read and validate a study config; raise ConfigError on the first problem."""
    return parse_study(read_yaml_file(path), path)


def parse_study(raw: Any, path: str | Path = "<config>") -> Study:
    r = _Reader(path)
    if raw is None:
        raise r.fail("", "empty config; expected a mapping with keys " + ", ".join(TOP_KEYS))
    cfg = r.mapping(raw, "", TOP_KEYS)
    for required in ("model", "tuned", "objective"):
        if required not in cfg:
            raise r.fail(required, "missing (required)")

    model_name = cfg["model"]
    if isinstance(model_name, str) and model_name.endswith((".yaml", ".yml")):
        model_path = Path(path).parent / model_name
        try:
            cls = load_model_file(model_path)
        except ModelFileError as err:
            raise ConfigError(model_path, err.key, str(err)) from None
    elif model_name in MODELS:
        cls = MODELS[model_name]
    else:
        raise r.fail("model", f"unknown model {model_name!r}{_suggest(str(model_name), list(MODELS))}; "
                     f"expected one of: {', '.join(MODELS)}, or a model file (*.yaml)")
    model_name = cls.name
    if "variant" in cfg and not cls.variants:
        raise r.fail("variant", f"{model_name} has no variants")
    model = cls(r.choice(cfg["variant"], "variant", cls.variants) if "variant" in cfg else None)
    vehicle = r.choice(cfg.get("vehicle", "grounded"), "vehicle", VEHICLES)
    params = {q.name: q for q in VEHICLE + model.parameters}
    derived = model.normalised.name if model.normalised else None

    def param(name: Any, key: str) -> Parameter:
        if name == derived:
            raise r.fail(key, f"{name} is not set by a study: it is fixed by the quasi-static "
                         f"damping rule (damping at low frequency = b12)")
        if name not in params:
            raise r.fail(key, f"unknown parameter {name!r} of {model_name}{_suggest(str(name), list(params))}")
        return params[name]

    values = {q.name: q.default for q in params.values()}
    fixed = r.mapping(cfg.get("fixed") or {}, "fixed")
    for name, value in fixed.items():
        key = f"fixed.{name}"
        q = param(name, key)
        v = r.number(value, key)
        why = q.check(v)
        if why:
            raise r.fail(key, f"{q.description}: {why}")
        values[name] = v

    tuned_raw = r.mapping(cfg["tuned"], "tuned")
    if not tuned_raw:
        raise r.fail("tuned", "expected at least one tuned parameter")
    tuned = []
    for name, spec in tuned_raw.items():
        key = f"tuned.{name}"
        q = param(name, key)
        if name in fixed:
            raise r.fail(key, f"{name} is both fixed and tuned")
        if name == "rho":
            raise r.fail(key, "rho is a fixed property of the fluid, not a tuned parameter")
        if isinstance(spec, (list, tuple)):
            if len(spec) != 2:
                raise r.fail(key, f"expected [lower, upper] or a mapping with lower/upper, got {spec!r}")
            spec = {"lower": spec[0], "upper": spec[1]}
        spec = r.mapping(spec, key, ("lower", "upper", "scale"))
        for b in ("lower", "upper"):
            if b not in spec:
                raise r.fail(f"{key}.{b}", "missing (required)")
        lo = r.number(spec["lower"], f"{key}.lower")
        hi = r.number(spec["upper"], f"{key}.upper")
        if not lo < hi:
            raise r.fail(f"{key}.lower", f"expected lower < upper, got {lo:g} >= {hi:g}")
        why = q.check(lo)
        if why:
            raise r.fail(f"{key}.lower", f"{q.description}: {why}")
        scale = r.choice(spec.get("scale", "auto"), f"{key}.scale", ("auto", "log", "linear"))
        spans = lo > 0 and hi / lo >= 10.0
        if scale == "log" and not lo > 0:
            raise r.fail(f"{key}.scale", f"log scale needs lower > 0, got {lo:g}")
        tuned.append(Tuned(name, lo, hi, log=(scale == "log") or (scale == "auto" and spans)))

    grid = r.mapping(cfg.get("grid") or {}, "grid", ("range_hz", "points", "band_points"))
    grid_range = r.band(grid.get("range_hz", [0.1, 30.0]), "grid.range_hz")
    grid_points = r.integer(grid.get("points", 100), "grid.points", 10)
    band_points = r.integer(grid.get("band_points", 41), "grid.band_points", 3)

    obj = r.mapping(cfg["objective"], "objective", ("metric", "band_hz", "aggregate", "power"))
    for required in ("metric", "band_hz"):
        if required not in obj:
            raise r.fail(f"objective.{required}", "missing (required)")
    metric = r.choice(obj["metric"], "objective.metric", tuple(METRICS))
    if metric not in metrics_available(vehicle):
        raise r.fail("objective.metric", f"{metric} needs vehicle: free (the grounded quarter car has no body motion)")
    band = r.band(obj["band_hz"], "objective.band_hz")
    r.within(band, grid_range, "objective.band_hz", "frequency grid grid.range_hz")
    objective = Objective(
        metric=metric, band_hz=band,
        aggregate=r.choice(obj.get("aggregate", "max"), "objective.aggregate", ("max", "sum", "road_rms")),
        power=r.number(obj.get("power", 1.0), "objective.power", lambda v: v > 0, "> 0"))

    cons = r.mapping(cfg.get("constraints") or {}, "constraints", ("travel_ratio", "rod_area", "harshness"))
    travel_limit = travel_range = None
    if cons.get("travel_ratio") is not None:
        tr = r.mapping(cons["travel_ratio"], "constraints.travel_ratio", ("limit", "range_hz"))
        if not model.travel_outputs:
            raise r.fail("constraints.travel_ratio", f"{model_name} has no decoupler travel output")
        if "limit" not in tr:
            raise r.fail("constraints.travel_ratio.limit", "missing (required)")
        travel_limit = r.number(tr["limit"], "constraints.travel_ratio.limit", lambda v: v > 0, "> 0")
        travel_range = r.band(tr.get("range_hz", list(grid_range)), "constraints.travel_ratio.range_hz")
        r.within(travel_range, grid_range, "constraints.travel_ratio.range_hz", "frequency grid grid.range_hz")
    rod_k = None
    if cons.get("rod_area") is not None:
        ra = r.mapping(cons["rod_area"], "constraints.rod_area", ("k",))
        if not {"Ar", "Ap"} <= set(params):
            raise r.fail("constraints.rod_area", f"{model_name} has no piston rod (Ar, Ap)")
        if "k" not in ra:
            raise r.fail("constraints.rod_area.k", "missing (required): the limit Ar <= k·Ap")
        rod_k = r.number(ra["k"], "constraints.rod_area.k", lambda v: 0 < v < 1, "in (0, 1)")
        if not {"Ar", "Ap"} & {t.name for t in tuned} and values["Ar"] > rod_k * values["Ap"]:
            raise r.fail("constraints.rod_area.k", f"the fixed Ar = {values['Ar']:g} m^2 exceeds "
                         f"{rod_k:g}·Ap = {rod_k * values['Ap']:g} m^2")

    harsh = cons.get("harshness", {} if model.harshness_by_default else False)
    harshness_band, harshness_eps, harshness_points = (30.0, 150.0), None, 40
    if harsh not in (False, None):
        h = r.mapping(harsh, "constraints.harshness", ("epsilon", "band_hz", "points"))
        harshness_eps = r.number(h.get("epsilon", 0.01), "constraints.harshness.epsilon", lambda v: v >= 0, ">= 0")
        harshness_band = r.band(h.get("band_hz", [30.0, 150.0]), "constraints.harshness.band_hz")
        harshness_points = r.integer(h.get("points", 40), "constraints.harshness.points", 2)

    ms = r.mapping(cfg.get("multistart") or {}, "multistart",
                   ("starts", "seed", "screen_factor", "screen_iterations", "unscreened", "tunnelling",
                    "initial_points"))
    starts = r.integer(ms.get("starts", 32), "multistart.starts", 1)
    seed = r.integer(ms.get("seed", 0), "multistart.seed", 0)
    screen_factor = r.integer(ms.get("screen_factor", 3), "multistart.screen_factor", 1)
    screen_iterations = r.integer(ms.get("screen_iterations", 20), "multistart.screen_iterations", 1)
    unscreened = r.integer(ms.get("unscreened", 16), "multistart.unscreened", 0)
    tunnelling = r.integer(ms.get("tunnelling", 64), "multistart.tunnelling", 0)
    initial_points = _initial_points(r, ms.get("initial_points", []), tuned, Path(path).parent)

    fair = r.mapping(cfg.get("fairness") or {}, "fairness", ("static_stiffness",))
    static_rule = r.choice(fair.get("static_stiffness", "hold"), "fairness.static_stiffness", ("hold", "free"))

    orf = r.mapping(cfg.get("orifice") or {}, "orifice", ORIFICE_KEYS)
    orifice = Orifice(**{k: r.number(v, f"orifice.{k}", lambda x: x > 0, "> 0") for k, v in orf.items()},
                      **({} if "low_speed_rate" in orf else {"low_speed_rate": values["b12"]}),
                      **({} if "high_speed_rate" in orf else {"high_speed_rate": values["b12"] / 2}))
    rd = r.mapping(cfg.get("road") or {}, "road", ("class", "speed_m_s", "band_hz"))
    road = Road(road_class=r.choice(rd.get("class", "C"), "road.class", tuple(CLASSES)),
                speed_m_s=r.number(rd.get("speed_m_s", 20.0), "road.speed_m_s", lambda v: v > 0, "> 0 m/s"),
                band_hz=r.band(rd.get("band_hz", [0.5, 30.0]), "road.band_hz"))
    reference = _reference(r, cfg.get("reference"), params, vehicle)
    name = cfg.get("study", Path(path).stem)
    if not isinstance(name, str) or name in ("", ".", "..") or "/" in name or "\\" in name:
        raise r.fail("study", f"expected a folder name (not empty, '.' or '..', no '/' or '\\'), got {name!r}")
    description = cfg.get("description", "")
    if not isinstance(description, str):
        raise r.fail("description", f"expected text, got {_kind(description)}")
    return Study(name=name, path=str(path), model=model, vehicle=vehicle, values=values,
                 tuned=tuple(tuned), objective=objective, travel_limit=travel_limit,
                 travel_range_hz=travel_range, rod_area_k=rod_k, grid_range_hz=grid_range,
                 grid_points=grid_points, band_points=band_points, starts=starts, seed=seed,
                 screen_factor=screen_factor, screen_iterations=screen_iterations,
                 harshness_band_hz=harshness_band, harshness_epsilon=harshness_eps,
                 harshness_points=harshness_points, orifice=orifice, road=road, reference=reference,
                 description=description, static_stiffness=static_rule, initial_points=initial_points,
                 unscreened_starts=unscreened, tunnel_starts=tunnelling)


def _initial_points(r: _Reader, raw: Any, tuned: list[Tuned], base: Path) -> tuple[dict[str, float], ...]:
    """``multistart.initial_points``: result.json files (their tuned values) or
    {name: value} maps, each clipped into the tuned bounds."""
    if not isinstance(raw, list):
        raise r.fail("multistart.initial_points", f"expected a list of result.json files or "
                     f"{{name: value}} maps, got {_kind(raw)}")
    points = []
    for i, item in enumerate(raw):
        key = f"multistart.initial_points[{i}]"
        if isinstance(item, str):
            file = base / item
            try:
                data = json.loads(file.read_text())
            except OSError as err:
                raise r.fail(key, f"cannot read {file} ({err.strerror})") from None
            except ValueError:
                raise r.fail(key, f"{file} is not JSON") from None
            item = data.get("parameters", data) if isinstance(data, dict) else data
        item = r.mapping(item, key)
        point = {}
        for t in tuned:
            if t.name not in item:
                raise r.fail(key, f"no value for the tuned parameter {t.name}")
            point[t.name] = min(max(r.number(item[t.name], f"{key}.{t.name}"), t.lower), t.upper)
        points.append(point)
    return tuple(points)


def _reference(r: _Reader, raw: Any, params: dict[str, Parameter], vehicle: str) -> dict[str, Any]:
    """The thesis' reported numbers: ``source``, ``improvement_pct``, ``optimum``,
    ``travel_ratio_max``."""
    if raw is None:
        return {}
    ref = r.mapping(raw, "reference", ("source", "improvement_pct", "optimum", "travel_ratio_max"))
    out: dict[str, Any] = {}
    if "source" in ref:
        out["source"] = str(ref["source"])
    if "improvement_pct" in ref:
        imp = r.mapping(ref["improvement_pct"], "reference.improvement_pct", metrics_available(vehicle))
        out["improvement_pct"] = {k: r.number(v, f"reference.improvement_pct.{k}") for k, v in imp.items()}
    if "optimum" in ref:
        opt = r.mapping(ref["optimum"], "reference.optimum", tuple(params))
        out["optimum"] = {}
        for k, v in opt.items():
            val = r.number(v, f"reference.optimum.{k}")
            why = params[k].check(val)
            if why:
                raise r.fail(f"reference.optimum.{k}", why)
            out["optimum"][k] = val
    if "travel_ratio_max" in ref:
        out["travel_ratio_max"] = r.number(ref["travel_ratio_max"], "reference.travel_ratio_max")
    return out
