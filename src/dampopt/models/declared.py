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
import cmath
import difflib
import keyword
import math
from pathlib import Path
from typing import Any, Mapping

import casadi as ca

from .base import Model
from .parameters import VEHICLE, Parameter

#: the largest expression tree (nodes) and nesting depth a model file may hold
MAX_NODES, MAX_DEPTH = 2_000, 100
#: the largest numeric literal (and constant sub-expression) a model file may hold
MAX_LITERAL = 1e15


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
            raise ModelFileError(key, f"cannot parse {_clip(text)} ({err.msg})") from None
        except (RecursionError, MemoryError, ValueError):
            raise ModelFileError(key, f"cannot parse {_clip(text)} (nested too deeply)") from None
        self.text = text
        self._check(key, names)

    def _check(self, key: str, names: set[str]) -> None:
        """Only numbers, names and + − * / **, within the size caps; constant
        parts must evaluate to finite numbers (``10**400`` does not)."""
        stack, count = [(self.tree, 1)], 0
        while stack:  # iterative: a 1000-term chain must not exhaust Python's stack
            node, depth = stack.pop()
            count += 1
            if count > MAX_NODES or depth > MAX_DEPTH:
                raise ModelFileError(key, f"expression larger than {MAX_NODES} terms or nested deeper than "
                                     f"{MAX_DEPTH} (a cap, see docs/config.md)")
            if isinstance(node, ast.BinOp) and type(node.op) in self._OPS:
                stack += [(node.left, depth + 1), (node.right, depth + 1)]
            elif isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
                stack.append((node.operand, depth + 1))
            elif isinstance(node, ast.Name):
                if node.id not in names:
                    close = difflib.get_close_matches(node.id, sorted(names), n=1)
                    hint = f" (did you mean {close[0]!r}?)" if close else ""
                    raise ModelFileError(key, f"unknown name {node.id!r} in {_clip(self.text)}{hint}")
            elif not (isinstance(node, ast.Constant) and isinstance(node.value, (int, float))
                      and not isinstance(node.value, bool)):
                raise ModelFileError(key, f"only numbers, names and + - * / ** are allowed in {_clip(self.text)}")
        # the largest constant sub-expressions, found bottom-up, must be finite and bounded
        order = [n for n in ast.walk(self.tree) if isinstance(n, (ast.BinOp, ast.UnaryOp, ast.Constant, ast.Name))]
        named: dict[int, bool] = {}
        for node in reversed(order):  # children before parents
            kids = [c for c in ast.iter_child_nodes(node) if id(c) in named]
            named[id(node)] = isinstance(node, ast.Name) or any(named[id(c)] for c in kids)
        roots: list[ast.AST] = [self.tree] if not named[id(self.tree)] else []
        roots += [c for n in order if named[id(n)] for c in ast.iter_child_nodes(n)
                  if id(c) in named and not named[id(c)]]
        for c in roots:
            try:
                value = self._eval(c, {})
            except (OverflowError, ZeroDivisionError):
                value = math.inf
            if isinstance(value, complex):  # (-8)**(1/3): Python's power of a negative number
                raise ModelFileError(key, f"the constant {_clip(ast.unparse(c))} in {_clip(self.text)} is not "
                                     "a real number")
            if not (math.isfinite(value) and abs(value) <= MAX_LITERAL):
                raise ModelFileError(key, f"the constant {_clip(ast.unparse(c))} in {_clip(self.text)} is not "
                                     f"a finite number of magnitude <= {MAX_LITERAL:g}")

    def _eval(self, node: ast.AST, env: Mapping[str, Any]) -> Any:
        if isinstance(node, ast.BinOp):
            return self._OPS[type(node.op)](self._eval(node.left, env), self._eval(node.right, env))
        if isinstance(node, ast.UnaryOp):
            v = self._eval(node.operand, env)
            return -v if isinstance(node.op, ast.USub) else v
        if isinstance(node, ast.Name):
            return env[node.id]
        return float(node.value)  # type: ignore[attr-defined]

    def __call__(self, env: Mapping[str, Any]) -> Any:
        return self._eval(self.tree, env)


def _clip(text: str) -> str:
    return repr(text) if len(text) <= 60 else repr(text[:57] + "...")


def _residual(text: Any, key: str, names: set[str]) -> tuple[Expression, Expression | None]:
    if isinstance(text, str) and text.count("=") == 1:
        lhs, rhs = text.split("=")
        return Expression(lhs, key, names), Expression(rhs, key, names)
    return Expression(text, key, names), None


def _parameter(name: str, spec: Any, key: str) -> Parameter:
    q = Parameter(name=name, unit=spec.unit, default=spec.default, description=spec.description or name, sign=spec.sign)
    why = q.check(q.default)
    if why:
        raise ModelFileError(f"{key}.default", why)
    return q


#: names an expression gives another meaning: s the Laplace variable, x1 and x2
#: the inputs, w the angular frequency ω (rad/s) the responses are built in
RESERVED = frozenset({"s", "x1", "x2", "w"})


def _own_name(name: str, key: str) -> None:
    """Refuse a declared name that an expression could not mean: a reserved
    symbol (:data:`RESERVED`) or a Python keyword (``lambda`` does not parse)."""
    if name in RESERVED:
        raise ModelFileError(key, f"{name!r} is reserved ({', '.join(sorted(RESERVED))}: the Laplace variable, "
                             "the inputs, the angular frequency); use another name")
    if keyword.iskeyword(name):
        raise ModelFileError(key, f"{name!r} is a Python keyword, which an expression cannot name; use another name")


#: where the equations are probed for a division by zero: a generic complex s
_PROBE_S = 0.37 + 1.91j


