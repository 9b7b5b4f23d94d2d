"""``dampopt`` command line: a thin layer over the Python API (``dampopt.Study``).

Bad input ends with one line on stderr naming the file and key, exit status 2,
and nothing written. Results go to ``runs/<study>/`` (``_evaluate``,
``_characterise``, ``_sensitivity`` appended for those commands; a sweep to
``runs/sweeps/<sweep>/``, a front to ``runs/fronts/<study>_<metric>/``) or ``--out DIR``: ``runs/`` is ignored by git, so
trying the quick start leaves the committed ``results/`` (written by
``studies/regenerate_results.py``) as they are. A target dampopt did not
write, or changed since, is refused before any work.
"""

from __future__ import annotations

import argparse
import gc
import json
import logging
import math
import shlex
import sys
import warnings
from pathlib import Path
from typing import Any, Callable

from .api import Study
from .campaign.front import MAX_POINTS as MAX_FRONT_POINTS, METRICS as FRONT_METRICS, POINTS as FRONT_POINTS
from .config.errors import ConfigError
from .config.schema import MAX_CASES, MAX_STARTS
from .errors import DampoptError, DampoptWarning, InputError, NoFeasibleStart
from .executors import DEFAULT_START_METHOD, available_start_methods, check_address
from .optimise import kkt
from .optimise.multistart import default_workers
from .progress import stage_printer, start_printer, sweep_printer
from .results import output
from .results.analyses import Characterisation, SensitivityResult
from .results.result import Result

EXIT_BAD_INPUT = InputError.exit_code
EXIT_INTERRUPTED = 130
#: each command's default folder, runs/<study><suffix>, so evaluating never replaces a run's results
SUFFIX = {"run": "", "evaluate": "_evaluate", "characterise": "_characterise", "sensitivity": "_sensitivity"}


class _Parser(argparse.ArgumentParser):
    """argparse whose errors are one line (exit 2 through the one error root), not a usage block."""

    def error(self, message: str):
        raise InputError(self.prog, "", f"{message} (see {self.prog} --help)")


def _count(high: int):
    """An argparse type: an integer from 1 to ``high`` (the schema's cap), refused at parse time."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer from 1 to {high}, got {text!r}") from None
        if not 1 <= value <= high:
            raise argparse.ArgumentTypeError(f"expected an integer from 1 to {high}, got {value}")
        return value
    return parse


def _levels(text: str) -> tuple[float, ...]:
    """An argparse type: comma-separated finite numbers (their range is ``Study.front``'s to check)."""
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text!r}") from None
    if not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(f"expected finite numbers, got {text!r}")
    return values


def _front(args, command: str) -> int:
    """``dampopt front``: the folder and every argument checked (``Study.front``'s refusals in the
    command line's terms) before any work; the front saved whole at the end."""
    api = Study.from_yaml(args.config)
    _check_workers(args)
    out = output.check_target(args.out if args.out is not None
                              else output.RUNS / "fronts" / f"{api.name}_{args.metric}")

    def work():
        try:
            front = api.front(args.metric, levels=args.levels, points=args.points, workers=args.workers,
                              progress=None if args.quiet else stage_printer(api.name))
        except InputError as err:
            if err.path != "Study.front":
                raise
            flag = f"--{err.key.split('[')[0]}"
            raise InputError(args.config, flag, str(err).removeprefix(f"{err.path}: {err.key}: ")) from None
        front.save(out, command=command)
        return front
    return _computed(work, out, api.path)


def _computed(work: Callable[[], Any], out: Path, path: Path | str) -> int:
    """Run a command's work and print its summary; an interrupt leaves ``out``
    as it was (exit 130), no feasible start is named by the config ``path``."""
    try:
        done = work()
    except KeyboardInterrupt:
        print(f"dampopt: interrupted; {out} left as it was", file=sys.stderr)
        return EXIT_INTERRUPTED
    except NoFeasibleStart as err:
        raise type(err)(f"{path}: {err}") from None
    print(done.summary(str(out)))
    return 0


