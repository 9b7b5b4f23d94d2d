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

from pathlib import Path
from typing import Any, Callable, Mapping

from .config.errors import ConfigError
from .config.overrides import overridden
from .config.params import load_params
from .config.reader import canonical_study, parse_study
from .config.schema import MAX_GRID_POINTS
from .config.yamlfile import read_yaml_file
from .optimise import runner
from .optimise.multistart import StartRecord
from .physics.dynamometer import AMPLITUDES_M, FREQ_RANGE_HZ, NONLINEAR_POINTS, POINTS
from .results.analyses import SENSITIVITY_POINTS, Characterisation, SensitivityResult, characterise, sensitivity
from .results.jobs import progress_printer, run_to_folder
from .results.plots import new_axes
from .results.postprocess import summarise
from .results.result import Result, Table
from .study import Study as StudySpec

Progress = Callable[[StartRecord], None] | bool | None


class Study:
    """A validated study (model, fixed and tuned parameters, objective,
    constraints, grid, multistart), ready to optimise or evaluate.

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
        self._config = dict(config)
        self.path = Path(path)
        #: the typed, validated study the optimiser sees
        self.spec: StudySpec = parse_study(self._config, self.path)

    @classmethod
    def from_yaml(cls, path: str | Path) -> "Study":
        """Read and validate a study config file."""
        return cls(read_yaml_file(path), path)

    @classmethod
    def from_dict(cls, config: Mapping[str, Any], base_dir: str | Path = ".") -> "Study":
        """Validate a config given as a mapping; relative files resolve against ``base_dir``."""
        name = config.get("study", "study") if isinstance(config, Mapping) else "study"
        return cls(config, Path(base_dir) / f"{name if isinstance(name, str) else 'study'}.yaml")

    def with_overrides(self, overrides: Mapping[str, Any]) -> "Study":
        """A new study with ``overrides`` applied: dotted keys
        (``{"tuned.mL.upper": 1.0}``) or nested mappings, validated like the YAML."""
        return Study(overridden(self._config, overrides, self.path), self.path)

    def seeded(self, points: list[Mapping[str, float]]) -> "Study":
        """A new study with ``points`` (tuned values by name, SI) added to its
        initial points, each clipped into the tuned bounds (the study's own
        value where a point lacks one)."""
        extra = [dict(p) for p in self.spec.seeded(points).initial_points[len(self.spec.initial_points):]]
        given = (self._config.get("multistart") or {}).get("initial_points", [])
        return self.with_overrides({"multistart.initial_points": [*given, *extra]})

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
    def optimise(self, workers: int | None = None, starts: int | None = None, progress: Progress = None) -> Result:
        """Multistart IPOPT, tunnelling, the exchange on the continuous
        frequency and the verification; ``progress`` is a callable given each
        finished start, or True for a line per start on stderr.

        Raises
        ------
        dampopt.optimise.runner.NoFeasibleStart
            No start reached a feasible design.
        """
        s = self.spec
        if progress is True:
            progress = progress_printer(s.planned_starts(starts))
        return summarise(runner.optimise(s, workers, on_record=progress or None, starts=starts))

    def evaluate(self, params: str | Mapping[str, float] = "thesis") -> Result:
        """Verify given tuned values: ``"thesis"`` (the config's
        ``reference.optimum``), a JSON file, or a mapping name → value (SI)."""
        return summarise(runner.evaluate(self.spec, self.params(params)))

    def run(self, out: str | Path, workers: int | None = None, starts: int | None = None,
            progress: bool = False) -> Result:
        """Optimise into the results folder ``out`` (what ``dampopt run`` does):
        starts.csv gains a row as each start finishes, and the folder appears
        whole at the end, so an interrupted run leaves ``out`` as it was.

        Raises
        ------
        dampopt.results.output.TargetError
            ``out`` holds files dampopt did not write (checked before any work).
        dampopt.optimise.runner.NoFeasibleStart
            No start reached a feasible design.
        """
        return run_to_folder(self.spec, Path(out), workers=workers, starts=starts, quiet=not progress)

    def characterise(self, params: str | Mapping[str, float] = "thesis", amplitudes_m: tuple[float, ...] = AMPLITUDES_M,
                     freq_range_hz: tuple[float, float] = FREQ_RANGE_HZ, points: int = POINTS,
                     nonlinear_points: int = NONLINEAR_POINTS) -> Characterisation:
        """The damper characterisation at ``params`` (thesis Section 4.4.5): the
        verified result of ``evaluate`` and the dynamometer's F–v curves at each
        stroke amplitude (m) over ``points`` frequencies (Hz), from the frequency
        and the time domain, and for a model with an orifice term the nonlinear
        and semi-active orifices of Chapter 5."""
        amplitudes_m, freq_range_hz = tuple(map(float, amplitudes_m)), tuple(map(float, freq_range_hz))
        if not amplitudes_m or min(amplitudes_m) <= 0:
            raise ValueError(f"characterise: amplitudes_m {amplitudes_m}: expected stroke amplitudes > 0 (m)")
        if len(freq_range_hz) != 2 or not 0 < freq_range_hz[0] < freq_range_hz[1]:
            raise ValueError(f"characterise: freq_range_hz {freq_range_hz}: expected (low, high), 0 < low < high (Hz)")
        _check_points("characterise", points=points, nonlinear_points=nonlinear_points)
        return characterise(self.spec, self.params(params), amplitudes_m, freq_range_hz, points, nonlinear_points)

    def sensitivity(self, params: str | Mapping[str, float] = "thesis",
                    points: int = SENSITIVITY_POINTS) -> SensitivityResult:
        """% change of |D|, |D|/ω and |X_L/δ| per 1 % change of each tuned
        parameter at ``params``, over the study's grid range (thesis Eq. 2.5)."""
        _check_points("sensitivity", points=points)
        return sensitivity(self.spec, self.params(params), points)

    def params(self, params: str | Mapping[str, float] = "thesis") -> dict[str, float]:
        """Validated tuned values (every tuned parameter, finite, physical)."""
        return load_params(params, self.spec)




