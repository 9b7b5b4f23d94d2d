"""The linear solver IPOPT factorizes its KKT systems with.

dampopt's NLPs have a few variables and one constraint row per frequency, so
IPOPT's augmented system is an arrowhead: each row's multiplier and slack
couple only to each other and to the variables. ``arrow_ldl.c`` (compiled with
the package as ``dampopt._arrow_ldl``) factorizes it through the dense
Schur complement on the variables, behind the HSL MA27 interface that IPOPT
loads from a library at run time. Against MUMPS, IPOPT's general sparse
solver, it takes 15–74 % off the multistarts measured, with the same optima
(``benchmarks/linear_solver.py``). Where the library was not built (no C
compiler at install), IPOPT uses MUMPS.
"""

from __future__ import annotations

import importlib.util
from functools import cache

#: ``auto``: the arrowhead solver where built, else MUMPS
LINEAR_SOLVERS = ("auto", "arrow", "mumps")


@cache
def library() -> str | None:
    """Path of the compiled arrowhead solver, or None where it was not built."""
    spec = importlib.util.find_spec("dampopt._arrow_ldl")
    return spec.origin if spec and spec.origin else None


def resolve(linear_solver: str = "auto") -> str:
    """``arrow`` or ``mumps`` for a choice in ``LINEAR_SOLVERS``."""
    if linear_solver not in LINEAR_SOLVERS:
        raise ValueError(f"linear solver {linear_solver!r}: expected one of {', '.join(LINEAR_SOLVERS)}")
    if linear_solver == "auto":
        return "arrow" if library() else "mumps"
    if linear_solver == "arrow" and not library():
        raise RuntimeError("the arrowhead KKT solver (dampopt._arrow_ldl) was not built; "
                           "reinstall dampopt with a C compiler, or use mumps")
    return linear_solver


def ipopt_options(linear_solver: str = "auto") -> dict:
    """nlpsol options selecting the linear solver.

    MUMPS' scaling (MC64 permuting scaling and its own) is switched off: on
    these small, dense KKT systems it costs ~20 % of a solve and changes
    neither the optima nor the share of starts reaching them. The arrowhead
    solver pivots symmetrically (Bunch–Kaufman) and needs no scaling; IPOPT's
    MC19 scaling, its default with MA27, is an HSL routine it does not have."""
    if resolve(linear_solver) == "arrow":
        return {"ipopt.linear_solver": "ma27", "ipopt.hsllib": library(), "ipopt.linear_system_scaling": "none"}
    return {"ipopt.linear_solver": "mumps", "ipopt.mumps_permuting_scaling": 0, "ipopt.mumps_scaling": 0}