def _parser() -> argparse.ArgumentParser:
    ap = _Parser(prog="dampopt", description="Design optimisation of frequency-dependent "
                 "shock absorbers (Urbaniak 2006).")
    ap.add_argument("--version", action="version", version=f"dampopt {output.dampopt_version()}")
    sub = ap.add_subparsers(dest="command", required=True, parser_class=_Parser)

    def common(p: argparse.ArgumentParser, command: str) -> None:
        p.add_argument("config", help="study config (YAML), e.g. configs/modelA.yaml")
        p.add_argument("--out", metavar="DIR", help=f"results folder (default: runs/<study>{SUFFIX[command]}); "
                       "replaced only if empty, or dampopt wrote it and nothing in it changed since")
        p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")

    run = sub.add_parser("run", help="optimise a study: multistart IPOPT, dense-grid verification, plots")
    common(run, "run")
    run.add_argument("--linear-solver", choices=kkt.LINEAR_SOLVERS, default=None,
                     help="IPOPT's KKT solver, overriding the config's linear_solver: auto (the arrowhead "
                     "solver where it was built at install, else MUMPS), arrow or mumps; recorded in the results")
    run.add_argument("--workers", type=_count(MAX_STARTS), default=None, help=f"processes (default: all cores, {default_workers()}; "
                     "more needs --oversubscribe)")
    run.add_argument("--oversubscribe", action="store_true", help="allow more --workers than cores")
    run.add_argument("--starts", type=_count(MAX_STARTS), default=None, help="override multistart.starts")
    start_methods = available_start_methods()

    def start_method(p: argparse.ArgumentParser) -> None:
        p.add_argument("--start-method", choices=start_methods, default=None,
                       help=f"how worker processes start (default: {DEFAULT_START_METHOD}, the fastest; "
                       "forkserver or spawn in a process running threads of its own); the same results")
    start_method(run)
    ev = sub.add_parser("evaluate", help="verify given parameters without optimising")
    common(ev, "evaluate")
    ev.add_argument("--params", required=True, metavar="thesis|FILE.json",
                    help="'thesis' (the config's reference.optimum) or a JSON file of tuned values "
                         "(a flat mapping, or a result.json)")
    ch = sub.add_parser("characterise", help="dynamic stiffness, damping, travel and dynamometer F-v curves "
                        "(frequency and time domain) at given parameters")
    common(ch, "characterise")
    ch.add_argument("--params", default="thesis", metavar="thesis|FILE.json",
                    help="where to evaluate (default: thesis, the config's reference.optimum)")
    sw = sub.add_parser("sweep", help="run a sweep of cases (resumable, shareable): a base study and axes of "
                        "overrides; cases are keyed by content in DIR/sweep.db")
    sw.add_argument("config", help="sweep file (YAML), e.g. configs/sweeps/modelA_mass_travel.yaml")
    sw.add_argument("--out", metavar="DIR", help="results folder (default: runs/sweeps/<sweep>); "
                    "resumed only if it is a sweep folder dampopt wrote, else it must be empty or absent")
    sw.add_argument("--workers", type=_count(MAX_CASES), default=None, help="processes, one case each (default: all cores; "
                    "more needs --oversubscribe)")
    sw.add_argument("--oversubscribe", action="store_true", help="allow more --workers than cores")
    sw.add_argument("--quiet", action="store_true", help="no progress line on stderr")
    sw.add_argument("--no-retry", action="store_true", help="keep the stored failed cases as they are "
                    "(default: a rerun computes them again)")
    sw.add_argument("--executor", choices=("local", "dask"), default=None,
                    help="local process pool (default) or a Dask distributed cluster (the default with --scheduler)")
    sw.add_argument("--scheduler", metavar="ADDR", help="Dask scheduler address, e.g. tcp://127.0.0.1:8786; "
                    "the workers need dampopt installed, not the sweep's files")
    start_method(sw)
    fr = sub.add_parser("front", help="a trade-off front (epsilon-constraint): the objective against harshness, "
                        "travel_ratio, working_space or the decoupler mass mL, each point optimised and verified")
    fr.add_argument("config", help="study config (YAML), e.g. configs/modelB_relaxed.yaml")
    fr.add_argument("--metric", required=True, choices=tuple(FRONT_METRICS), help="the second metric of the front")
    fr.add_argument("--levels", type=_levels, default=None, metavar="L1,L2,...",
                    help="its levels in its unit (harshness: 1 + epsilon; mL: kg), comma-separated (default: "
                    "--points levels from the tight end, found by bisection, to the loose end)")
    fr.add_argument("--points", type=_count(MAX_FRONT_POINTS), default=None,
                    help=f"how many default levels (default {FRONT_POINTS}; not with --levels)")
    fr.add_argument("--out", metavar="DIR", help="results folder (default: runs/fronts/<study>_<metric>); "
                    "replaced only if empty, or dampopt wrote it and nothing in it changed since")
    fr.add_argument("--workers", type=_count(MAX_STARTS), default=None,
                    help="processes per optimisation (default: all cores; the same front)")
    fr.add_argument("--oversubscribe", action="store_true", help="allow more --workers than cores")
    fr.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    sc = sub.add_parser("schema", help="print the JSON Schema of an input file (for editors; see docs/config.md)")
    sc.add_argument("kind", nargs="?", default="study", choices=("study", "model", "sweep", "params", "related"),
                    help="which input (default: study)")
    rp = sub.add_parser("report", help="render a sweep folder to report.md with tables and plots")
    rp.add_argument("folder", help="a sweep results folder (with sweep.db)")
    se = sub.add_parser("sensitivity", help="%% change of F, F/s and XL per 1 %% change of each tuned parameter")
    common(se, "sensitivity")
    se.add_argument("--params", default="thesis", metavar="thesis|FILE.json",
                    help="where to evaluate (default: thesis, the config's reference.optimum)")
    return ap


