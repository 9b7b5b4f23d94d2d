"""Running a study into a results folder as it goes: starts.csv gains a row
as each start finishes, and the folder appears whole at the end (``Study.run``,
which the command line and the campaign scripts in ``studies/`` use)."""

from __future__ import annotations

from pathlib import Path
from typing import Callable

from . import plots, report
from .. import executors
from ..optimise import runner
from ..optimise.multistart import StartRecord
from ..study import StudySpec
from .output import CsvAppender, staged_folder
from .postprocess import summarise
from .result import Result, write_folder


def run_to_folder(study: StudySpec, out: Path, params: dict[str, float] | None = None,
                  workers: int | None = None, starts: int | None = None,
                  on_record: Callable[[StartRecord], None] | None = None,
                  start_method: str | None = None, command: str | None = None) -> Result:
    """Optimise the study (or evaluate ``params``) on ``workers`` processes
    started by ``start_method`` and write ``out`` atomically:
    result.json, starts.csv (appended as starts finish, then rewritten in
    start order) and the plots, its manifest recording ``command``;
    ``on_record`` is told each finished start (progress);
    refused (``TargetError``) if ``out`` holds anything dampopt did not write.
    The plots are drawn by a painter process started now, which imports
    matplotlib while the search runs, then forks ``plots.PAINTERS`` processes
    that draw them side by side (``plots.write_all``)."""
    with staged_folder(out, command) as stage, executors.choose("local", 1) as painter:
        painter.submit(plots.preload, None)
        if params is None:
            csv = CsvAppender(stage / "starts.csv", report.starts_header([t.name for t in study.tuned]))

            def record(r: StartRecord) -> None:
                csv.append(report.starts_row(r))
                if on_record:
                    on_record(r)

            try:
                outcome = runner.optimise(study, workers, starts=starts, start_method=start_method, on_record=record)
            finally:
                csv.close()
        else:
            outcome = runner.evaluate(study, params)
        result = summarise(outcome)
        # starts.csv was appended in the order starts finished; the folder's is in start order
        write_folder(result, stage, painter=painter)
    return result
