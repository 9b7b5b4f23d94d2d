"""The Python API: a study read from YAML or a dict, optimised or evaluated
into a :class:`~dampopt.results.result.Result` that saves and plots itself.

    from dampopt import Study

    study = Study.from_yaml("configs/modelA.yaml")
    result = study.with_overrides({"multistart.starts": 8}).optimise(workers=2)
    result.objective.value, result.improvement_pct, result.fair
    result.plot("relative_position")          # a matplotlib Axes
    result.save("results/modelA_notebook")    # the folder `dampopt run` writes

The command line (``dampopt run`` and the rest) is a thin layer over these.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import yaml
from pydantic import TypeAdapter, ValidationError

from . import arguments
from .config.errors import ConfigError, short
from .config.overrides import overridden
from .config.params import load_params
from .config.reader import canonical_study, parse_study
from .config.schema import (MAX_CASES, MAX_ENTRIES, MAX_FREQUENCY_HZ, MAX_GRID_POINTS, MAX_INITIAL_POINTS,
                            MAX_STARTS, MAX_VALUE, Band, StudyConfig)
from .config.yamlfile import load_yaml, read_yaml_file
from .errors import argument_error
from . import executors
from .campaign.cases import SweepSpec, load_sweep
from .campaign import compute, front
from .campaign.front import Front
from .campaign.report import write_report
from .campaign.results import SweepResults
from .campaign.store import check_folder
from .executors import available_start_methods
from .optimise import runner
from .optimise.multistart import StartRecord, default_workers
from .physics.dynamometer import AMPLITUDES_M, FREQ_RANGE_HZ, NONLINEAR_POINTS, POINTS
from .results.analyses import SENSITIVITY_POINTS, Characterisation, SensitivityResult, characterise, sensitivity
from .progress import SweepProgress, start_printer, stage_printer, sweep_printer
from .results.jobs import run_to_folder
from .results.output import RUNS, api_call
from .results.plots import preload
from .results.postprocess import summarise
from .results.result import Result
from .study import StudySpec

Progress = Callable[[StartRecord], None] | bool | None


class Study:
    """A validated study (model, fixed and tuned parameters, objective,
    constraints, grid, multistart), ready to optimise or evaluate.

    Every method checks its arguments first and refuses a bad one with one
    :class:`~dampopt.InputError` (``InputTypeError`` for a wrong type) naming
    it, before any work and before any folder is created.

    Parameters
    ----------
    config : mapping
        The study config, as its YAML file holds it (see docs/config.md).
    path : str or Path
        Where it came from: relative model files and initial points resolve
        against its folder, and errors name it.

    Raises
    ------
    ConfigError
        The first problem, as one line naming the file and the key.
    """

    def __init__(self, config: Mapping[str, Any], path: str | Path = "<config>"):
        self._parse(arguments.mapping("Study", "config", config), arguments.path("Study", "path", path))

    def _parse(self, raw: Any, path: Path) -> None:
        #: the typed, validated study the optimiser sees
        self.spec: StudySpec = parse_study(raw, path)
        self._config, self.path = arguments.plain(dict(raw)), path

    @classmethod
    def from_yaml(cls, path: str | Path) -> "Study":
        """Read and validate a study config file."""
        path = arguments.path("Study.from_yaml", "path", path)
        study = cls.__new__(cls)
        study._parse(read_yaml_file(path, "study"), path)  # a file of any other shape is refused naming the file
        return study

    @classmethod
    def from_dict(cls, config: Mapping[str, Any], base_dir: str | Path = ".") -> "Study":
        """Validate a config given as a mapping; relative files resolve against
        ``base_dir``. What plain PyYAML (``yaml.safe_load``, YAML 1.1) reads
        differently from dampopt's reader is read as the file would be: a
        numeric field given as text such as ``'4.0e8'`` is that number; NumPy
        scalars are numbers."""
        if isinstance(config, (str, os.PathLike)):
            raise argument_error("Study.from_dict", "config", f"expected a mapping, got {short(str(config))}: "
                                 "read a file with Study.from_yaml", wrong_type=True)
        config = _yaml_numbers(arguments.mapping("Study.from_dict", "config", config))
        base_dir = arguments.path("Study.from_dict", "base_dir", base_dir)
        name = config.get("study", "study")
        return cls(config, base_dir / f"{name if isinstance(name, str) else 'study'}.yaml")

    def with_overrides(self, overrides: Mapping[str, Any]) -> "Study":
        """A new study with ``overrides`` applied: dotted keys
        (``{"tuned.mL.upper": 1.0}``) or nested mappings, validated like the YAML."""
        overrides = arguments.mapping("Study.with_overrides", "overrides", overrides)
        return Study(overridden(self._config, overrides, self.path), self.path)

    def seeded(self, points: list[Mapping[str, float]]) -> "Study":
        """A new study with ``points`` (tuned values by name, SI) added to its
        initial points, each clipped into the tuned bounds (the study's own
        value where a point lacks one); a name that is not tuned, or a value
        that is not a finite number, is refused naming ``points[i].NAME``."""
        checked = self._points("Study.seeded", points)
        extra = [dict(p) for p in self.spec.seeded(checked).initial_points[len(self.spec.initial_points):]]
        given = (self._config.get("multistart") or {}).get("initial_points", [])
        return self.with_overrides({"multistart.initial_points": [*given, *extra]})

    def _points(self, call: str, points: Any) -> list[dict[str, float]]:
        """``points``: a list of mappings tuned name → finite value (SI)."""
        if isinstance(points, (str, bytes, Mapping)) or not isinstance(points, (list, tuple)):
            raise argument_error(call, "points", f"expected a list of mappings (tuned name → value), got "
                                 f"{short(points)}", wrong_type=True)
        room = MAX_INITIAL_POINTS - len(self.spec.initial_points)
        if len(points) > room:
            raise argument_error(call, "points", f"{len(points)} points: the study takes at most {room} more "
                                 f"(multistart.initial_points holds at most {MAX_INITIAL_POINTS})")
        tuned, out = list(self.tuned), []
        for i, p in enumerate(points):
            p = arguments.mapping(call, f"points[{i}]", p)
            for k, v in p.items():
                if k not in tuned:
                    raise argument_error(call, f"points[{i}].{k}", f"not a tuned parameter of {self.name} "
                                         f"(tuned: {', '.join(tuned)})")
                arguments.number(call, f"points[{i}].{k}", v, -MAX_VALUE, MAX_VALUE, low_inclusive=True)
            out.append(p)
        return out

    # ------------------------------------------------------------------ what it is
    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def config(self) -> dict[str, Any]:
        """The config as given (a copy)."""
        return overridden(self._config, {})

    def canonical(self) -> dict[str, Any]:
        """The canonical form: defaults filled, files inlined (what a sweep hashes)."""
        return canonical_study(self._config, self.path)

    @property
    def tuned(self) -> dict[str, tuple[float, float]]:
        """Tuned parameter → (lower, upper), SI units."""
        return {t.name: (t.lower, t.upper) for t in self.spec.tuned}

    def __repr__(self) -> str:
        return f"Study({self.name!r}, model={self.spec.model.name!r}, tuned={list(self.tuned)})"

    # ------------------------------------------------------------------ running it
    def optimise(self, workers: int | None = None, starts: int | None = None, progress: Progress = None,
                 start_method: str | None = None) -> Result:
        """Multistart IPOPT, tunnelling, the exchange on the continuous
        frequency and the verification; ``workers`` processes (default: every
        core), ``starts`` screened starts (default: the config's
        ``multistart.starts``); ``progress`` is a callable given each finished
        start, or True for a line per start on stderr. ``start_method``
        starts the worker processes: ``"fork"`` (the default on Linux, the
        fastest), ``"forkserver"`` or ``"spawn"`` (use one of these in a
        process that runs threads of its own); the results are the same.
        Nothing is shared between calls: two in two threads do not interfere.

        Raises
        ------
        dampopt.InputError
            A bad argument, named, before the NLP is built.
        dampopt.NoFeasibleStart
            No start reached a feasible design.
        """
        workers, starts = _workers("Study.optimise", workers), _starts("Study.optimise", starts)
        progress = arguments.progress("Study.optimise", "progress", progress)
        start_method = _start_method("Study.optimise", start_method)
        s = self.spec
        if progress is True:
            progress = start_printer(s.planned_starts(starts))
        return summarise(runner.optimise(s, workers, on_record=progress or None, starts=starts,
                                         start_method=start_method))

    def evaluate(self, params: str | Mapping[str, float] = "thesis") -> Result:
        """Verify given tuned values: ``"thesis"`` (the config's
        ``reference.optimum``), a JSON file, or a mapping name → value (SI)."""
        return summarise(runner.evaluate(self.spec, self._params("Study.evaluate", params)))

    def run(self, out: str | Path, workers: int | None = None, starts: int | None = None,
            progress: Progress = False, start_method: str | None = None, command: str | None = None) -> Result:
        """Optimise into the results folder ``out`` (what ``dampopt run`` does):
        starts.csv gains a row as each start finishes, and the folder appears
        whole at the end, so an interrupted run leaves ``out`` as it was.
        ``progress`` and ``start_method`` as for :meth:`optimise`.
        ``command``: what the folder's manifest records as the command that
        wrote it (default: this call, e.g. ``dampopt.Study.run('runs/x', workers=2)``;
        the command line passes its own).

        Raises
        ------
        dampopt.InputError
            A bad argument, named, before any work or folder.
        dampopt.OutputFolderError
            ``out`` holds files dampopt did not write (checked before any work).
        dampopt.NoFeasibleStart
            No start reached a feasible design.
        """
        out = arguments.path("Study.run", "out", out)
        workers, starts = _workers("Study.run", workers), _starts("Study.run", starts)
        progress = arguments.progress("Study.run", "progress", progress)
        start_method = _start_method("Study.run", start_method)
        command = arguments.command("Study.run", command) or api_call(
            "Study.run", out, workers=workers, starts=starts, start_method=start_method)
        if progress is True:
            progress = start_printer(self.spec.planned_starts(starts))
        return run_to_folder(self.spec, out, workers=workers, starts=starts, on_record=progress or None,
                             start_method=start_method, command=command)

    def front(self, metric: str, levels: Sequence[float] | None = None, points: int | None = None,
              workers: int | None = None, progress: Callable[[str], None] | bool | None = None) -> Front:
        """A trade-off front by the ε-constraint method (``campaign.front``):
        the objective against ``metric``, one of ``"harshness"`` (the limit
        1 + ε), ``"travel_ratio"``, ``"working_space"`` (a free vehicle) or
        ``"mL"`` (the decoupler mass's upper bound, kg), each point this study
        with that constraint at one level, optimised, verified and seeded from
        its neighbours. ``levels``: 2 to ``front.MAX_POINTS`` values in the
        metric's unit; default ``points`` (8) levels from the tight end (the
        smallest level whose optimum beats the baseline, by bisection) to the
        loose end (the metric at the optimum with that constraint off; for
        mL, this study's own). ``workers`` processes per optimisation (the
        front does not depend on them); ``progress``: a callable given a line
        per solve, or True for those lines on stderr.

        Raises
        ------
        dampopt.InputError
            A bad argument, or a metric the study has no front of, named,
            before any work.
        dampopt.NoFeasibleStart
            A level with no feasible design.
        """
        call = "Study.front"
        metric = arguments.text(call, "metric", metric, tuple(front.METRICS))
        kind = front.METRICS[metric]
        why = kind.refusal(self)
        if why is not None:
            raise argument_error(call, "metric", f"{metric}: {why}")
        checked, count = front.check_levels(self, kind, levels, points)
        workers = _workers(call, workers)
        progress = arguments.progress(call, "progress", progress)
        return front.trace(self, kind, checked, count, workers or default_workers(),
                           stage_printer(self.name) if progress is True else progress or None)

    def characterise(self, params: str | Mapping[str, float] = "thesis", amplitudes_m: tuple[float, ...] = AMPLITUDES_M,
                     freq_range_hz: tuple[float, float] = FREQ_RANGE_HZ, points: int = POINTS,
                     nonlinear_points: int = NONLINEAR_POINTS, progress: Callable[[str], None] | bool | None = None
                     ) -> Characterisation:
        """The damper characterisation at ``params`` (thesis Section 4.4.5): the
        verified result of ``evaluate`` and the dynamometer's F–v curves at each
        stroke amplitude (m, at most ``MAX_ENTRIES`` of them) over ``points``
        frequencies in ``freq_range_hz`` (Hz), from the frequency and the time
        domain, and for a model with an orifice term the nonlinear and
        semi-active orifices of Chapter 5 (``nonlinear_points`` frequencies).
        ``progress``: a callable given a line per stage (the evaluation, each
        amplitude's F–v curves, the nonlinear rig), or True for those lines on stderr."""
        call = "Study.characterise"
        amplitudes_m = arguments.numbers(call, "amplitudes_m", amplitudes_m, 0, MAX_VALUE, "m", MAX_ENTRIES)
        freq_range_hz = _band(call, "freq_range_hz", freq_range_hz)
        points = arguments.integer(call, "points", points, 2, MAX_GRID_POINTS)
        nonlinear_points = arguments.integer(call, "nonlinear_points", nonlinear_points, 2, MAX_GRID_POINTS)
        progress = arguments.progress(call, "progress", progress)
        params = self._params(call, params)
        return characterise(self.spec, params, amplitudes_m, freq_range_hz, points, nonlinear_points,
                            progress=stage_printer(self.name) if progress is True else progress or None)

    def sensitivity(self, params: str | Mapping[str, float] = "thesis",
                    points: int = SENSITIVITY_POINTS) -> SensitivityResult:
        """% change of |D|, |D|/ω and |X_L/δ| per 1 % change of each tuned
        parameter at ``params``, over the study's grid range on ``points``
        frequencies (thesis Eq. 2.5)."""
        points = arguments.integer("Study.sensitivity", "points", points, 2, MAX_GRID_POINTS)
        return sensitivity(self.spec, self._params("Study.sensitivity", params), points)

    def params(self, params: str | Mapping[str, float] = "thesis") -> dict[str, float]:
        """Validated tuned values (every tuned parameter, finite, physical):
        ``"thesis"``, a JSON file (its errors name the file and key) or a mapping."""
        return self._params("Study.params", params)

    def _params(self, call: str, params: Any) -> dict[str, float]:
        if isinstance(params, Mapping):
            try:
                return load_params(arguments.mapping(call, "params", params), self.spec)
            except ConfigError as err:  # "<params>: AL: …" is the mapping given here: name the argument
                raise argument_error(call, "params", str(err).removeprefix("<params>: ")) from None
        if not isinstance(params, (str, os.PathLike)) or not str(params).strip() or "\x00" in str(params):
            raise argument_error(call, "params", f"expected 'thesis', a JSON file or a mapping name → value, got "
                                 f"{short(params)}", wrong_type=not isinstance(params, (str, os.PathLike)))
        return load_params(str(params), self.spec)


def _workers(call: str, workers: Any) -> int | None:
    """None (every core) or 1 … ``MAX_STARTS`` processes (no multistart has more starts)."""
    return arguments.optional_integer(call, "workers", workers, 1, MAX_STARTS)


def _start_method(call: str, start_method: Any) -> str | None:
    """None (the default, ``executors.DEFAULT_START_METHOD``) or a start method this platform has."""
    return None if start_method is None else arguments.text(call, "start_method", start_method,
                                                            available_start_methods())


def _starts(call: str, starts: Any) -> int | None:
    """None (the config's multistart.starts) or the schema's range of multistart.starts."""
    return arguments.optional_integer(call, "starts", starts, 1, MAX_STARTS)


def _band(call: str, name: str, value: Any) -> tuple[float, float]:
    """(low, high) in Hz, held to the schema's rule for a band (``config.schema.Band``)."""
    band = arguments.numbers(call, name, value, 0, MAX_FREQUENCY_HZ, "Hz", 2, min_length=2)
    try:
        return TypeAdapter(Band).validate_python(band)
    except ValidationError as err:
        raise argument_error(call, name, err.errors(include_url=False)[0]["msg"]) from None


#: what a config's text reads as: plain PyYAML leaves ``4.0e8`` text, dampopt's reader a float
_PLAIN_YAML_TEXT = {"float_type", "int_type"}


def _yaml_numbers(config: dict) -> dict:
    """``config`` with each text that the schema refuses in a numeric field
    and that dampopt's YAML reader reads as a number (``'4.0e8'``: YAML 1.1,
    which plain ``yaml.safe_load`` follows, wants ``4.0e+8``) replaced by that
    number; a text field keeps its text, and anything else is left for the
    schema to name."""
    for _ in range(8):  # a fix can uncover errors under a section the first pass refused whole
        try:
            StudyConfig.model_validate(config)
            return config
        except ValidationError as err:
            fixes = [e["loc"] for e in err.errors(include_url=False)
                     if e["type"] in _PLAIN_YAML_TEXT and isinstance(e["input"], str) and _yaml_float(e["input"])]
        if not fixes or not any([_replace(config, list(loc)) for loc in fixes]):
            return config
    return config


def _yaml_float(text: str) -> bool:
    if len(text) > 40:
        return False
    try:
        return isinstance(load_yaml(text), float) and isinstance(yaml.safe_load(text), str)
    except yaml.YAMLError:
        return False


def _replace(node: Any, loc: list) -> bool:
    """Replace the text at the schema's error location ``loc`` in ``node`` by
    its number; the location's parts that are not keys of the data (union
    tags, the [lower, upper] shorthand's field names) are followed or skipped."""
    for depth, part in enumerate(loc):
        last = depth == len(loc) - 1
        if isinstance(node, list) and part in ("lower", "upper") and len(node) == 2:
            part = ("lower", "upper").index(part)
        if isinstance(node, dict) and part in node or isinstance(node, list) and isinstance(part, int) \
                and 0 <= part < len(node):
            if last:
                if isinstance(node[part], str) and _yaml_float(node[part]):
                    node[part] = load_yaml(node[part])
                    return True
                return False
            node = node[part]
    return False


class Sweep:
    """A sweep: a base study and axes of overrides (see docs/sweeps.md),
    every case validated when read."""

    def __init__(self, spec: SweepSpec):
        #: the sweep file read: its axes and typed cases (``campaign.cases``)
        self.spec = spec

    @classmethod
    def from_yaml(cls, path: str | Path) -> "Sweep":
        """Read and validate a sweep file (every case validated)."""
        return cls(load_sweep(arguments.path("Sweep.from_yaml", "path", path)))

    @property
    def name(self) -> str:
        return self.spec.name

    def __len__(self) -> int:
        return len(self.spec.cases)

    def run(self, out: str | Path | None = None, workers: int | None = None, executor: Any = "local",
            retry: bool = True, progress: Callable[[SweepProgress], None] | bool | None = None,
            start_method: str | None = None, command: str | None = None) -> SweepResults:
        """Compute the cases not yet in ``out``'s store (default
        runs/sweeps/<name>, ignored by git), write the report, and read the
        folder back (what ``dampopt sweep`` does); the returned results'
        ``summary`` says what this run computed.

        Parameters
        ----------
        out : the sweep folder (refused if dampopt did not write it)
        workers : local processes, one case each (default: every core; at
            most ``MAX_CASES``, the most cases a sweep has)
        executor : ``"local"`` (a process pool of ``workers``), the address of
            a Dask scheduler (``"tcp://HOST:8786"``, connected and closed
            here), or a ``distributed.Client`` you own (left open)
        retry : compute the stored failed cases again
        progress : a callable given a ``SweepProgress`` as cases settle, or
            True for a progress line on stderr (default: none)
        start_method : how the local pool starts its processes (``"fork"``,
            the default on Linux, ``"forkserver"`` or ``"spawn"``; see
            :meth:`Study.optimise`)
        command : what the folder's manifest records as the command that
            wrote it (default: this call, ``dampopt.Sweep.run('OUT', ...)``)

        Every argument is checked, naming it, before the folder is looked at.
        """
        call = "Sweep.run"
        out = RUNS / "sweeps" / self.name if out is None else arguments.path(call, "out", out)
        workers = arguments.optional_integer(call, "workers", workers, 1, MAX_CASES)
        retry, progress = arguments.flag(call, "retry", retry), arguments.progress(call, "progress", progress)
        start_method, command = _start_method(call, start_method), arguments.command(call, command)
        try:
            executors.check(executor)
        except ValueError as err:
            raise argument_error(call, "executor", f"{err}, got {short(executor)}",
                                 wrong_type=not isinstance(executor, str)) from None
        check_folder(out)  # a sweep folder of dampopt's (its store intact), or absent or empty
        local = isinstance(executor, str) and executor == "local"
        command = command or api_call(call, out, workers=workers, executor=None if local else executor
                                      if isinstance(executor, str) else "a distributed.Client",
                                      retry=None if retry else False, start_method=start_method)
        try:  # compute.run_sweep makes the executor (executors.choose): a scheduler is connected there, first
            summary = compute.run_sweep(self.spec, out, workers or default_workers(),
                                        sweep_printer() if progress is True else progress or None, command,
                                        executor, retry=retry, start_method=start_method,
                                        meanwhile=preload)  # the report's matplotlib, while the first cases run
        except ConfigError as err:
            if err.path not in ("--scheduler", "--executor"):
                raise
            # its message is the command line's ("--scheduler: …"): name the argument (the CLI
            # reads the original back from __context__)
            raise argument_error(call, "executor", str(err).split(": ", 1)[-1]) from None
        write_report(out, if_changed=True)
        results = SweepResults.load(out)
        results.summary = summary
        return results

    @staticmethod
    def load(folder: str | Path) -> SweepResults:
        """A sweep folder's results (``SweepResults.load``)."""
        return SweepResults.load(folder)


__all__ = ["Study", "Sweep", "SweepResults", "Result", "Front", "ConfigError"]
