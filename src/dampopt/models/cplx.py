"""Complex arithmetic on CasADi expressions.

CasADi's SX/MX types are real, so a complex value is carried as a pair of real
expressions (re, im). Every model and the quarter car build their frequency
responses with this one class, so the arithmetic is written and tested once.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca


@dataclass(frozen=True)
class C:
    """A complex number ``re + j·im`` whose parts are CasADi expressions or floats."""

    re: Any
    im: Any = 0.0

    @staticmethod
    def lift(z: "C | Any") -> "C":
        return z if isinstance(z, C) else C(z, 0.0)

    def __add__(self, other: "C | Any") -> "C":
        o = C.lift(other)
        return C(self.re + o.re, self.im + o.im)

    __radd__ = __add__

    def __neg__(self) -> "C":
        return C(-self.re, -self.im)

    def __sub__(self, other: "C | Any") -> "C":
        return self + (-C.lift(other))

    def __rsub__(self, other: "C | Any") -> "C":
        return C.lift(other) - self

    def __mul__(self, other: "C | Any") -> "C":
        if not isinstance(other, C):  # real scalar: two products, not four
            return C(self.re * other, self.im * other)
        return C(self.re * other.re - self.im * other.im,
                 self.re * other.im + self.im * other.re)

    __rmul__ = __mul__

    def __truediv__(self, other: "C | Any") -> "C":
        if not isinstance(other, C):
            return C(self.re / other, self.im / other)
        den = other.abs2()
        return C((self.re * other.re + self.im * other.im) / den,
                 (self.im * other.re - self.re * other.im) / den)

    def __rtruediv__(self, other: "C | Any") -> "C":
        return C.lift(other) / self

    def conj(self) -> "C":
        return C(self.re, -self.im)

    def abs2(self) -> Any:
        """|z|², smooth everywhere (what the NLP constrains)."""
        return self.re * self.re + self.im * self.im

    def abs(self) -> Any:
        return ca.sqrt(self.abs2())


def jw(omega: Any) -> C:
    """The Laplace variable on the imaginary axis, s = jω."""
    return C(0.0, omega)


def horner(coeffs: list[Any], s: Any) -> Any:
    """Evaluate the polynomial Σ coeffs[k]·s^k at complex s (coefficients real),
    or build it in any type with C's operators (``rational.Rational``)."""
    acc = s * 0.0
    for c in reversed(coeffs):
        acc = acc * s + c
    return acc
