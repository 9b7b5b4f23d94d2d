"""Root equations of a lumped model, and their elimination to rational transfers.

A model states its root equations the way the thesis does (Eqs. 4.1–4.3,
4.20–4.24): linear in the unknowns, polynomial in the Laplace variable s,

    A(s)·u = B(s)·x,        y = Cy(s)·u + Dy(s)·x,

with inputs x = (x1, x2), the absolute displacements of the piston/body side
and the cylinder/wheel side. They are eliminated **once**, symbolically, when a
study is built: every transfer y/x_i becomes N(s)/M(s) with M = det A and
polynomial coefficients that are CasADi expressions of the parameters
(Cramer's rule on the bordered matrix, ``c·A⁻¹·b = −det[[A, b], [c, 0]]/det A``).
Evaluating them at s = jω is a few Horner steps per frequency, instead of a
complex linear solve per frequency (~60× slower, see the model-facts note).

The same coefficient matrices give the time-domain descriptor form
``A2·ü + A1·u̇ + A0·u = B0·x + B1·ẋ + …`` for the dyno and road simulations.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import factorial
from typing import Mapping, Sequence

import casadi as ca

Poly = list  # coefficients [c0, c1, ...] of Σ c_k s^k, CasADi SX scalars; [] is zero

MAX_DEGREE = 6


def is_zero(e: ca.SX) -> bool:
    return e.is_zero() if isinstance(e, ca.SX) else e == 0


def poly_coeffs(expr: ca.SX, s: ca.SX) -> Poly:
    """Coefficients of ``expr`` as a polynomial in ``s`` (Taylor at s = 0)."""
    coeffs: Poly = []
    d = expr
    for k in range(MAX_DEGREE + 1):
        coeffs.append(ca.substitute(d, s, 0) / factorial(k))
        if not ca.depends_on(d, s):
            break
        d = ca.jacobian(d, s)
    else:
        raise ValueError(f"not a polynomial of degree <= {MAX_DEGREE} in s")
    while coeffs and is_zero(coeffs[-1]):
        coeffs.pop()
    return coeffs


def pmul(a: Poly, b: Poly) -> Poly:
    if not a or not b:
        return []
    out = [ca.SX(0)] * (len(a) + len(b) - 1)
    for i, ai in enumerate(a):
        for j, bj in enumerate(b):
            out[i + j] = out[i + j] + ai * bj
    return out


def padd(a: Poly, b: Poly, sign: float = 1.0) -> Poly:
    n = max(len(a), len(b))
    a = a + [ca.SX(0)] * (n - len(a))
    b = b + [ca.SX(0)] * (n - len(b))
    return [x + sign * y for x, y in zip(a, b)]


@dataclass(frozen=True)
class RootEquations:
    """Polynomial coefficient form of a model's root equations.

    ``A[i][j]``, ``B[i][k]``, ``Cy[y][j]`` and ``Dy[y][k]`` are polynomials in s
    (coefficient lists of SX expressions in the model parameters).
    """

    unknowns: tuple[str, ...]
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    A: tuple[tuple[Poly, ...], ...]
    B: tuple[tuple[Poly, ...], ...]
    Cy: tuple[tuple[Poly, ...], ...]
    Dy: tuple[tuple[Poly, ...], ...]

    @staticmethod
    def from_expressions(equations: Sequence[ca.SX], unknowns: Mapping[str, ca.SX],
                         inputs: Mapping[str, ca.SX], outputs: Mapping[str, ca.SX],
                         s: ca.SX) -> "RootEquations":
        """Read A, B, Cy, Dy off residual expressions ``lhs − rhs`` (each = 0).

        Linearity is checked: the Jacobian in (u, x) must not depend on (u, x).
        """
        if len(equations) != len(unknowns):
            raise ValueError(f"{len(equations)} equations for {len(unknowns)} unknowns: not square")
        u = ca.vertcat(*unknowns.values())
        x = ca.vertcat(*inputs.values())
        ux = ca.vertcat(u, x)

        def rows(exprs: Sequence[ca.SX]) -> tuple[tuple[tuple[Poly, ...], ...], tuple[tuple[Poly, ...], ...]]:
            J = ca.jacobian(ca.vertcat(*exprs), ux)
            if ca.depends_on(J, ux):
                raise ValueError("root equations are not linear in the unknowns and inputs")
            n_u = u.numel()
            left = tuple(tuple(poly_coeffs(J[i, j], s) for j in range(n_u)) for i in range(J.size1()))
            right = tuple(tuple(poly_coeffs(-J[i, n_u + k], s) for k in range(x.numel()))
                          for i in range(J.size1()))
            return left, right

        A, B = rows(list(equations))
        # outputs y = Cy·u + Dy·x: ``rows`` returns (Cy, −Dy) for them
        Cy, Dneg = rows(list(outputs.values()))
        Dy = tuple(tuple([-c for c in p] for p in row) for row in Dneg)
        return RootEquations(tuple(unknowns), tuple(inputs), tuple(outputs), A, B, Cy, Dy)

    def transfers(self) -> tuple[Poly, dict[tuple[str, str], Poly]]:
        """Eliminate the unknowns: ``(M, {(y, x): N})`` with y/x = N(s)/M(s), M = det A."""
        n = len(self.unknowns)
        numerators: dict[tuple[str, str], Poly] = {}
        M: Poly = []
        for k, xname in enumerate(self.inputs):
            cols = [[self.A[i][j] for i in range(n)] for j in range(n)] + [[self.B[i][k] for i in range(n)]]
            minors = _row_minors(cols, n)
            full = frozenset(range(n + 1))
            M = minors[frozenset(range(n))]
            for iy, yname in enumerate(self.outputs):
                # det of bordered [[A, b],[c, 0]] by expansion along the last row
                det_b: Poly = []
                for j in range(n):
                    c = self.Cy[iy][j]
                    if not c:
                        continue
                    sign = (-1.0) ** (n + j)
                    det_b = padd(det_b, pmul(c, minors[full - {j}]), sign)
                numerators[(yname, xname)] = padd(pmul(self.Dy[iy][k], M), det_b, -1.0)
        return M, numerators


def _row_minors(cols: list[list[Poly]], n_rows: int) -> dict[frozenset, Poly]:
    """Determinants of the first |S| rows restricted to every column set S.

    Laplace expansion along the last used row, memoised over column subsets
    (O(2^m·m) polynomial products for m columns; exploits structural zeros).
    """
    m = len(cols)
    minors: dict[frozenset, Poly] = {frozenset(): [ca.SX(1)]}
    layer = [frozenset()]
    for r in range(n_rows):
        nxt: dict[frozenset, Poly] = {}
        for S in layer:
            for j in range(m):
                if j in S:
                    continue
                T = S | {j}
                if T in nxt:
                    continue
                ordered = sorted(T)
                acc: Poly = []
                for pos, jj in enumerate(ordered):
                    entry = cols[jj][r]
                    sub = minors.get(T - {jj})
                    if not entry or not sub:
                        continue
                    acc = padd(acc, pmul(entry, sub), (-1.0) ** (r + pos))
                nxt[T] = acc
        minors.update(nxt)
        layer = list(nxt)
    return minors
