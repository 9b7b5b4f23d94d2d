"""Tuned parameter values given for a study (``dampopt evaluate --params``):
the thesis optimum in its config, or a JSON file (a result.json or a plain
object), validated like the config itself. Values must be finite; values
outside the study's tuned bounds are allowed (result.json flags them) where
the responses there are finite (probed before any work)."""

from __future__ import annotations

from typing import Mapping

import numpy as np

from ..study import StudySpec
from .errors import ConfigError, validate
from .schema import Params
from .yamlfile import read_json_file


#: frequencies of each band the given values' responses are probed at
PROBE_POINTS = 400


class ParamsError(ConfigError):
    pass


def load_params(spec: "str | Mapping[str, float]", study: StudySpec) -> dict[str, float]:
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
    _probe(study, out, source, where)
    return out


def _probe(study: StudySpec, values: dict[str, float], source: str, where: str) -> None:
    """The responses at ``values`` over the study's grid range, the bands its
    quantities measure beyond it (the harshness band) and the passivity band (what verification evaluates) must be finite:
    a value far outside the tuned bounds (CL = 1e-300, Ar = Ap, every value
    1e15) is refused here, naming it, not after the work with NaN results."""
    from ..physics.modelcheck import CHECK_HZ
    from ..physics.response import ResponseFunction

    bands = [study.grid.range_hz, *filter(None, (q.probe_band_hz() for q in study.quantities))]
    hz = np.concatenate([*(np.geomspace(*band, PROBE_POINTS) for band in bands), CHECK_HZ])
    point = {**study.values, **values}
    with np.errstate(all="ignore"):
        derived = study.resolved(point)
        bad = next((n for n, v in derived.items() if not np.isfinite(float(v))), None)
        what = f"the derived {bad}" if bad else ResponseFunction(study.model, point, study.vehicle,
                                                                   resolve=study.resolved)([], hz).nonfinite()
    if what is None:
        return
    outside = [t.name for t in study.tuned if not t.lower <= values[t.name] <= t.upper]
    key = ", ".join(f"{where}.{n}" if where else n for n in outside) or where
    bounds = "; ".join(f"{t.name} = {values[t.name]:g} outside [{t.lower:g}, {t.upper:g}]"
                       for t in study.tuned if t.name in outside[:2]) + ("; …" if len(outside) > 2 else "")
    bounds = bounds or "all within the tuned bounds"
    raise ParamsError(source, key, f"{what} is not finite at these values ({bounds}): give values where the "
                      "model holds")
