"""The linear solver IPOPT factorizes its KKT systems with.

dampopt's NLPs have a few variables and one constraint row per frequency, so
IPOPT's augmented system is an arrowhead: each row's multiplier and slack
couple only to each other and to the variables. ``arrow_ldl.c``, compiled at
install into the plain shared library ``LIBRARY`` beside this module (by
``setup.py``'s ``build_ext``), factorizes it through the dense Schur complement
on the variables, behind the HSL MA27 interface that IPOPT loads from a
library at run time. Against MUMPS, IPOPT's general sparse solver, it takes
15–74 % off the multistarts measured, with the same optima
(``benchmarks/linear_solver.py``). Where the library was not built (no C
compiler at install), ``auto`` falls back to MUMPS with a ``DampoptWarning``
(once per process), and ``arrow`` is refused.
"""

from __future__ import annotations

import sys
from functools import cache
from pathlib import Path

import casadi

from ..errors import SolverUnavailable, warn_once

#: ``auto``: the arrowhead solver where built, else MUMPS
LINEAR_SOLVERS = ("auto", "arrow", "mumps")

#: the compiled arrowhead solver's file name, in the package directory
LIBRARY = "libdampopt_arrow" + {"win32": ".dll", "darwin": ".dylib"}.get(sys.platform, ".so")

#: the IPOPT versions whose MA27 calling sequence (IpMa27TSolverInterface) the
#: arrowhead solver was checked against, as stated in ``arrow_ldl.c``'s header;
#: tests/test_kkt.py fails on any other (another CasADi's IPOPT)
TESTED_IPOPT = ("3.14.11", "3.14.19")  # CasADi 3.6.7, 3.8.2
#: the CasADi releases whose IPOPT is one of TESTED_IPOPT (tests/test_kkt.py checks the pairing on the
#: installed one): on any other CasADi ``arrow`` is refused and ``auto`` uses MUMPS, saying why
TESTED_CASADI = {"3.6.7": "3.14.11", "3.8.2": "3.14.19"}

NOT_BUILT = "the arrowhead KKT solver was not built (no C compiler at install)"
#: the warning ``auto`` gives when it falls back for want of the library (the speed-up of
#: benchmarks/linear_solver.py, README)
FALLBACK_NOTICE = f"{NOT_BUILT}; IPOPT uses MUMPS, 1.2–3.8× slower"


class NotBuilt(SolverUnavailable):
    """``arrow`` asked for where the library was not built, or for an IPOPT it was not verified on."""


def _unverified() -> str | None:
    """Why the arrowhead solver may not be used with this CasADi's IPOPT, or None."""
    if casadi.__version__ in TESTED_CASADI:
        return None
    return (f"the arrowhead KKT solver was not verified with the IPOPT of CasADi {casadi.__version__} "
            f"(verified: CasADi {', '.join(TESTED_CASADI)})")


@cache
def library() -> str | None:
    """Path of the compiled arrowhead solver, or None where it was not built."""
    path = Path(__file__).with_name(LIBRARY)
    return str(path) if path.is_file() else None


def resolve(linear_solver: str = "auto") -> str:
    """``arrow`` or ``mumps`` for a choice in ``LINEAR_SOLVERS`` (``NotBuilt``
    for ``arrow`` without the library)."""
    if linear_solver not in LINEAR_SOLVERS:
        raise ValueError(f"linear solver {linear_solver!r}: expected one of {', '.join(LINEAR_SOLVERS)}")
    unverified = _unverified()
    if linear_solver == "auto":
        if library() and not unverified:
            return "arrow"
        warn_once(FALLBACK_NOTICE if not library() else f"{unverified}; IPOPT uses MUMPS")
        return "mumps"
    if linear_solver == "arrow" and not library():
        raise NotBuilt(f"{NOT_BUILT}: reinstall dampopt where a C compiler is found, or use auto or mumps")
    if linear_solver == "arrow" and unverified:
        raise NotBuilt(f"{unverified}: use auto or mumps")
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
