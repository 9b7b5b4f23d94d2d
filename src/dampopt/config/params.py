"""Tuned parameter values given for a study (``dampopt evaluate --params``):
the thesis optimum in its config, or a JSON file (a result.json or a plain
object), validated like the config itself. Values must be finite; values
outside the study's tuned bounds are allowed (result.json flags them)."""

from __future__ import annotations

from typing import Mapping

from ..study import Study
from .errors import ConfigError, validate
from .schema import Params
from .yamlfile import read_json_file


class ParamsError(ConfigError):
    pass


def load_params(spec: "str | Mapping[str, float]", study: Study) -> dict[str, float]:
    """Tuned values for ``evaluate``: ``thesis`` (the config's reference
    optimum), a JSON file (a flat mapping or a result.json) or a mapping,
    validated like the config (the schema's ``Params``: finite numbers by
    name), then against the study."""
    names = [t.name for t in study.tuned]

    def tuned_only(values: dict[str, float], source: str) -> dict[str, float]:
        for k in values:
            if k not in names:
                raise ParamsError(source, k, f"not a tuned parameter of {study.name} (tuned: {', '.join(names)})")
        return values

    if isinstance(spec, Mapping):
        source, where = "<params>", ""
        values = tuned_only(validate(Params, dict(spec), source).root, source)
    elif spec == "thesis":
        opt = study.reference.get("optimum")
        if not opt:
            raise ParamsError(study.path, "reference.optimum", "missing: --params thesis needs the thesis optimum")
        source, values, where = study.path, opt, "reference.optimum"
    else:
        source, where = spec, ""
        data = read_json_file(spec)
        if isinstance(data, dict) and isinstance(data.get("parameters"), dict):  # a result.json
            where = "parameters"
            values = {k: v for k, v in validate(Params, data["parameters"], spec, where).root.items() if k in names}
        else:
            values = tuned_only(validate(Params, data, spec).root, spec)
    out = {}
    for name in names:
        key = f"{where}.{name}" if where else name
        if name not in values:
            raise ParamsError(source, key, "missing: every tuned parameter needs a value")
        why = study.parameters[name].check(values[name])
        if why:
            raise ParamsError(source, key, why)
        out[name] = float(values[name])
    return out
