"""Case expansion: a sweep file read into a typed :class:`SweepSpec` of
typed :class:`Case` objects, each with its label (axis values), canonical
study, key, evaluate-mode parameter values and warm-start plan.

A sweep file:

    sweep: modelA_mass_travel
    base: ../modelA.yaml                 # a study config, relative to this file
    mode: optimise                       # optimise | evaluate
    params: thesis                       # evaluate mode: thesis | FILE.json (relative to this file)
    set: {multistart: {starts: 8}}       # overrides for every case (optional)
    axes:                                # the cases are the product of the axes
      - {key: tuned.mL.upper, values: [0.25, 0.5, 1.0]}
      - {key: constraints.travel_ratio.limit, grid: {from: 1, to: 3, points: 3}}
      - {key: fixed.m2, range: {from: 24, to: 36}}    # sampled, see below
    samples: 20                          # space-filling points over the range axes
    seed: 0

Each axis sets one dotted key of the base config (``fixed.m2``,
``tuned.mL.upper``, ``constraints.travel_ratio.limit``, ``model``, …), by a
``values`` list, a ``grid`` (linear or ``scale: log``), or a ``range``: the
range axes are sampled together by a seeded Latin hypercube of ``samples``
points, and that set is crossed with the other axes. Every case is valid
before anything runs, checked before the cases are expanded: each group of
axes that interact over its own values, on the base (:func:`load_sweep`).

**A case is its content.** The client resolves every path: each case is its
canonical study (:func:`dampopt.config.reader.canonical_study`: every default filled
in, the model file and initial-point files inlined), plus, in evaluate mode,
the parameter values themselves. A case's ``key`` is the SHA-256 of that
(JSON, sorted keys, compact; the per-case name ``NAME_3`` left out), the mode
and :data:`dampopt.campaign.versioning.RESULTS_VERSION`. So a rerun after editing the
axes recomputes only the cases that are new, a case that moved position keeps
its result, and a change of numerics (a bumped RESULTS_VERSION) recomputes
everything. Workers get plain data and never read the client's files, which
is what lets a Dask cluster without a shared filesystem run a sweep.
"""

from __future__ import annotations

import copy
import dataclasses
import hashlib
import itertools
import json
from pathlib import Path
from typing import Any

import numpy as np

from ..config.errors import ConfigError, validate
from ..config.overrides import merge, set_key
from ..config.params import load_params
from ..config.reader import canonical_study, parse_study
from ..config.schema import Axis, SweepConfig, WarmStarts
from ..config.yamlfile import read_yaml_file
from .versioning import RESULTS_VERSION


@dataclasses.dataclass(frozen=True, kw_only=True)
class Case:
    """One case of a sweep, as plain data a worker needs (no file of the client's)."""

    #: its position in the sweep (the case order: waves and names follow it)
    id: int
    #: its content's SHA-256 (:func:`case_key`): the store's row
    key: str
    #: axis key → its value in this case
    label: dict[str, Any]
    #: its canonical study (defaults filled, files inlined), named ``NAME_<id>``
    config: dict[str, Any]
    #: evaluate mode: the tuned values verified (SI); optimise mode: None
    params: dict[str, float] | None
    #: its warm-start wave (``wave_of``: by case order; 0 without warm starts)
    wave: int = 0
    #: the ids of the earlier cases whose optima it also starts from
    seeds: tuple[int, ...] = ()


@dataclasses.dataclass(frozen=True, kw_only=True)
class SweepSpec:
    """A sweep file read and validated: its name, mode, axes and every case."""

    name: str
    mode: str
    #: evaluate mode: ``thesis`` or the parameter file, as the sweep file gives it
    params: str
    #: the axis keys, in the order of the file (a joint sampled axis contributes each of its keys)
    axes: tuple[str, ...]
    cases: tuple[Case, ...]
    #: the sweep file and its base study config
    path: str
    base: str

    def listing(self) -> dict[str, Any]:
        """sweep.json: the sweep's cases by key and label (what a report shows)."""
        return {"name": self.name, "mode": self.mode, "axes": list(self.axes), "path": self.path,
                "base": self.base, "results_version": RESULTS_VERSION,
                "cases": [{"id": c.id, "key": c.key, "label": c.label} for c in self.cases]}