def _probe(expressions: list[tuple[str, Expression | None]], params: tuple[Parameter, ...],
           normalised: Parameter | None, unknowns: list[str]) -> None:
    """Evaluate every expression (by its key: ``equations[2]``, ``outputs.XL``)
    at the defaults (unknowns and inputs 1, a generic s): a division by zero, an
    overflow or a complex power there names the expression. CasADi would fold
    ``XL/(Ap - Ap)`` to a constant and carry on."""
    env: dict[str, complex] = {q.name: q.default for q in VEHICLE + params} | {u: 1.0 for u in unknowns}
    env |= {"s": _PROBE_S, "x1": 1.0, "x2": 1.0} | ({normalised.name: 1.0} if normalised else {})
    real = {k: v for k, v in env.items() if k != "s"}
    for key, e in expressions:
        if e is None:
            continue
        try:
            value = e(env if key.startswith(("equations", "outputs")) else real)
        except ZeroDivisionError:
            raise ModelFileError(key, f"{_clip(e.text)} divides by zero at the defaults") from None
        except OverflowError:
            raise ModelFileError(key, f"{_clip(e.text)} overflows at the defaults") from None
        if not cmath.isfinite(value):
            raise ModelFileError(key, f"{_clip(e.text)} is not finite at the defaults")
        if key.startswith("validity") and isinstance(value, complex):
            raise ModelFileError(key, f"{_clip(e.text)} is not a real number at the defaults")


def declared_model(spec: Any, path: str | Path) -> type[Model]:
    """Build a Model class from a model file validated by the schema
    (:class:`dampopt.config.schema.ModelFile`); raises ModelFileError."""
    params = tuple(_parameter(n, v, f"parameters.{n}") for n, v in spec.parameters.items())
    for q in params:
        _own_name(q.name, f"parameters.{q.name}")
        if q.name in {v.name for v in VEHICLE}:
            raise ModelFileError(f"parameters.{q.name}", f"{q.name} is a vehicle parameter (Table 3-2); use "
                                 "another name")
    normalised = None
    if spec.normalised != "none":
        ns = spec.normalised
        _own_name(ns.name, "normalised.name")
        if ns.name in spec.parameters:
            raise ModelFileError("normalised.name", f"{ns.name} is also a parameter: the normalised parameter is "
                                 "fixed by the quasi-static damping rule, not given")
        normalised = Parameter(name=ns.name, unit=ns.unit, default=0.0, description=ns.description or "fixed by the quasi-static damping rule",
                               sign="nonnegative")
    unknowns = spec.unknowns
    taken = {q.name for q in VEHICLE + params} | ({normalised.name} if normalised else set())
    for i, u in enumerate(unknowns):
        _own_name(u, f"unknowns[{i}]")
    if set(unknowns) & taken or len(set(unknowns)) != len(unknowns):
        raise ModelFileError("unknowns", "names must be distinct and differ from parameters")
    names = taken | set(unknowns) | {"s", "x1", "x2"}
    equations = spec.equations
    if len(equations) != len(unknowns):
        raise ModelFileError("equations", f"{len(equations)} equations for {len(unknowns)} unknowns: not square")
    eqs = [_residual(e, f"equations[{i}]", names) for i, e in enumerate(equations)]
    outputs = spec.outputs
    travel = spec.travel
    for i, t in enumerate(travel):
        if t not in outputs:
            raise ModelFileError(f"travel[{i}]", f"{t!r} is not an output (outputs: {', '.join(outputs)})")
    for f in ("F1", "F2"):
        if f not in outputs:
            raise ModelFileError(f"outputs.{f}", "missing (required): the port forces")
    outs = {k: Expression(v, f"outputs.{k}", names) for k, v in outputs.items()}
    validity = {k: Expression(v, f"validity.{k}", taken)
                for k, v in (spec.validity or {}).items()}
    _probe([(f"equations[{i}]", side) for i, eq in enumerate(eqs) for side in eq]
           + [(f"outputs.{k}", e) for k, e in outs.items()] + [(f"validity.{k}", e) for k, e in validity.items()],
           params, normalised, unknowns)

    def equations_(self, p, s):
        u = {n: ca.SX.sym(n) for n in unknowns}
        env = {**p, **u, "s": s, "x1": self.x1, "x2": self.x2}
        res = [lhs(env) - (rhs(env) if rhs is not None else 0.0) for lhs, rhs in eqs]
        return res, u, {k: e(env) for k, e in outs.items()}

    def validity_(self, p):
        return {k: e(p) for k, e in validity.items()}

    def reduce_(self):  # its class is made here, not importable: pickled as the spec it is made from
        return rebuilt, (spec, str(path), self.__getstate__())

    cls = type(f"Declared_{spec.name}", (Model,), {
        "__reduce__": reduce_,
        "name": spec.name, "title": spec.title or spec.name,
        "source": spec.source or f"declared in {path}", "parameters": params,
        "normalised": normalised, "travel_outputs": tuple(travel), "travel_reference": spec.travel_reference,
        "includes_spring": spec.includes_spring, "decoupler_layout": spec.decoupler_layout,
        "equations": equations_, "validity": validity_, "declared_in": str(path),
        "expect_passive": spec.expect_passive,
    })
    first = cls()
    try:
        first.root_equations()
    except ValueError as err:
        raise ModelFileError("equations", str(err)) from None
    # every instance (the model check's, the study's) shares the one elimination
    for name in ("symbols", "x1", "x2", "_eliminated"):
        setattr(cls, name, getattr(first, name))
    return cls


def rebuilt(spec: Any, path: str, state: dict) -> Model:
    """A declared model unpickled (in a worker started by spawn or
    forkserver): its class made again from its model file's ``spec``."""
    model = declared_model(spec, path)()
    model.__dict__.update(state)
    return model
