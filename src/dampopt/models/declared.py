"""User-defined models, declared in YAML by their root equations.

A model file names its parameters (unit, default, validity), its unknowns,
its root equations as residuals ``expr`` or ``lhs = rhs`` (linear in the
unknowns, polynomial in ``s``; inputs ``x1``, ``x2``; the vehicle's m1, m2,
k12, b12, k2r may appear), the outputs ``F1``, ``F2`` and any travel outputs,
and the normalised parameter (an orifice resistance fixed by the
quasi-static damping rule) or ``normalised: none``, and optionally validity
expressions (≥ 0). dampopt parses
the expressions with a small arithmetic grammar (numbers, names, + − * / and
** or ^), eliminates the unknowns once like for any built-in model, and checks
the result before a study runs: square, solvable (det A(s) ≠ 0 and A(0)
regular at the defaults), and passive at sample parameter points.

    name: modelA_declared
    title: Model A declared in YAML
    parameters:
      Ap: {unit: m^2, default: 0.0023939}
      mL: {unit: kg, default: 0.5, sign: nonnegative}
    normalised: {name: Rh, unit: N·s/m^5}
    unknowns: [Vh, PT, PB, ...]
    equations:
      - Vh = (Ap - Ar)*(x2 - x1)
      - PB - PT = Rh*s*Vh
    outputs: {F1: Ap*PB - (Ap - Ar)*PT, F2: ..., XL: XL}
    travel: [XL]
    validity: {"Rh >= 0": Rh*(Ap - Ar)^2/b12}
"""

from __future__ import annotations

import ast
import difflib
from pathlib import Path
from typing import Any, Mapping

import casadi as ca
import numpy as np

from ..parameters import VEHICLE, Parameter
from ..passivity import worst_sample
from ..yamlio import load_yaml
from .base import Model

MODEL_KEYS = ("name", "title", "source", "parameters", "normalised", "unknowns", "equations", "outputs",
              "travel", "travel_reference", "includes_spring", "validity", "expect_passive", "decoupler_layout")
PARAM_KEYS = ("unit", "default", "description", "sign")


class ModelFileError(Exception):
    def __init__(self, key: str, message: str):
        self.key = key
        super().__init__(message)


class Expression:
    """An arithmetic expression over named symbols, parsed once."""

    _OPS = {ast.Add: lambda a, b: a + b, ast.Sub: lambda a, b: a - b, ast.Mult: lambda a, b: a * b,
            ast.Div: lambda a, b: a / b, ast.Pow: lambda a, b: a ** b}

    def __init__(self, text: Any, key: str, names: set[str]):
        if isinstance(text, (int, float)) and not isinstance(text, bool):
            text = repr(text)
        if not isinstance(text, str):
            raise ModelFileError(key, f"expected an expression, got {text!r}")
        try:
            self.tree = ast.parse(text.strip().replace("^", "**"), mode="eval").body
        except SyntaxError as err:
            raise ModelFileError(key, f"cannot parse {text!r} ({err.msg})") from None
        self.text = text
        self._check(self.tree, key, names)

    def _check(self, node: ast.AST, key: str, names: set[str]) -> None:
        if isinstance(node, ast.BinOp) and type(node.op) in self._OPS:
            self._check(node.left, key, names)
            self._check(node.right, key, names)
        elif isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
            self._check(node.operand, key, names)
        elif isinstance(node, ast.Name):
            if node.id not in names:
                close = difflib.get_close_matches(node.id, sorted(names), n=1)
                hint = f" (did you mean {close[0]!r}?)" if close else ""
                raise ModelFileError(key, f"unknown name {node.id!r} in {self.text!r}{hint}")
        elif not (isinstance(node, ast.Constant) and isinstance(node.value, (int, float))
                  and not isinstance(node.value, bool)):
            raise ModelFileError(key, f"only numbers, names and + - * / ** are allowed in {self.text!r}")

    def __call__(self, env: Mapping[str, Any]) -> Any:
        def ev(node: ast.AST) -> Any:
            if isinstance(node, ast.BinOp):
                return self._OPS[type(node.op)](ev(node.left), ev(node.right))
            if isinstance(node, ast.UnaryOp):
                v = ev(node.operand)
                return -v if isinstance(node.op, ast.USub) else v
            if isinstance(node, ast.Name):
                return env[node.id]
            return float(node.value)  # type: ignore[attr-defined]
        return ev(self.tree)