def _check_points(what: str, **counts: int) -> None:
    for name, n in counts.items():
        if isinstance(n, bool) or not isinstance(n, int) or not 2 <= n <= MAX_GRID_POINTS:
            raise ValueError(f"{what}: {name} {n!r}: expected an integer from 2 to {MAX_GRID_POINTS}")


class SweepResults:
    """A sweep folder's current cases (those its sweep.json lists), read from
    its store: one row per case with its axis values and headline numbers, and
    each finished case's :class:`Result`."""

    def __init__(self, folder: Path, meta: dict, rows: list[dict]):
        self.folder, self.meta, self._rows = folder, meta, rows

    @classmethod
    def load(cls, folder: str | Path) -> "SweepResults":
        """Read a sweep folder; ConfigError (one line) if its store or listing is broken."""
        from .campaign.sweep import Store, read_listing, check_report_folder

        folder = Path(folder)
        check_report_folder(folder)
        meta = read_listing(folder)
        store = Store(folder / "sweep.db", readonly=True)
        try:
            stored = store.rows([c["key"] for c in meta["cases"]])
        finally:
            store.close()
        rows = [{"id": c["id"], "key": c["key"], "label": c["label"], **stored.get(c["key"], {"status": None})}
                for c in meta["cases"]]
        return cls(folder, meta, rows)

    @property
    def axes(self) -> list[str]:
        return list(self.meta["axes"])

    def results(self) -> list[Result | None]:
        """Each case's Result (None where it failed or is not yet computed)."""
        return [Result.of(r["result"]) if r.get("status") == "done" and r.get("result") else None
                for r in self._rows]

    @property
    def table(self) -> Table:
        """One row per case: its axis values, status, objective, improvement, verdicts, seconds."""
        columns = ["case", *self.axes, "status", "objective", "improvement_pct", "harshness", "fair",
                   "verified", "seconds"]
        rows = []
        for r, res in zip(self._rows, self.results()):
            row = {"case": r["id"], **{a: r["label"][a] for a in self.axes}, "status": r.get("status"),
                   "seconds": r.get("seconds")}
            if res is not None:
                row |= {"objective": res.objective.value,
                        "improvement_pct": res.improvement_pct[res.objective.metric],
                        "harshness": res.harshness.value, "fair": res.fair, "verified": res.verified}
            rows.append({c: row.get(c) for c in columns})
        return Table(rows, columns)

    def to_frame(self):
        """The table as a pandas DataFrame (pandas is optional)."""
        return self.table.to_frame()

    def plot_improvement(self, axis: str | None = None, ax=None):
        """Improvement against one numeric axis (the first by default), one
        line per value of the next axis; returns the Axes."""
        if ax is None:
            ax = new_axes()
        rows = [r for r in self.table if r["improvement_pct"] is not None]
        numeric = [a for a in self.axes if all(isinstance(r[a], (int, float)) for r in rows)]
        if not numeric:
            raise ValueError("no numeric axis to plot against")
        x = axis or numeric[0]
        others = [a for a in self.axes if a != x]
        groups: dict[Any, list[dict]] = {}
        for r in rows:
            groups.setdefault(r[others[0]] if others else None, []).append(r)
        for value, rs in groups.items():
            rs = sorted(rs, key=lambda r: r[x])
            ax.plot([r[x] for r in rs], [r["improvement_pct"] for r in rs], "o-",
                    label=None if value is None else f"{others[0]} = {value:g}"
                    if isinstance(value, float) else f"{others[0]} = {value}")
        ax.set_xlabel(x)
        ax.set_ylabel("improvement (%)")
        ax.set_title(f"{self.meta['name']}: improvement against {x}", fontsize=10)
        ax.grid(True, alpha=0.3)
        if others:
            ax.legend(fontsize=8)
        return ax