def _axis_values(axis: Axis) -> list:
    if axis.values is not None:
        return list(axis.values)
    g = axis.grid
    assert g is not None  # the schema gives an axis one of values, grid, range; range axes are sampled jointly
    return [float(v) for v in (np.geomspace(g.start, g.to, g.points) if g.scale == "log"
                               else np.linspace(g.start, g.to, g.points))]


def case_key(canonical: dict, mode: str, params: dict | None) -> str:
    """A case's identity: SHA-256 of its canonical study without its name, its
    mode, its parameter values (evaluate mode) and the results version."""
    blob = {"study": {k: v for k, v in canonical.items() if k != "study"}, "mode": mode,
            "params": params if mode == "evaluate" else None, "results_version": RESULTS_VERSION}
    text = json.dumps(blob, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()


#: a case's numbers that its NLP takes as parameters, not as constants of its graph
NLP_NUMBERS = {"limit", "k", "epsilon"}


def structure_key(canonical: dict, study) -> str:
    """The structure of a case's NLP (``optimise.runner.Structures``): its
    canonical study without what the NLP takes as numbers (the tuned bounds,
    whose names and scaling stay, and the constraints' limits) or does not
    use (name, description, reference, the search settings other than the
    screening iterations)."""
    rest = {k: v for k, v in canonical.items() if k not in ("study", "description", "reference", "tuned", "multistart")}
    rest["constraints"] = {name: {k: v for k, v in c.items() if k not in NLP_NUMBERS} if isinstance(c, dict) else c
                           for name, c in (canonical.get("constraints") or {}).items()}
    blob = [rest, [(t.name, t.log) for t in study.tuned], study.multistart.screen_iterations]
    return hashlib.sha256(json.dumps(blob, sort_keys=True, separators=(",", ":")).encode()).hexdigest()


def load_sweep(path: str | Path) -> SweepSpec:
    """Read and validate a sweep file into its :class:`SweepSpec`: name, mode,
    params spec and the cases, each a :class:`Case` (its key, label,
    canonical study, evaluate-mode parameter values and warm-start plan).

    Validation comes before expansion: the base (with ``set``) once, then
    each group of axes that interact (:func:`_interact`) over the product of
    its own values only, each on the base; a lone axis is each of its values
    once. A case is then the base's canonical form with the changes its
    groups' values made (:func:`_diff`), so no case is validated (or its
    model built) again: a bad value among 9990 cases is refused in about a
    second. Groups whose changes touch one entry of the form (two tuned bounds
    clipping one initial point) are merged and validated together, so the
    composed form is always the one ``canonical_study`` gives."""
    path = Path(path)
    spec = validate(SweepConfig, read_yaml_file(path, "sweep"), path)
    base_path = path.parent / spec.base
    if not base_path.is_file():
        raise ConfigError(path, "base", f"no such study config {base_path}")
    base = read_yaml_file(base_path, "study")  # a malformed base is named by its own path
    parse_study(base, base_path)      # so is a base that is not a valid study
    merge(base, spec.set or {})
    params_spec = spec.params if spec.params == "thesis" else str(path.parent / spec.params)
    name = spec.sweep or path.stem
    axes = [_Axis(i, (a.key,), [(v,) for v in _axis_values(a)]) for i, a in enumerate(spec.axes) if a.range is None]
    sampled = [(i, a) for i, a in enumerate(spec.axes) if a.range is not None]
    if sampled:  # the range axes: one joint axis of space-filling points
        from ..optimise.multistart import latin_hypercube

        u = latin_hypercube(spec.samples, len(sampled), spec.seed)
        points = [tuple(float(a.range.start * (a.range.to / a.range.start) ** x if a.range.scale == "log"
                              else a.range.start + (a.range.to - a.range.start) * x)
                        for (_, a), x in zip(sampled, row)) for row in u]
        axes.append(_Axis(sampled[0][0], tuple(a.key for _, a in sampled), points,
                          {a.key: i for i, a in sampled}))

    def form(combo: dict[str, Any], where: str) -> dict:
        """The canonical study (and parameter values) of the base with ``combo`` set."""
        cfg = copy.deepcopy(base)
        for key, value in combo.items():
            set_key(cfg, key, value, path, where)
        cfg["study"] = f"{name}_0"
        try:
            canonical = canonical_study(cfg, base_path)
        except ConfigError as err:  # the base alone is valid: with no axis value, set is at fault
            raise ConfigError(path, where or "set", _reason(err)) from None
        try:
            params = load_params(params_spec, parse_study(canonical, base_path)) if spec.mode == "evaluate" else None
        except ConfigError as err:
            raise ConfigError(path, f"params ({where})" if where else "params", str(err)) from None
        return {"study": canonical, "params": params}

    base_form = form({}, "")
    groups = _validated_groups(axes, base_form, form)
    places = [[axes.index(ax) for ax in g.axes] for g in groups]
    cases: list[Case] = []
    for combo in itertools.product(*[range(len(a.values)) for a in axes]):
        case, label = base_form, dict[str, Any]()
        for ax, i in zip(axes, combo):
            label.update(zip(ax.keys, ax.values[i]))
        for g, at in zip(groups, places):
            case = _apply(case, g.changes[tuple(combo[j] for j in at)])
        canonical = dict(case["study"], study=f"{name}_{len(cases)}")
        cases.append(Case(id=len(cases), key=case_key(canonical, spec.mode, case["params"]), label=label,
                          config=canonical, params=case["params"]))
    if spec.mode == "optimise" and isinstance(spec.warm, WarmStarts):
        cases = _plan_waves(cases, spec.warm, base_form["study"], base_path, path)
    return SweepSpec(name=name, mode=spec.mode, params=spec.params, axes=tuple(k for a in axes for k in a.keys),
                     cases=tuple(cases), path=str(path), base=str(base_path))


def _plan_waves(cases: list[Case], warm: WarmStarts, base: dict, base_path: Path, path: Path) -> list[Case]:
    """The cases with their warm-start schedule (``warm`` of the sweep file):
    each case's wave (``wave_of``) and seeds (the ids
    of its ``warm.seeds`` nearest cases of earlier waves); a case of a later
    wave searches with ``warm.multistart``, which is part of its config (and
    key). The schedule follows from the file alone, never from timing, so a
    resumed sweep gives the table of an uninterrupted one."""
    cfg = copy.deepcopy(base)
    for key, value in warm.multistart.items():
        set_key(cfg, f"multistart.{key}", value, path, f"warm.multistart.{key}")
    try:  # the seeded search validated once, on the base: no other key changes what it may be
        seeded = canonical_study(cfg, base_path)["multistart"]
    except ConfigError as err:
        raise ConfigError(path, "warm.multistart", _reason(err)) from None
    overrides = {k: seeded[k] for k in warm.multistart}
    seeds = _nearest_earlier([c.label for c in cases], warm.first, warm.wave, warm.seeds)
    planned = []
    for c in cases:
        wave = wave_of(c.id, warm.first, warm.wave)
        if wave:
            config = dict(c.config, multistart={**c.config["multistart"], **overrides})
            c = dataclasses.replace(c, config=config, key=case_key(config, "optimise", c.params), wave=wave,
                                    seeds=seeds[c.id])
        planned.append(c)
    return planned


def wave_of(i: int, first: int, wave: int) -> int:
    """The wave of case ``i`` (case order): 0 for the ``first`` cases, then waves of ``wave``."""
    return 0 if i < first else 1 + (i - first) // wave


def wave_start(w: int, first: int, wave: int) -> int:
    """The first case of wave ``w`` (``wave_of``): as many cases as the waves before it hold."""
    return 0 if w == 0 else first + (w - 1) * wave


def _nearest_earlier(labels: list[dict[str, Any]], first: int, wave: int, n: int) -> list[tuple[int, ...]]:
    """For each case (by id), the ids of its ``n`` nearest cases of earlier
    waves (``wave_of``), nearest first (ties by id): the distance sums
    each numeric axis's difference scaled by the axis's range, squared, and
    1 for each other axis that differs. A NumPy pass over every earlier case
    keeps the few within a hair of the n-th nearest, which the distance then
    orders exactly (sorting every earlier case by the Python distance was
    10^8 evaluations at the case cap)."""
    keys = list(labels[0]) if labels else []
    numbers = {k: [lab[k] for lab in labels if _is_number(lab[k])] for k in keys}
    spans = {k: (max(v) - min(v)) or 1.0 for k, v in numbers.items() if v}

    def distance(a: dict, b: dict) -> float:
        return sum(((a[k] - b[k]) / spans[k]) ** 2 if k in spans and _is_number(a[k]) and _is_number(b[k])
                   else float(a[k] != b[k]) for k in keys)

    # each axis a column: its numbers over its range, or a code per distinct value (an axis mixing the two: none)
    columns: list[tuple[np.ndarray, float | None]] = []
    for k in keys:
        if len(numbers[k]) == len(labels):
            columns.append((np.array(numbers[k], dtype=float), spans[k]))
        elif not numbers[k]:
            distinct: list[Any] = []
            for lab in labels:
                if lab[k] not in distinct:
                    distinct.append(lab[k])
            columns.append((np.array([distinct.index(lab[k]) for lab in labels]), None))
    by_columns = len(columns) == len(keys)
    out: list[tuple[int, ...]] = []
    for i, lab in enumerate(labels):
        earlier = wave_start(wave_of(i, first, wave), first, wave)  # the cases of the waves before i's
        candidates: list[int] = list(range(earlier))
        if by_columns and earlier > n:
            approx = np.zeros(earlier)
            for col, span in columns:
                approx += ((col[:earlier] - col[i]) / span) ** 2 if span is not None else col[:earlier] != col[i]
            cut = np.partition(approx, n - 1)[n - 1]
            # x·x here, pow(x, 2) in the distance: they differ by an ulp at most, per axis
            candidates = np.flatnonzero(approx <= cut * (1 + 1e-9) + 1e-300).tolist()
        out.append(tuple(sorted(candidates, key=lambda j: (distance(lab, labels[j]), j))[:n]))
    return out


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


class _Axis:
    """One axis of cases: its keys (several for the joint axis of sampled
    ranges), its values (one tuple per case, a value per key) and the index
    in the sweep file's ``axes`` of each key, for messages."""

    def __init__(self, index: int, keys: tuple[str, ...], values: list[tuple], indices: dict | None = None):
        self.keys, self.values = keys, values
        self.indices = indices or {k: index for k in keys}

    def where(self, i: int) -> str:
        return " with ".join(f"axes[{self.indices[k]}] {k} = {v!r}"[:80] for k, v in zip(self.keys, self.values[i]))


class _Group:
    """Axes validated together over the product of their values; ``changes``
    maps each combination (value indices, in the order of ``axes``) to what it
    changes in the base's form."""

    def __init__(self, axes: list[_Axis], base_form: dict, form) -> None:
        self.axes, self.changes = axes, {}
        for combo in itertools.product(*[range(len(a.values)) for a in axes]):
            values = {k: v for a, i in zip(axes, combo) for k, v in zip(a.keys, a.values[i])}
            where = " with ".join(a.where(i) for a, i in zip(axes, combo))
            self.changes[combo] = _diff(base_form, form(values, where))
        self.touched = {p for ops in self.changes.values() for p, _ in ops}

    def meets(self, other: "_Group") -> bool:
        """Some entry of the form (or one inside it) is changed by both."""
        return any(p[:len(q)] == q or q[:len(p)] == p for p in self.touched for q in other.touched)


def _topics(key: str) -> set[str]:
    """What the checks of a study read when ``key`` changes: a parameter
    (its bounds, fixed value, reference value), the frequency grid and the
    bands inside it, the rod (Ar, Ap and the rod-area limit), or ``*`` (the
    model, its variant and the vehicle decide every other check)."""
    parts = key.split(".")
    head, name = parts[0], parts[1] if len(parts) > 1 else None
    if head in ("model", "variant", "vehicle"):
        return {"*"}
    if head in ("tuned", "fixed") or (head == "reference" and name == "optimum"):
        param = name if head != "reference" else (parts[2] if len(parts) > 2 else None)
        if param is None:
            return {"param:*", "rod"}
        return {f"param:{param}"} | ({"rod"} if param in ("Ar", "Ap") else set())
    if head == "reference" and name is None:
        return {"param:*", "rod", "reference"}
    if head == "multistart" and name in (None, "initial_points"):
        return {"param:*", "multistart"}  # initial points name and are clipped to every tuned bound
    topics = set()
    if head in ("grid", "objective") or (head == "constraints" and name in (None, "travel_ratio", "harshness")):
        topics.add("frequency")  # the bands lie inside the grid
    if head == "constraints" and name in (None, "rod_area"):
        topics.add("rod")
    return topics or {head}


def _interact(a: _Axis, b: _Axis) -> bool:
    """Two axes are validated together when the checks of one read what the other sets."""
    ta = set().union(*map(_topics, a.keys))
    tb = set().union(*map(_topics, b.keys))
    if "*" in ta or "*" in tb or ta & tb:
        return True
    return any(t.startswith("param:") for t in ta) and "param:*" in tb or \
        any(t.startswith("param:") for t in tb) and "param:*" in ta


def _validated_groups(axes: list[_Axis], base_form: dict, form) -> list[_Group]:
    """The axes in groups that do not interact, each validated over its own
    product (ConfigError on the first bad combination); groups whose changes
    meet in the form are merged and validated again together."""
    parts: list[list[_Axis]] = []
    for ax in axes:  # the connected sets of interacting axes
        joined = [p for p in parts if any(_interact(ax, b) for b in p)]
        parts = [p for p in parts if p not in joined] + [[b for p in joined for b in p] + [ax]]
    groups = [_Group(sorted(p, key=axes.index), base_form, form) for p in parts]
    while True:
        pair = next(((g, h) for i, g in enumerate(groups) for h in groups[i + 1:] if g.meets(h)), None)
        if pair is None:
            return groups
        groups = [g for g in groups if g not in pair] + [_Group(sorted(pair[0].axes + pair[1].axes, key=axes.index),
                                                                base_form, form)]


_GONE = object()  # an entry the changed form does not have


def _diff(a: dict, b: dict, at: tuple = ()) -> list[tuple[tuple, Any]]:
    """The entries of form ``b`` that differ from ``a``: (path, value or _GONE)."""
    out = []
    for k in sorted(a.keys() | b.keys(), key=str):
        x, y = a.get(k, _GONE), b.get(k, _GONE)
        if isinstance(y, dict) and (isinstance(x, dict) or (x is _GONE and y)):
            # a section the base lacks is entered too: two axes adding fixed.m2 and fixed.k2r do not meet
            out += _diff(x if isinstance(x, dict) else {}, y, at + (k,))
        elif type(x) is not type(y) or x != y:
            out.append((at + (k,), y))
    return out


def _apply(form: dict, changes: list[tuple[tuple, Any]]) -> dict:
    """``form`` with ``changes`` made, copying only the mappings on their paths (the rest is shared)."""
    form = dict(form)
    for path, value in changes:
        node = form
        for k in path[:-1]:
            node[k] = node = dict(node.get(k, {}))
        if value is _GONE:
            del node[path[-1]]
        else:
            node[path[-1]] = value
    return form


def _reason(err: ConfigError) -> str:
    """An error's message without its file (the sweep file is named instead)."""
    text = str(err)
    return text[len(err.path) + 2:] if text.startswith(f"{err.path}: ") else text


