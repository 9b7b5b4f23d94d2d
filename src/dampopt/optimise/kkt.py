"""The linear solver IPOPT factorizes its KKT systems with.

dampopt's NLPs have a few variables and one constraint row per frequency, so
IPOPT's augmented system is an arrowhead: each row's multiplier and slack
couple only to each other and to the variables. ``arrow_ldl.c``, compiled at
install into the plain shared library ``LIBRARY`` beside this module (by
``setup.py``'s ``build_ext``), factorizes it through the dense Schur complement
on the variables, behind the HSL MA27 interface that IPOPT loads from a
library at run time. Against MUMPS, IPOPT's general sparse solver, it takes
15–74 % off the multistarts measured, with the same optima
(``benchmarks/linear_solver.py``).

It implements MA27's calling sequence as IPOPT's Ma27TSolverInterface uses
it, which changed within 3.14 (the last argument of MA27C, 3.14.14), so it is
used only on an IPOPT it was verified on (``TESTED_IPOPT``; the version is
read from the IPOPT library CasADi loads, ``ipopt_version``). Where the
library was not built (no C compiler at install), or on any other IPOPT,
``auto`` falls back to MUMPS with a ``DampoptWarning`` saying why (naming the
version), and ``arrow`` is refused (``NotBuilt``): a solver that misreads its
arguments fails silently or crashes IPOPT, so asking for it explicitly is
not enough (docs/development.md, "Version policy").
"""

from __future__ import annotations

import ctypes
import sys
from functools import cache
from pathlib import Path

import casadi

from ..errors import SolverUnavailable, warn_once

#: ``auto``: the arrowhead solver where built, else MUMPS
LINEAR_SOLVERS = ("auto", "arrow", "mumps")

#: the compiled arrowhead solver's file name, in the package directory
LIBRARY = "libdampopt_arrow" + (".dylib" if sys.platform == "darwin" else ".so")

#: the IPOPT versions whose MA27 calling sequence (IpMa27TSolverInterface) the
#: arrowhead solver was checked against, as stated in ``arrow_ldl.c``'s header
#: (those of CasADi 3.6.7 and 3.8.2); on any other ``auto`` uses MUMPS and
#: ``arrow`` is refused, and tests/test_kkt.py fails
TESTED_IPOPT = ("3.14.11", "3.14.19")

NOT_BUILT = "the arrowhead KKT solver was not built (no C compiler at install)"
#: the warning ``auto`` gives when it falls back for want of the library (the speed-up of
#: benchmarks/linear_solver.py, README)
FALLBACK_NOTICE = f"{NOT_BUILT}; IPOPT uses MUMPS, 1.2–3.8× slower"


class NotBuilt(SolverUnavailable):
    """``arrow`` asked for where the library was not built, or for an IPOPT it was not verified on."""


@cache
def ipopt_version() -> str | None:
    """The version of the IPOPT that CasADi loads (``GetIpoptVersion`` of
    IPOPT's C interface), or None where it cannot be read."""
    if not casadi.has_nlpsol("ipopt"):  # loads CasADi's IPOPT plugin, and with it the libipopt it links
        return None
    here = Path(casadi.__file__).parent
    # CasADi's wheels carry libipopt beside the plugin; elsewhere the one the plugin loaded, by its soname
    for name in [*map(str, sorted(here.glob("libipopt.*"))), "libipopt.so.3", "libipopt.3.dylib"]:
        try:
            get = ctypes.CDLL(name).GetIpoptVersion
        except (OSError, AttributeError):
            continue
        parts = [ctypes.c_int() for _ in range(3)]
        get(*map(ctypes.byref, parts))
        return ".".join(str(p.value) for p in parts)
    return None


def _unverified() -> str | None:
    """Why the arrowhead solver may not be used with the IPOPT CasADi loads, or None."""
    version = ipopt_version()
    if version in TESTED_IPOPT:
        return None
    return (f"the arrowhead KKT solver was not verified on IPOPT {version or '(its version could not be read)'} "
            f"(CasADi {casadi.__version__}; verified: IPOPT {', '.join(TESTED_IPOPT)})")  # type: ignore[attr-defined]  # casadi's stubs omit __version__


@cache
def library() -> str | None:
    """Path of the compiled arrowhead solver, or None where it was not built."""
    path = Path(__file__).with_name(LIBRARY)
    return str(path) if path.is_file() else None


def resolve(linear_solver: str = "auto") -> str:
    """``arrow`` or ``mumps`` for a choice in ``LINEAR_SOLVERS`` (``NotBuilt``
    for ``arrow`` without the library or on an IPOPT it was not verified on;
    ``auto`` there is ``mumps``, with a ``DampoptWarning``)."""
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
        path = library()
        _held(path)
        return {"ipopt.linear_solver": "ma27", "ipopt.hsllib": path, "ipopt.linear_system_scaling": "none"}
    return {"ipopt.linear_solver": "mumps", "ipopt.mumps_permuting_scaling": 0, "ipopt.mumps_scaling": 0}


@cache
def _held(path: str | None) -> ctypes.CDLL | None:
    """The arrowhead library opened once for the process and left open.
    IPOPT opens ``hsllib`` for a solve and closes it when the solve's
    application goes: unheld, the library was unmapped and mapped again 49
    times in a default Model A run, 0.3–0.5 ms each (docs/benchmarks.md);
    held, that is a reference count. None where it cannot be opened (IPOPT
    then says why)."""
    try:
        return ctypes.CDLL(path) if path else None
    except OSError:
        return None