class Sweep:
    """A sweep: a base study and axes of overrides (see docs/sweeps.md),
    every case validated when read."""

    def __init__(self, spec: dict):
        self.spec = spec

    @classmethod
    def from_yaml(cls, path: str | Path) -> "Sweep":
        from .campaign.sweep import load_sweep

        return cls(load_sweep(path))

    @property
    def name(self) -> str:
        return self.spec["name"]

    def __len__(self) -> int:
        return len(self.spec["cases"])

    def run(self, out: str | Path | None = None, workers: int | None = None, executor: Any = "local",
            retry: bool = True, quiet: bool = True) -> SweepResults:
        """Compute the cases not yet in ``out``'s store (default
        runs/sweeps/<name>, ignored by git), write the report, and read the folder back.

        Parameters
        ----------
        out : the sweep folder (refused if dampopt did not write it)
        workers : local processes, one case each (default: every core)
        executor : ``"local"`` (a process pool of ``workers``), the address of
            a Dask scheduler (``"tcp://HOST:8786"``, connected and closed
            here), or a ``distributed.Client`` you own (left open)
        retry : compute the stored failed cases again
        """
        if not (isinstance(executor, str) or hasattr(executor, "submit")):
            raise TypeError(f"executor {executor!r}: expected 'local', a Dask scheduler address or a "
                            f"distributed.Client")
        from .optimise.multistart import default_workers
        from .campaign.sweep import check_folder, connect_scheduler, run_sweep, write_report

        out = Path(out) if out is not None else Path("runs") / "sweeps" / self.name
        check_folder(out)  # a sweep folder of dampopt's (its store intact), or absent or empty
        own = isinstance(executor, str) and executor != "local"
        client = connect_scheduler(executor) if own else (None if executor == "local" else executor)
        try:
            run_sweep(self.spec, out, workers or default_workers(), quiet, client=client, retry=retry)
        finally:
            if own:
                client.close()
        write_report(out, if_changed=True)
        return SweepResults.load(out)

    @staticmethod
    def load(folder: str | Path) -> SweepResults:
        """A sweep folder's results."""
        return SweepResults.load(folder)


__all__ = ["Study", "Sweep", "SweepResults", "Result", "ConfigError"]
