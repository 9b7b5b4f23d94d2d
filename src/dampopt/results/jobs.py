"""Running a study into a results folder as it goes: starts.csv gains a row
as each start finishes, and the folder appears whole at the end (``Study.run``,
which the command line and the campaign scripts in ``studies/`` use)."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Callable

from . import plots, report
from .. import executors
from ..optimise import runner
from ..optimise.multistart import StartRecord
from ..study import Study
from .output import CsvAppender, staged_folder
from .postprocess import summarise
from .result import Result


def progress_printer(total: int) -> Callable[[StartRecord], None]:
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


#: processes that draw a run's plots
PAINTERS = 2


def run_to_folder(study: Study, out: Path, params: dict[str, float] | None = None,
                  workers: int | None = None, starts: int | None = None, quiet: bool = True,
                  start_method: str | None = None) -> Result:
    """Optimise the study (or evaluate ``params``) on ``workers`` processes
    started by ``start_method`` and write ``out`` atomically:
    result.json, starts.csv (appended as starts finish, then rewritten in
    start order) and the plots;
    refused (``TargetError``) if ``out`` holds anything dampopt did not write.
    The plots are drawn by ``PAINTERS`` painter processes started now, which
    import matplotlib while the search runs, then draw the plots side by side."""
    with staged_folder(out) as stage, executors.choose("local", PAINTERS) as painter:
        for _ in range(PAINTERS):
            painter.submit(plots.preload, None)
        if params is None:
            csv = CsvAppender(stage / "starts.csv", report.starts_header([t.name for t in study.tuned]))
            show = None if quiet else progress_printer(study.planned_starts(starts))
            try:
                outcome = runner.optimise(study, workers, starts=starts, start_method=start_method,
                                          on_record=lambda r: (csv.append(report.starts_row(r)), show and show(r)))
            finally:
                csv.close()
        else:
            outcome = runner.evaluate(study, params)
        result = summarise(outcome)
        # starts.csv was appended in the order starts finished; the folder's is in start order
        result.write(stage, painter=painter)
    return result