def _check_workers(args) -> None:
    """--workers: at most the cores unless --oversubscribe says so (its range is its argparse type's)."""
    if args.workers is None:
        return
    if args.workers > default_workers() and not args.oversubscribe:
        raise ConfigError("--workers", "", f"{args.workers} is more than the {default_workers()} cores here; "
                          "add --oversubscribe to run that many processes anyway")


def _sweep_commands(args, command: str) -> int:
    from .api import Sweep
    from .campaign.report import write_report
    from .campaign.store import check_report_folder

    if args.command == "report":
        check_report_folder(Path(args.folder))
        print(f"wrote {write_report(Path(args.folder))}")
        return 0
    sweep = Sweep.from_yaml(args.config)
    _check_workers(args)
    executor = _executor(args)
    out = Path(args.out) if args.out is not None else output.RUNS / "sweeps" / sweep.name
    try:  # the API's Sweep.run: the folder checked, then the scheduler reached, before anything is written
        summary = sweep.run(out, args.workers or default_workers(), executor, retry=not args.no_retry,
                            progress=None if args.quiet else sweep_printer(),
                            start_method=args.start_method, command=command).summary
    except InputError as err:
        # the scheduler's refusal in the command line's terms (--scheduler, --executor), as it was raised
        if err.path == "Sweep.run" and isinstance(err.__context__, ConfigError):
            raise err.__context__ from None
        raise
    except KeyboardInterrupt:
        print(f"dampopt: interrupted; finished cases are kept in {out}/sweep.db, rerun to resume",
              file=sys.stderr)
        return EXIT_INTERRUPTED
    assert summary is not None  # Sweep.run's results carry its summary
    total, failed = summary.total, summary.failed
    if failed and failed == total:
        why = " ".join(str(summary.first_error).split())[:150]
        print(f"dampopt: {sweep.name}: all {total} cases failed (first: {why}); see {out}/report.md",
              file=sys.stderr)
        return 1
    kept = f" ({failed} failed, kept: --no-retry)" if failed else ""
    if summary.nothing_to_compute:
        print(f"{sweep.name}: all {total} cases already in the store{kept}; nothing to compute; "
              f"report {out}/report.md")
    else:
        print(f"{sweep.name}: {total} cases in {out}/ ({summary.computed} computed now, {failed} failed); "
              f"report {out}/report.md")
    return 0