def _residual(text: Any, key: str, names: set[str]) -> tuple[Expression, Expression | None]:
    if isinstance(text, str) and text.count("=") == 1:
        lhs, rhs = text.split("=")
        return Expression(lhs, key, names), Expression(rhs, key, names)
    return Expression(text, key, names), None


def _mapping(value: Any, key: str, allowed: tuple[str, ...] | None = None) -> dict:
    if not isinstance(value, dict):
        raise ModelFileError(key, f"expected a mapping, got {value!r}")
    for k in value:
        if allowed is not None and k not in allowed:
            close = difflib.get_close_matches(str(k), allowed, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise ModelFileError(f"{key}.{k}" if key else str(k), f"unknown key{hint}")
    return value


def _parameter(name: str, spec: Any, key: str) -> Parameter:
    spec = _mapping(spec, key, PARAM_KEYS)
    for k in ("unit", "default"):
        if k not in spec:
            raise ModelFileError(f"{key}.{k}", "missing (required)")
    default = spec["default"]
    if isinstance(default, bool) or not isinstance(default, (int, float)):
        raise ModelFileError(f"{key}.default", f"expected a number, got {default!r}")
    sign = spec.get("sign", "positive")
    if sign not in ("positive", "nonnegative", "any"):
        raise ModelFileError(f"{key}.sign", f"expected positive, nonnegative or any, got {sign!r}")
    q = Parameter(name, str(spec["unit"]), float(default), str(spec.get("description", name)), sign)
    why = q.check(q.default)
    if why:
        raise ModelFileError(f"{key}.default", why)
    return q


def declared_model(raw: Any, path: str | Path) -> type[Model]:
    """Build a Model class from a parsed model file (raises ModelFileError)."""
    spec = _mapping(raw, "", MODEL_KEYS)
    for k in ("name", "parameters", "unknowns", "equations", "outputs"):
        if k not in spec:
            raise ModelFileError(k, "missing (required)")
    params = tuple(_parameter(str(n), v, f"parameters.{n}") for n, v in _mapping(spec["parameters"], "parameters").items())
    clash = {q.name for q in params} & {q.name for q in VEHICLE}
    if clash:
        raise ModelFileError("parameters", f"{sorted(clash)} are vehicle parameters (Table 3-2); use other names")
    if "normalised" not in spec:
        raise ModelFileError("normalised", "missing (required): name the parameter the quasi-static damping "
                             "rule fixes, e.g. {name: Rh, unit: N·s/m^5}, or write 'normalised: none' (the "
                             "results are then fair only if the model keeps b12 by itself)")
    normalised = None
    if spec["normalised"] != "none":
        ns = _mapping(spec["normalised"], "normalised", ("name", "unit", "description"))
        if "name" not in ns:
            raise ModelFileError("normalised.name", "missing (required)")
        normalised = Parameter(str(ns["name"]), str(ns.get("unit", "")), 0.0,
                               str(ns.get("description", "fixed by the quasi-static damping rule")), "nonnegative")
    unknowns = spec["unknowns"]
    if not isinstance(unknowns, list) or not unknowns or not all(isinstance(u, str) for u in unknowns):
        raise ModelFileError("unknowns", f"expected a list of names, got {unknowns!r}")
    taken = {q.name for q in VEHICLE + params} | ({normalised.name} if normalised else set()) | {"s", "x1", "x2"}
    if set(unknowns) & taken or len(set(unknowns)) != len(unknowns):
        raise ModelFileError("unknowns", "names must be distinct and differ from parameters, s, x1, x2")
    names = taken | set(unknowns)
    equations = spec["equations"]
    if not isinstance(equations, list):
        raise ModelFileError("equations", "expected a list of residuals or 'lhs = rhs' relations")
    if len(equations) != len(unknowns):
        raise ModelFileError("equations", f"{len(equations)} equations for {len(unknowns)} unknowns: not square")
    eqs = [_residual(e, f"equations[{i}]", names) for i, e in enumerate(equations)]
    outputs = _mapping(spec["outputs"], "outputs")
    travel = spec.get("travel", [])
    if not isinstance(travel, list) or not all(t in outputs for t in travel):
        raise ModelFileError("travel", f"expected a list of output names, got {travel!r}")
    for f in ("F1", "F2"):
        if f not in outputs:
            raise ModelFileError(f"outputs.{f}", "missing (required): the port forces")
    outs = {str(k): Expression(v, f"outputs.{k}", names) for k, v in outputs.items()}
    validity = {str(k): Expression(v, f"validity.{k}", names - set(unknowns) - {"s", "x1", "x2"})
                for k, v in _mapping(spec.get("validity") or {}, "validity").items()}
    reference = spec.get("travel_reference", "stroke")
    if reference not in ("stroke", "road"):
        raise ModelFileError("travel_reference", f"expected stroke or road, got {reference!r}")

    def equations_(self, p, s):
        u = {n: ca.SX.sym(n) for n in unknowns}
        env = {**p, **u, "s": s, "x1": self.x1, "x2": self.x2}
        res = [lhs(env) - (rhs(env) if rhs is not None else 0.0) for lhs, rhs in eqs]
        return res, u, {k: e(env) for k, e in outs.items()}

    def validity_(self, p):
        return {k: e(p) for k, e in validity.items()}

    cls = type(f"Declared_{spec['name']}", (Model,), {
        "name": str(spec["name"]), "title": str(spec.get("title", spec["name"])),
        "source": str(spec.get("source", f"declared in {path}")), "parameters": params,
        "normalised": normalised, "travel_outputs": tuple(travel), "travel_reference": reference,
        "includes_spring": bool(spec.get("includes_spring", False)),
        "decoupler_layout": spec.get("decoupler_layout"),
        "equations": equations_, "validity": validity_, "declared_in": str(path),
        "expect_passive": bool(spec.get("expect_passive", True)),
    })
    check_model(cls())
    return cls


def check_model(model: Model, samples: int = 5, seed: int = 0) -> None:
    """Eliminate once and check: linear, solvable, regular at s = 0, passive at
    the defaults and at random points around them (×0.5…×2)."""
    try:
        model.root_equations()
    except ValueError as err:
        raise ModelFileError("equations", str(err)) from None
    rng = np.random.default_rng(seed)
    base = {q.name: q.default for q in VEHICLE + model.parameters}
    f = np.geomspace(0.01, 1000, 400)
    for k in range(samples):
        p = dict(base) if k == 0 else {n: v * (2.0 ** rng.uniform(-1, 1) if n in {q.name for q in model.parameters}
                                               else 1.0) for n, v in base.items()}
        trial = {**p, model.normalised.name: 1.0} if model.normalised else p
        M, _ = model._transfer_polys(trial)
        m0 = float(M[0]) if M else 0.0
        if not np.isfinite(m0) or m0 == 0.0:
            raise ModelFileError("equations", "the static problem A(0) is singular: write the unknowns as "
                                 "displacements, volumes and pressures, not rates")
        p = {n: float(v) for n, v in model.normalise(p).items()}
        Z, _ = model.numeric(p, f)
        if not np.all(np.isfinite(Z)):
            raise ModelFileError("equations", "the responses are not finite: det A(jω) vanishes")
        if getattr(model, "expect_passive", True):
            passive, worst_hz = worst_sample(Z, f)  # the test every result gets
            if not passive:
                raise ModelFileError("equations", f"not passive at {'the defaults' if k == 0 else 'a sample point'}: "
                                     f"delivers power at {worst_hz:.3g} Hz (set expect_passive: false "
                                     f"to study such a model anyway)")


def load_model_file(path: Path) -> type[Model]:
    try:
        raw = load_yaml(path.read_text())
    except FileNotFoundError:
        raise ModelFileError("", "no such model file") from None
    except Exception as err:  # yaml.YAMLError and its kin
        raise ModelFileError("", f"malformed YAML ({getattr(err, 'problem', err)})") from None
    return declared_model(raw, path)
