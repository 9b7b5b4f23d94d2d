"""Running a study into a results folder: the one path the command line and
the campaign scripts in ``studies/`` share."""

from __future__ import annotations

import sys
from pathlib import Path

from . import report, runner
from .multistart import StartRecord
from .output import CsvAppender, staged_folder, write_json
from .plots import write_plots
from .study import Study


def _progress(quiet: bool, total: int):
    done = [0]

    def show(r: StartRecord) -> None:
        done[0] += 1
        if not quiet:
            print(f"[{done[0]:>3}/{total}] start {r.index:>3}: {r.status:<28} objective {r.objective:.6g}"
                  f"  ({r.iterations} it, {r.time_s:.2f} s)", file=sys.stderr, flush=True)
    return show


def run_to_folder(study: Study, out: Path, params: dict[str, float] | None = None,
                  workers: int | None = None, starts: int | None = None, quiet: bool = True) -> dict:
    """Optimise the study (or evaluate ``params``) and write ``out`` atomically:
    result.json, starts.csv (appended as starts finish) and the plots."""
    with staged_folder(out) as stage:
        if params is None:
            csv = CsvAppender(stage / "starts.csv", report.starts_header([t.name for t in study.tuned]))
            show = _progress(quiet, starts or study.starts)
            try:
                outcome = runner.optimise(study, workers, starts=starts,
                                          on_record=lambda r: (csv.append(report.starts_row(r)), show(r)))
            finally:
                csv.close()
        else:
            outcome = runner.evaluate(study, params)
        result = report.result_dict(outcome)
        result["plots"] = write_plots(stage, study.name, outcome.verification, study.objective.band_hz,
                                      study.travel_limit, study.metrics())
        write_json(stage / "result.json", result)
    return result
