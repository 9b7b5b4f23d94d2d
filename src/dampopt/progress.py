"""Progress as it goes: what the library reports to a caller's callback, and
the printers that show it on stderr.

Library code never prints: a long computation takes a ``progress`` (or
``on_record``) callable and tells it each step; the command line passes these
printers (none with ``--quiet``), as does an API call given ``progress=True``.
Notices that are not progress (a fallback, a missing compiler) are
``warnings`` (``dampopt.errors.DampoptWarning``), diagnostics go to
``logging.getLogger("dampopt")`` (docs/development.md, "Logging").
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from typing import TYPE_CHECKING, Callable

if TYPE_CHECKING:
    from .optimise.multistart import StartRecord


@dataclass(frozen=True, kw_only=True)
class SweepProgress:
    """A sweep's state after a case settled (or while it waits)."""

    #: cases done or failed, of ``total`` (distinct cases)
    settled: int
    total: int
    failed: int
    #: seconds left at this run's rate so far (None before its first case settles)
    eta_s: float | None
    #: cases of the current wave that other processes are computing, while this one waits for them
    waiting: int
    #: the last report of the run
    final: bool = False

    def line(self) -> str:
        line = f"[{self.settled}/{self.total}] cases, {self.failed} failed"
        if self.eta_s is not None:
            line += f", ETA {self.eta_s:.0f} s"
        if self.waiting:
            line += f", waiting for {self.waiting} cases other processes are computing"
        return line


def start_printer(total: int) -> Callable[[StartRecord], None]:
    """A progress line on stderr per finished start (``total``: the starts
    planned; tunnelling rounds come on top when a round finds a better design)."""
    done = [0]

    def show(r: StartRecord) -> None:
        done[0] += 1
        print(f"[{done[0]:>3}/{total}] {r.origin.value:<10} start {r.index:>3}: {r.status:<28} "
              f"objective {r.objective:.6g}  ({r.iterations} it, {r.time_s:.2f} s)", file=sys.stderr, flush=True)
    return show


def stage_printer(name: str) -> Callable[[str], None]:
    """A progress line on stderr per stage of a long computation (a characterisation's)."""
    return lambda stage: print(f"{name}: {stage}", file=sys.stderr, flush=True)


def sweep_printer() -> Callable[[SweepProgress], None]:
    """One sweep progress line on stderr, rewritten in place (``\\r``) when it
    changes, ended by a newline with the final report."""
    shown = [""]

    def show(p: SweepProgress) -> None:
        line = p.line()
        if line != shown[0]:
            print(f"\r{line}   ", end="", file=sys.stderr, flush=True)
            shown[0] = line
        if p.final:
            print(file=sys.stderr, flush=True)
    return show
