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


@dataclass(kw_only=True, frozen=True)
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
        return RootEquations(unknowns=tuple(unknowns), inputs=tuple(inputs), outputs=tuple(outputs), A=A, B=B, Cy=Cy, Dy=Dy)

    def transfers(self) -> tuple[Poly, dict[tuple[str, str], Poly]]:
        """Eliminate the unknowns: ``(M, {(y, x): N})`` with y/x = N(s)/M(s), M = det A."""
        n = len(self.unknowns)
        # the columns of A, then one column b of B per input: the minors of A are
        # shared by every input's bordered matrix [[A, b], [c, 0]]
        cols = ([[self.A[i][j] for i in range(n)] for j in range(n)]
                + [[self.B[i][k] for i in range(n)] for k in range(len(self.inputs))])
        mul = _Products()
        minors = _row_minors(cols, n, n, mul)
        M = minors.get(frozenset(range(n)), [])
        if not M:
            raise ValueError("det A(s) is identically zero: the equations do not determine the unknowns")
        numerators: dict[tuple[str, str], Poly] = {}
        for k, xname in enumerate(self.inputs):
            full = frozenset(range(n)) | {n + k}
            for iy, yname in enumerate(self.outputs):
                # det of bordered [[A, b],[c, 0]] by expansion along the last row
                det_b: Poly = []
                for j in range(n):
                    c, minor = self.Cy[iy][j], minors.get(full - {j})
                    if c and minor:
                        det_b = padd(det_b, mul(c, minor), (-1.0) ** (n + j))
                numerators[(yname, xname)] = padd(mul(self.Dy[iy][k], M), det_b, -1.0)
        return M, numerators


#: the most polynomial products an elimination (minors and numerators) may take (~0.3 ms each: about
#: 6 s): a chain of n unknowns, each equation coupling a few neighbours, takes
#: O(n²) (10, 20, 40 unknowns: 285, 1770, 12 340); a dense coupling takes
#: O(2^n) (10 unknowns: 17 386) and is refused from 11 on (docs/models.md,
#: "Size") instead of running for minutes
MAX_PRODUCTS = 20_000


class _Products:
    """``pmul``, counting the products of one elimination against :data:`MAX_PRODUCTS`."""

    def __init__(self):
        self.count = 0

    def __call__(self, a: Poly, b: Poly) -> Poly:
        self.count += 1
        if self.count > MAX_PRODUCTS:
            raise ValueError(f"the equations couple too many unknowns to eliminate in seconds (more than "
                             f"{MAX_PRODUCTS} polynomial products, a cap: see docs/models.md)")
        return pmul(a, b)


def _row_minors(cols: list[list[Poly]], n_rows: int, n_shared: int, mul: _Products) -> dict[frozenset, Poly]:
    """Determinants of the first |S| rows restricted to column sets S, the
    structurally nonzero ones only (an absent set is a zero minor). Columns
    from ``n_shared`` on are alternatives (one input's column each): a set
    holds at most one of them.

    Laplace expansion along the last used row, memoised over column subsets.
    Only a nonzero minor is extended by a column, so the work follows the
    structure: O(n) minors per row for banded equations (a chain of unknowns,
    polynomial in n), 2^n only for a dense coupling, capped by ``mul``
    (:data:`MAX_PRODUCTS`).
    """
    minors: dict[frozenset, Poly] = {frozenset(): [ca.SX(1)]}
    layer: list[frozenset] = [frozenset()]
    for r in range(n_rows):
        nxt: dict[frozenset, Poly] = {}
        tried: set[frozenset] = set()
        for S in layer:
            alternative = max(S, default=-1) >= n_shared
            for j, col in enumerate(cols):
                T = S | {j}
                if j in S or not col[r] or (alternative and j >= n_shared) or T in tried:
                    continue
                tried.add(T)
                acc: Poly = []
                for pos, jj in enumerate(sorted(T)):
                    entry, sub = cols[jj][r], minors.get(T - {jj})
                    if entry and sub:
                        acc = padd(acc, mul(entry, sub), (-1.0) ** (r + pos))
                if any(not is_zero(c) for c in acc):
                    nxt[T] = acc
        minors.update(nxt)
        layer = list(nxt)
    return minors
