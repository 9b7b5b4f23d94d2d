"""Tuned parameter values given for a study (``dampopt evaluate --params``):
the thesis optimum in its config, or a JSON file (a result.json or a plain
object), validated like the config itself. Values must be finite; values
outside the study's tuned bounds are allowed (result.json flags them)."""

from __future__ import annotations

import json
import math
from pathlib import Path

from .study import ConfigError, Study


class ParamsError(ConfigError):
    pass


def load_params(spec: str, study: Study) -> dict[str, float]:
    """Tuned values for ``evaluate``, validated like the config."""
    names = [t.name for t in study.tuned]
    if spec == "thesis":
        opt = study.reference.get("optimum")
        if not opt:
            raise ParamsError(study.path, "reference.optimum", "missing: --params thesis needs the thesis optimum")
        source, values, where = study.path, opt, "reference.optimum"
    else:
        source, where = spec, ""
        try:
            data = json.loads(Path(spec).read_text())
        except FileNotFoundError:
            raise ParamsError(spec, "", "no such file") from None
        except (OSError, json.JSONDecodeError) as err:
            raise ParamsError(spec, "", f"not readable JSON ({err})") from None
        if isinstance(data, dict) and isinstance(data.get("parameters"), dict):  # a result.json
            values = {k: v for k, v in data["parameters"].items() if k in names}
            where = "parameters"
        elif isinstance(data, dict):
            values = data
            for k in values:
                if k not in names:
                    raise ParamsError(spec, k, f"not a tuned parameter of {study.name} (tuned: {', '.join(names)})")
        else:
            raise ParamsError(spec, "", "expected a JSON object of parameter values")
    out = {}
    for name in names:
        key = f"{where}.{name}" if where else name
        if name not in values:
            raise ParamsError(source, key, "missing: every tuned parameter needs a value")
        v = values[name]
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise ParamsError(source, key, f"expected a number, got {v!r}")
        try:
            f = float(v)
        except OverflowError:  # an integer beyond float range
            f = math.inf
        if not math.isfinite(f):  # JSON's Infinity/NaN: every metric would be NaN
            got = v if isinstance(v, float) else "an integer beyond float range"
            raise ParamsError(source, key, f"expected a finite number, got {got}")
        why = study.parameters[name].check(f)
        if why:
            raise ParamsError(source, key, why)
        out[name] = f
    return out
