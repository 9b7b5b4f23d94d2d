"""The one error root: every failure dampopt reports on purpose is a
:class:`DampoptError` of one kind, and each kind has its command-line exit
status (the README's table, "The command line"). ``str(err)`` is the one line shown.

| kind                | class                      | also a        | exit |
|---------------------|----------------------------|---------------|------|
| input               | :class:`InputError`        | ValueError    | 2    |
|  (a wrong type)     | :class:`InputTypeError`    | TypeError     | 2    |
| output folder       | :class:`OutputFolderError` |               | 2    |
| sweep store         | :class:`StoreError`        |               | 2    |
| solver unavailable  | :class:`SolverUnavailable` |               | 3    |
| cluster lost        | :class:`ClusterLost`       |               | 3    |
| worker lost         | :class:`WorkerLost`        |               | 3    |
| no feasible start   | :class:`NoFeasibleStart`   |               | 1    |
|  (a non-finite one) | :class:`NonFiniteDesign`   |               | 1    |

An interrupt stays ``KeyboardInterrupt`` (exit 130). A fallback that is not a
failure is a :class:`DampoptWarning` (``warnings``), not an error.
"""

from __future__ import annotations

import warnings

from pathlib import Path

#: the longest line an error shows (the CLI adds "dampopt: ")
MAX_MESSAGE = 280


def one_line(text: str) -> str:
    """``text`` on one line of bounded length, control characters shown escaped
    (an ANSI escape in a key is never sent raw to a terminal)."""
    text = " ".join(str(text).split())
    text = "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)
    return text if len(text) <= MAX_MESSAGE else text[:MAX_MESSAGE - 1] + "…"


class DampoptError(Exception):
    """A failure dampopt reports in one line; ``exit_code`` is the CLI's status."""

    exit_code = 1

    def __init__(self, message: str):
        super().__init__(one_line(message))


class InputError(DampoptError, ValueError):
    """Bad input: a config, model, sweep or params file, a command-line flag
    or an API argument. ``where`` is the file (or the API call), ``key`` the
    key or argument at fault."""

    exit_code = 2

    def __init__(self, where: str | Path, key: str, message: str):
        self.path, self.key = str(where), key
        super().__init__(f"{where}: {key}: {message}" if key else f"{where}: {message}")


class InputTypeError(InputError, TypeError):
    """Bad input of the wrong type (an API argument that is not a number, …)."""


def argument_error(call: str, argument: str, message: str, wrong_type: bool = False) -> InputError:
    """The one exception of an API call given a bad ``argument``:
    ``Study.optimise: workers: expected an integer >= 1, got -1``."""
    return (InputTypeError if wrong_type else InputError)(call, argument, message)


class OutputFolderError(DampoptError):
    """A results folder dampopt may not write: not its own, changed since it
    wrote it, unwritable, or the disk is full."""

    exit_code = 2

    def __init__(self, path: str | Path, message: str):
        self.path = str(path)
        super().__init__(f"{path}: {message}")


class StoreError(DampoptError):
    """A sweep store or listing that cannot be used (corrupt, foreign, old format)."""

    exit_code = 2

    def __init__(self, folder: str | Path, message: str):
        self.path = str(folder)
        super().__init__(f"{folder}: {message}")


class SolverUnavailable(DampoptError):
    """A solver asked for that this installation cannot give (e.g. the
    arrowhead KKT solver where it was not built or not verified)."""

    exit_code = 3


class ClusterLost(DampoptError):
    """The Dask scheduler a sweep ran on was lost mid-sweep: not bad input
    (the same command resumes once a scheduler is back), and, like a solver
    that is not there, something this run needed and did not have. Its
    finished cases are in the store."""

    exit_code = 3


class WorkerLost(DampoptError):
    """A local worker process of a multistart died (killed, or out of
    memory): like a lost cluster, something the run needed and did not have;
    nothing was written, and the same command runs again."""

    exit_code = 3


class NoFeasibleStart(DampoptError):
    """No start reached a feasible (or fair) design."""

    exit_code = 1


class NonFiniteDesign(NoFeasibleStart):
    """A design to verify whose responses or reported numbers are not finite:
    found by a search, no feasible design (exit 1); given by the user
    (``evaluate``), the caller raises it as bad input instead."""


class DampoptWarning(UserWarning):
    """A notice that is not an error: a slower fallback taken (MUMPS for the
    arrowhead KKT solver, CasADi's virtual machine for compiled functions).
    Issued through ``warnings`` once per process (``warn_once``; filter it as
    any warning); the command line shows it as one line ``dampopt: …``."""


_warned: set[str] = set()  # the DampoptWarnings issued in this process (inherited by forked workers)


def warn_once(message: str) -> None:
    """``message`` as a DampoptWarning, the first time in this process: the
    fallbacks it reports hold for the process. (Python's registries, even
    its ``once`` action, forget what they showed whenever any library
    changes the warnings filters, as those dampopt imports do.)"""
    if message not in _warned:
        _warned.add(message)
        warnings.warn(message, DampoptWarning, stacklevel=3)


__all__ = ["DampoptError", "InputError", "InputTypeError", "OutputFolderError", "StoreError",
           "SolverUnavailable", "ClusterLost", "WorkerLost", "NoFeasibleStart", "NonFiniteDesign", "DampoptWarning", "argument_error", "one_line",
           "warn_once"]
