"""The model interface every absorber plugs into.

A model declares its parameters (with units, defaults and validity) and its
root equations. From those alone dampopt derives, without model-specific code:

* the port responses as CasADi expressions of (parameters, ω): the 2×2 port
  matrix Z and the decoupler-travel transfers, in one sign convention;
* the orifice resistance Rh fixed by the quasi-static rule (the model's
  low-frequency damping equals the baseline's b12), see ``normalise``;
* the time-domain descriptor form (``root_equations``' coefficient matrices).

A closed form (``closed_form``) is an optional fast path, checked against the
eliminated root equations in the tests.

Sign convention (one for every model). x1: absolute displacement of the body
side (piston rod), x2: of the wheel side (cylinder), both positive up, so the
compression is δ = x2 − x1. F1 is the force the absorber applies on the body
side (positive up), F2 the force it applies on the wheel side (positive down):
both resist compression. The port matrix is [F1; F2] = Z·[X1; X2]. For a
one-port absorber F1 = F2 = D(s)·δ, with D(s) the dynamic stiffness, so
Z = D·[[−1, 1], [−1, 1]]; the baseline shock is D = b12·s. With the chassis
grounded (x1 = 0, thesis Fig. 4-12) the absorber acts on the wheel as Z22.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import ClassVar, Mapping

import casadi as ca

from .cplx import C, horner
from .elimination import Poly, RootEquations
from .parameters import VEHICLE, Parameter

INPUTS = ("x1", "x2")


@dataclass(frozen=True)
class Ports:
    """Port responses at one complex frequency.

    ``Z[i][k]`` = F_{i+1}/X_{k+1}; ``T`` = (X_L/X1, X_L/X2) for each travel
    output X_L in turn (decoupler travel per unit input displacement); empty
    for models without a decoupler.
    """

    Z: tuple[tuple[C, C], tuple[C, C]]
    T: tuple[C, ...]

    def travels(self) -> list[tuple[C, C]]:
        """(X_L/X1, X_L/X2) for each travel output."""
        return [(self.T[i], self.T[i + 1]) for i in range(0, len(self.T), 2)]

    @staticmethod
    def one_port(D: C, travel: C | None = None) -> "Ports":
        """Ports of an absorber with F1 = F2 = D·δ and X_L = travel·δ."""
        return Ports(((-D, D), (-D, D)), () if travel is None else (-travel, travel))


class Model:
    """Base class of absorber models (see the module docstring for the contract)."""

    name: ClassVar[str]
    title: ClassVar[str]
    #: the thesis section, figure or equations a model implements
    source: ClassVar[str]
    #: the settable parameters and the normalised one (computed from the others by
    #: ``normalise``): the class's, or a variant's own (set by ``__init__``)
    parameters: tuple[Parameter, ...]
    normalised: Parameter | None = None
    #: names of the decoupler-travel outputs of the root equations (each one
    #: is constrained by a study's travel ratio)
    travel_outputs: ClassVar[tuple[str, ...]] = ()
    #: what the travel ratio is taken against: the stroke δ = x2 − x1, or the road xr
    travel_reference: ClassVar[str] = "stroke"
    #: the model's ports include the suspension spring k12 (then the quarter car
    #: does not add it again, and harshness compares with k12 + b12·s)
    includes_spring: ClassVar[bool] = False
    #: studies of this model bound harshness unless their config says otherwise
    harshness_by_default: ClassVar[bool] = False
    #: how the decoupler is built, for sizing: "radial" band, "vertical" plate, or None
    decoupler_layout: ClassVar[str | None] = None
    #: named variants of the equations (the first is the default)
    variants: ClassVar[tuple[str, ...]] = ()
    #: (residual row, unknown) of the orifice term Rh·s·Vh, for the nonlinear
    #: orifices of the time domain (Chapter 5); None: the model has no such term
    orifice_term: ClassVar[tuple[int, str] | None] = None
    #: the model is meant to be passive (a declared model may say it is not);
    #: checked when a model file is read
    expect_passive: ClassVar[bool] = True

    def __init__(self, variant: str | None = None):
        if variant is not None and variant not in self.variants:
            raise ValueError(f"{self.name} has no variant {variant!r}")
        self.variant = variant or (self.variants[0] if self.variants else None)

    def __getstate__(self) -> dict:
        """Pickled without the CasADi expressions it caches (``cached_property``:
        symbols, coefficients, …), which are rebuilt on first use where it is
        unpickled (a worker started by spawn or forkserver)."""
        return {k: v for k, v in self.__dict__.items() if not isinstance(getattr(type(self), k, None), cached_property)}

    # ----- what a model writes ---------------------------------------------------
    def equations(self, p: Mapping[str, ca.SX], s: ca.SX) -> tuple[
            list[ca.SX], dict[str, ca.SX], dict[str, ca.SX]]:
        """Root equations as residuals (each = 0), the unknown symbols and the
        outputs {"F1", "F2", *travel_outputs} as expressions of unknowns and
        inputs. Inputs are the SX symbols ``self.x1``, ``self.x2``.

        Unknowns should be displacements, volumes and pressures (not rates), so
        that the static problem A(0) is regular and the quasi-static limits
        exist."""
        raise NotImplementedError

    def closed_form(self, p: Mapping[str, ca.SX], s: C) -> Ports | None:
        """Optional fast path equal to the eliminated root equations."""
        return None

    def validity(self, p: Mapping[str, ca.SX]) -> dict[str, ca.SX]:
        """Expressions that must be ≥ 0 for a physically valid design."""
        return {}

    # ----- what dampopt derives --------------------------------------------------
    @property
    def all_parameters(self) -> tuple[Parameter, ...]:
        return self.parameters + ((self.normalised,) if self.normalised else ())

    @cached_property
    def symbols(self) -> dict[str, ca.SX]:
        """The symbol of every parameter the root equations are written in
        (``root_equations``' coefficients), vehicle parameters included: the
        baseline's b12 is also the absorber's."""
        return {q.name: ca.SX.sym(q.name) for q in VEHICLE + self.all_parameters}

    @cached_property
    def x1(self) -> ca.SX:
        return ca.SX.sym("x1")

    @cached_property
    def x2(self) -> ca.SX:
        return ca.SX.sym("x2")

    def root_equations(self) -> RootEquations:
        """Polynomial coefficient form in the symbolic parameters (``self.symbols``)."""
        return self._eliminated[0]

    @cached_property
    def _eliminated(self) -> tuple[RootEquations, ca.Function, list[tuple[str, str]], list[int]]:
        s = ca.SX.sym("s")
        residuals, unknowns, outputs = self.equations(self.symbols, s)
        eqs = RootEquations.from_expressions(residuals, unknowns, {"x1": self.x1, "x2": self.x2},
                                             outputs, s)
        M, N = eqs.transfers()
        keys = list(N)
        polys = [M] + [N[k] for k in keys]
        lengths = [len(q) for q in polys]
        flat = [c for q in polys for c in q]
        pvec = ca.vertcat(*self.symbols.values())
        coeffs = ca.Function(f"{self.name}_coeffs", [pvec], [ca.vertcat(*flat)])
        return eqs, coeffs, keys, lengths

    def transfer_polys(self, p: Mapping[str, ca.SX | float]) -> tuple[Poly, dict[tuple[str, str], Poly]]:
        """The eliminated transfers at parameters ``p``: ``(M, {(y, x): N})``, y/x = N(s)/M(s)."""
        _, coeffs, keys, lengths = self._eliminated
        flat = coeffs(ca.vertcat(*[p[name] for name in self.symbols]))
        polys, at = [], 0
        for n in lengths:
            polys.append([flat[at + i] for i in range(n)])
            at += n
        return polys[0], dict(zip(keys, polys[1:]))

    def eliminated_ports(self, p: Mapping[str, ca.SX], s: C) -> Ports:
        """Ports from the eliminated root equations (the generic path)."""
        M, N = self.transfer_polys(p)
        m = horner(M, s)
        h = {k: horner(v, s) / m for k, v in N.items()}
        Z = tuple(tuple(h[(f, x)] for x in INPUTS) for f in ("F1", "F2"))
        T = tuple(h[(y, x)] for y in self.travel_outputs for x in INPUTS)
        return Ports(Z, T)  # type: ignore[arg-type]

    def ports(self, p: Mapping[str, ca.SX], s: C) -> Ports:
        """Port responses at s; ``p`` must already hold the normalised parameter."""
        return self.closed_form(p, s) or self.eliminated_ports(p, s)

    def quasi_static_damping(self, p: Mapping[str, ca.SX | float]) -> ca.SX:
        """lim_{ω→0} Im Z22(jω)/ω = dZ22/ds at s = 0, from the transfer polynomials."""
        M, N = self.transfer_polys(p)
        n = N[("F2", "x2")] + [0.0, 0.0]
        m = M + [0.0, 0.0]
        return (n[1] * m[0] - n[0] * m[1]) / (m[0] * m[0])

    def static_stiffness(self, p: Mapping[str, ca.SX | float]) -> ca.SX:
        """Z22(0), the force per unit static compression the absorber adds to the
        wheel rate (N/m), from the transfer polynomials. The normalised
        parameter (a resistance) does not enter it, so it may be absent."""
        if self.normalised is not None and self.normalised.name not in p:
            p = {**p, self.normalised.name: ca.SX(0)}
        M, N = self.transfer_polys(p)
        return (N[("F2", "x2")] + [ca.SX(0)])[0] / M[0]

    def spring_for_static_stiffness(self, p: Mapping[str, ca.SX | float], target: ca.SX | float) -> ca.SX:
        """For a model whose ports include the coil spring: the k12 that makes
        Z22(0) = target. k12 enters A(0) in one place, so numerator and
        denominator of Z22(0) are affine in it, a + b·k and c + d·k, and
        (a + b·k)/(c + d·k) = target is solved exactly (slopes by CasADi's
        derivative, as in ``normalise``)."""
        k = ca.SX.sym("k12")
        M, N = self.transfer_polys({**p, "k12": k, **({} if self.normalised is None or self.normalised.name in p
                                                       else {self.normalised.name: ca.SX(0)})})
        num, den = (N[("F2", "x2")] + [ca.SX(0)])[0], M[0]
        a, c, b, d = ca.substitute([num, den, ca.jacobian(num, k), ca.jacobian(den, k)], [k], [ca.SX(0)])
        return (target * c - a) / (b - target * d)

    @cached_property
    def damping_rule_affine(self) -> bool:
        """Whether the quasi-static damping is affine in the normalised
        parameter, so that ``normalise`` solves the rule exactly (Rh in the
        s¹ terms alone: Models A–I, B, the external design). Where it is not
        (Rh in parallel with another resistance, as in the inertia-track
        example), the study holds the rule as an equality of its NLP, the
        normalised parameter one of its variables (``StudySpec.damping_rule``)."""
        if self.normalised is None:
            return True
        r = self.symbols[self.normalised.name]
        q = self.quasi_static_damping(self.symbols)
        return not ca.depends_on(ca.jacobian(q, r), r)

    def normalise(self, p: Mapping[str, ca.SX | float]) -> dict[str, ca.SX | float]:
        """Add the normalised parameter (Rh) so that the quasi-static damping is b12.

        The quasi-static damping is affine in Rh (Rh enters A(s) only in its
        s¹ term, so only the s¹ coefficients of the transfer depend on it):
        q(Rh) = q(0) + Rh·q'. The slope q' comes from CasADi's derivative, not a
        difference quotient, which would lose ~8 digits to cancellation.
        """
        if self.normalised is None:
            return dict(p)
        name = self.normalised.name
        r = ca.SX.sym(name)
        q = self.quasi_static_damping({**p, name: r})
        q0, slope = ca.substitute([q, ca.jacobian(q, r)], [r], [ca.SX(0)])
        return {**p, name: (p["b12"] - q0) / slope}
