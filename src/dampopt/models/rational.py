"""Rational functions of s with CasADi coefficients, for the NLP's rows.

A transfer evaluated at s = jω by complex arithmetic (``cplx.C``) repeats its
divisions and products at every frequency, and the exact Hessian of an NLP
with a row per frequency pays for each of them again. Built instead with s
as a polynomial variable, the same expression becomes N(s)/D(s): coefficient
lists that are functions of the parameters only, computed once per
evaluation. Each frequency then costs two constant dot products per
polynomial, Re and Im of Σ c_k (jω)^k, and one quotient of squared moduli.
For Model A's NLP that takes the exact Hessian of the Lagrangian from 88 k to
37 k CasADi instructions, and an IPOPT iteration from 0.61 to 0.50 ms.

``Rational`` has ``C``'s operators, so the models' closed forms and the
quarter car (``quarter_car.responses``) build either from the same code.
Denominators are kept as products of factors, by identity: sums over a
common denominator (the ports' det A) do not multiply it again, and dividing
by a quotient cancels the factors the two share (by identity: a factor hidden
inside an expanded product, as det A is inside the free quarter car's
determinant, stays, which is why that vehicle's rows are not built here; see
``StudyFunctions``). Re and Im are summed in the
monomial basis, as Horner's rule would: the moduli are never expanded as
polynomials in ω², which loses up to 8 digits to cancellation near a
lightly damped resonance.
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from .elimination import Poly, is_zero, padd, pmul

Factors = dict[int, tuple[Poly, int]]  # id(poly) → (poly, power)


class Rational:
    """``num(s) / Π den_i(s)^k_i``; coefficients are SX expressions or floats."""

    __slots__ = ("num", "den")

    def __init__(self, num: Poly, den: Factors | None = None):
        num = list(num)
        while num and is_zero(num[-1]):  # structural zeros (s·0, …) would only add degree
            num.pop()
        self.num = num
        self.den: Factors = den or {}

    @staticmethod
    def s() -> "Rational":
        """The Laplace variable."""
        return Rational([ca.SX(0), ca.SX(1)])

    @staticmethod
    def lift(z: "Rational | Any") -> "Rational":
        return z if isinstance(z, Rational) else Rational([ca.SX(z)])

    def _over(self, factors: Factors) -> Poly:
        """num × the factors of ``factors`` that this denominator lacks."""
        out = self.num
        for key, (poly, power) in factors.items():
            for _ in range(power - self.den.get(key, (poly, 0))[1]):
                out = pmul(out, poly)
        return out

    def __add__(self, other: "Rational | Any") -> "Rational":
        o = Rational.lift(other)
        lcm = dict(self.den)
        for key, (poly, power) in o.den.items():
            if power > lcm.get(key, (poly, 0))[1]:
                lcm[key] = (poly, power)
        return Rational(padd(self._over(lcm), o._over(lcm)), lcm)

    __radd__ = __add__

    def __neg__(self) -> "Rational":
        return Rational([-c for c in self.num], self.den)

    def __sub__(self, other: "Rational | Any") -> "Rational":
        return self + (-Rational.lift(other))

    def __rsub__(self, other: "Rational | Any") -> "Rational":
        return Rational.lift(other) - self

    def __mul__(self, other: "Rational | Any") -> "Rational":
        if not isinstance(other, Rational):  # a scalar
            return Rational([c * other for c in self.num], self.den)
        den = dict(self.den)
        for key, (poly, power) in other.den.items():
            den[key] = (poly, den.get(key, (poly, 0))[1] + power)
        return Rational(pmul(self.num, other.num), den)

    __rmul__ = __mul__

    def __truediv__(self, other: "Rational | Any") -> "Rational":
        if not isinstance(other, Rational):
            return Rational([c / other for c in self.num], self.den)
        den = dict(self.den)
        num = self.num
        for key, (poly, power) in other.den.items():  # they move up, cancelling what they meet
            have = den.get(key, (poly, 0))[1]
            cancel = min(have, power)
            if have - cancel:
                den[key] = (poly, have - cancel)
            else:
                den.pop(key, None)
            for _ in range(power - cancel):
                num = pmul(num, poly)
        key = id(other.num)
        den[key] = (other.num, den.get(key, (other.num, 0))[1] + 1)
        return Rational(num, den)

    def __rtruediv__(self, other: "Rational | Any") -> "Rational":
        return Rational.lift(other) / self

    def fraction(self) -> tuple[Poly, Poly]:
        """(numerator, expanded denominator) coefficient lists."""
        den: Poly = [ca.SX(1)]
        for poly, power in self.den.values():
            for _ in range(power):
                den = pmul(den, poly)
        return self.num, den


def _on_axis(coeffs: Poly, omega: np.ndarray | ca.SX) -> tuple[ca.SX, ca.SX]:
    """Re and Im of Σ c_k (jω)^k at every ω: constant matrices times the coefficients."""
    n = omega.numel() if isinstance(omega, ca.SX) else len(omega)  # an SX has no len()
    if not coeffs:
        zero = ca.SX.zeros(n)
        return zero, zero
    c = ca.vertcat(*coeffs)
    if isinstance(omega, ca.SX):  # frequencies as NLP parameters (the exchange's added points)
        powers = [ca.SX.ones(n)]
        for _ in range(1, len(coeffs)):
            powers.append(powers[-1] * omega)
        re = sum((((-1) ** (k // 2)) * powers[k] * c[k] for k in range(0, len(coeffs), 2)), ca.SX.zeros(n))
        im = sum((((-1) ** (k // 2)) * powers[k] * c[k] for k in range(1, len(coeffs), 2)), ca.SX.zeros(n))
        return re, im
    V = np.vander(np.asarray(omega, dtype=float), len(coeffs), increasing=True) * 1j ** np.arange(len(coeffs))
    return ca.mtimes(ca.DM(V.real), c), ca.mtimes(ca.DM(V.imag), c)


def abs2_on_axis(num: Poly, den: Poly, omega: np.ndarray | ca.SX) -> ca.SX:
    """|num(jω)/den(jω)|² at every ω (rad/s), as a column (``Rational.fraction``
    gives num and den)."""
    (nr, ni), (dr, di) = _on_axis(num, omega), _on_axis(den, omega)
    return (nr * nr + ni * ni) / (dr * dr + di * di)