def _executor(args) -> str:
    """What ``Sweep.run`` takes as its executor, from --executor and --scheduler:
    "local", or the scheduler's address as distributed reads it (a malformed
    one refused naming --scheduler; no protocol is tcp, distributed's default)."""
    executor = args.executor or ("dask" if args.scheduler else "local")
    if executor == "dask" and not args.scheduler:
        raise ConfigError("--scheduler", "", "--executor dask needs the scheduler's address")
    if executor == "local" and args.scheduler:
        raise ConfigError("--scheduler", "", "a scheduler is for --executor dask, not the local pool")
    if executor == "local":
        return "local"
    check_address(args.scheduler)
    return args.scheduler if "://" in args.scheduler else f"tcp://{args.scheduler}"


def main(argv: list[str] | None = None) -> int:
    """The command line: every DampoptError is one line on stderr and its kind's
    exit status (docs/results.md), an interrupt exit 130. The library's log
    (logger ``dampopt``, INFO and up) and its ``DampoptWarning``s are shown on
    stderr as ``dampopt: …`` lines while it runs."""
    shown = logging.StreamHandler(sys.stderr)
    shown.setFormatter(logging.Formatter("dampopt: %(message)s"))
    log = logging.getLogger("dampopt")
    level = log.level
    log.addHandler(shown)
    log.setLevel(logging.INFO)
    try:
        with warnings.catch_warnings():
            warnings.showwarning = _show_warning
            return _main(argv)
    except DampoptError as err:
        print(f"dampopt: {err}", file=sys.stderr)
        return err.exit_code
    finally:
        log.removeHandler(shown)
        log.setLevel(level)


def console() -> None:
    """The ``dampopt`` command (and ``python -m dampopt``): ``main``, then
    this process's exit. The objects the run left are frozen out of the
    garbage collector first (``gc.freeze``), so that the interpreter's exit
    does not collect them one by one (0.15–0.19 s of every command, the
    collections at exit and the destructors of CasADi's Functions and IPOPT
    instances, which the end of the process reclaims anyway:
    docs/benchmarks.md); files, the store and the pools are closed by then,
    and exit handlers still run."""
    code = main()
    gc.freeze()
    sys.exit(code)


_python_showwarning = warnings.showwarning


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """A DampoptWarning as the one line ``dampopt: …`` on stderr; any other as Python shows it."""
    if issubclass(category, DampoptWarning):
        print(f"dampopt: {message}", file=sys.stderr, flush=True)
    else:
        _python_showwarning(message, category, filename, lineno, file, line)


def _main(argv: list[str] | None) -> int:
    args = _parser().parse_args(argv)
    # what the results folder's manifest records as the command that wrote it
    command = shlex.join(["dampopt", *(sys.argv[1:] if argv is None else map(str, argv))])
    if args.command in ("sweep", "report"):
        return _sweep_commands(args, command)
    if args.command == "front":
        return _front(args, command)
    if args.command == "schema":
        from .config.reference import json_schema

        print(json.dumps(json_schema(args.kind), indent=1, ensure_ascii=False))
        return 0
    api = Study.from_yaml(args.config)
    if args.command == "run" and args.linear_solver is not None:
        api = api.with_overrides({"linear_solver": args.linear_solver})
    study = api.spec
    if args.command == "run":
        try:
            kkt.resolve(study.linear_solver)
        except kkt.NotBuilt as err:
            where = ("--linear-solver", "") if args.linear_solver else (study.path, "linear_solver")
            raise kkt.NotBuilt(f"{': '.join(w for w in where if w)}: {study.linear_solver}: {err}") from None
        _check_workers(args)
    else:
        params = api.params(args.params)
    out = output.check_target(args.out if args.out is not None else output.RUNS / f"{study.name}{SUFFIX[args.command]}")

    def work() -> Result | Characterisation | SensitivityResult:
        done: Result | Characterisation | SensitivityResult
        if args.command == "sensitivity":
            done = api.sensitivity(params)
        elif args.command == "characterise":  # the time domain takes minutes
            done = api.characterise(params, progress=None if args.quiet else stage_printer(study.name))
        elif args.command == "evaluate":
            done = api.evaluate(params)
        else:
            return api.run(out, workers=args.workers, starts=args.starts, start_method=args.start_method,
                           progress=None if args.quiet else start_printer(study.planned_starts(args.starts)),
                           command=command)
        done.save(out, command=command)
        return done
    return _computed(work, out, study.path)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
