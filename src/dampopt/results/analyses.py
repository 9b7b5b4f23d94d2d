"""The results of the two analyses at given parameters: the damper
characterisation (``Characterisation``: a verified ``Result`` and the
dynamometer's F–v curves) and the parameter sensitivity (``SensitivityResult``).
Both are computed before anything is written; each saves its folder (the
files ``dampopt characterise`` and ``dampopt sensitivity`` write) and plots
itself onto a given Axes."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np

from .. import arguments
from ..errors import argument_error
from ..optimise import runner
from ..physics import dynamometer
from ..physics.dynamometer import DynoCurves
from ..physics.sensitivity import Sensitivity, SensitivityFunctions
from ..study import StudySpec
from . import report
from .postprocess import summarise
from .output import CsvAppender, api_call, save_folder, write_json
from .plots import NONLINEAR_FIGURES, new_axes, draw_fv, draw_nonlinear, draw_sensitivity, write_fv_plots, \
    write_sensitivity_plots
from .result import Result, Table, write_folder


def _axes(call: str, ax):
    """``ax`` (checked) or a new Figure's Axes."""
    ax = arguments.axes(call, "ax", ax)
    return new_axes() if ax is None else ax


def _save(call: str, folder: Any, write: Callable[[Path], None], command: Any) -> Path:
    """``save_folder`` once ``folder`` is a path and ``command`` text or None
    (checked before anything is staged); the manifest records ``command``, by default this call."""
    folder = arguments.path(call, "folder", folder)
    return save_folder(folder, write, arguments.command(call, command) or api_call(call, folder))


def _write_rows(path: Path, rows: list[dict]) -> None:
    csv = CsvAppender(path, list(rows[0]))
    for r in rows:
        csv.append([f"{x:.10g}" for x in r.values()])
    csv.close()


@dataclass
class Characterisation:
    """A design's characterisation (thesis Section 4.4.5): its verified
    ``result`` (everything ``evaluate`` gives) and the dynamometer ``curves``."""

    result: Result
    curves: DynoCurves

    @property
    def plot_kinds(self) -> list[str]:
        """``force_velocity``, and the nonlinear-orifice plots where computed."""
        return ["force_velocity"] + (list(NONLINEAR_FIGURES) if self.curves.nonlinear else [])

    @property
    def fv(self) -> Table:
        """The linear F–v table (fv.csv), one row per amplitude and frequency."""
        rows = self.curves.linear
        return Table(rows, list(rows[0]))

    @property
    def fv_nonlinear(self) -> Table:
        """The nonlinear-orifice table (fv_nonlinear.csv); empty where not computed."""
        rows = self.curves.nonlinear
        return Table(rows, list(rows[0]) if rows else [])

    def plot(self, kind: str = "force_velocity", ax=None):
        """An F–v plot (``plot_kinds``) onto ``ax`` (a new Figure's when None), or
        any of the result's response plots (``Result.plot``); returns the Axes."""
        kinds = self.plot_kinds + self.result.plot_kinds
        if arguments.text("Characterisation.plot", "kind", kind) not in kinds:
            raise argument_error("Characterisation.plot", "kind", f"no plot {kind!r}; this characterisation has: "
                                 f"{', '.join(kinds)}")
        ax = _axes("Characterisation.plot", ax)
        if kind not in self.plot_kinds:
            return self.result.plot(kind, ax)
        if kind == "force_velocity":
            return draw_fv(ax, self.result.study, self.curves.linear, self.result.parameters["b12"])
        return draw_nonlinear(ax, self.result.study, self.curves.nonlinear, kind)

    def to_dict(self) -> dict[str, Any]:
        """result.json of a characterisation: the result's with ``dynamometer``
        (and ``orifice`` where the nonlinear rig ran)."""
        c = self.curves
        doc = self.result.to_dict()
        if c.nonlinear:
            o, semi = c.orifice, c.semi_active
            assert o is not None and semi is not None  # the nonlinear rig ran with them
            doc["orifice"] = {"low_speed_rate": o.low_speed_rate, "high_speed_rate": o.high_speed_rate,
                              "changeover_velocity": o.changeover_velocity, "rebound_ratio": o.rebound_ratio,
                              "smoothing": o.eps, "opening_velocity": semi.opening_velocity,
                              "opening_gain": o.opening_gain}
        doc["dynamometer"] = {
            "amplitudes_m": list(c.amplitudes_m), "frequency_range_hz": list(c.freq_range_hz), "points": c.points,
            "method": "time domain: BDF2 on the root equations, 400 steps a period, to periodic steady state",
            "max_relative_difference_time_vs_frequency": c.max_relative_difference,
            "time_domain_unstable": c.time_domain_unstable, "nonlinear_orifice_unstable": c.nonlinear_unstable}
        return doc

    def write(self, folder: Path) -> None:
        """Write the folder's files into ``folder`` (no staging: see :meth:`save`)."""
        folder = arguments.path("Characterisation.write", "folder", folder)
        write_folder(self.result, folder, document=False)
        plots = write_fv_plots(folder, self.result.study, self.curves.linear, self.result.parameters["b12"],
                               self.curves.nonlinear)
        _write_rows(folder / "fv.csv", self.curves.linear)
        if self.curves.nonlinear:
            _write_rows(folder / "fv_nonlinear.csv", self.curves.nonlinear)
        doc = self.to_dict()
        doc["plots"] = self.result.plots + plots
        write_json(folder / "result.json", doc)

    def save(self, folder: str | Path, command: str | None = None) -> Path:
        """Write the characterisation folder atomically; refused (``TargetError``)
        if ``folder`` holds anything dampopt did not write; ``command`` as for ``Result.save``."""
        return _save("Characterisation.save", folder, self.write, command)

    def summary(self, folder: str | Path = "") -> str:
        """The lines the command line prints (``folder``: where they say the results are)."""
        c = self.curves
        lines = [report.summary(self.to_dict(), arguments.label("Characterisation.summary", "folder", folder)),
                 "  dynamometer: " + (f"time domain has no steady state: {c.time_domain_unstable}"
                                      if c.time_domain_unstable else
                                      f"time vs frequency domain F-v agree to {c.max_relative_difference:.1e} "
                                      f"(relative)")]
        if c.nonlinear_unstable:
            lines.append(f"  nonlinear orifice (Chapter 5): not computed: {c.nonlinear_unstable}")
        return "\n".join(lines)


@dataclass(kw_only=True)
class SensitivityResult:
    """Elasticities of |D|, |D|/ω and |X_L/δ| with respect to each tuned
    parameter over frequency, at one design (thesis Section 2.5, Eq. 2.5)."""

    study: str
    model: str
    parameters: dict[str, float]
    sensitivity: Sensitivity
    versions: dict[str, str]

    DEFINITION = ("% change of |D| (F), |D|/ω (F/s) and |XL/δ| (XL) per 1 % change of each parameter, exact "
                  "derivatives, Rh re-derived (thesis Eq. 2.5)")

    @property
    def quantities(self) -> list[str]:
        return list(self.sensitivity.values)

    def to_dict(self) -> dict[str, Any]:
        """summary.json: the design, the definition and min … max per quantity and parameter."""
        f = self.sensitivity.freqs_hz
        return {"study": self.study, "model": self.model, "parameters": self.parameters,
                "frequency_range_hz": [float(f[0]), float(f[-1])], "points": len(f),
                "definition": self.DEFINITION, "summary": self.sensitivity.summary(), "versions": self.versions}

    @property
    def table(self) -> Table:
        """sensitivity.csv as rows: frequency, then quantity:parameter columns."""
        s = self.sensitivity
        columns = ["frequency_hz"] + [f"{q}:{n}" for q in s.values for n in s.names]
        return Table(({"frequency_hz": float(f), **{f"{q}:{n}": float(s.values[q][i, j]) for q in s.values
                                                     for i, n in enumerate(s.names)}}
                      for j, f in enumerate(s.freqs_hz)), columns)

    def plot(self, quantity: str = "F", ax=None, summary: bool = False):
        """Sensitivity of ``quantity`` (``quantities``) over frequency, or its
        min/max per parameter with ``summary``, onto ``ax``; returns the Axes."""
        call = "SensitivityResult.plot"
        if arguments.text(call, "quantity", quantity) not in self.quantities:
            raise argument_error(call, "quantity", f"no quantity {quantity!r}; this study has: "
                                 f"{', '.join(self.quantities)}")
        summary = arguments.flag(call, "summary", summary)
        return draw_sensitivity(_axes(call, ax), self.study, self.sensitivity, quantity, summary)

    def write(self, folder: Path) -> None:
        """Write the folder's files into ``folder`` (no staging: see :meth:`save`)."""
        folder = arguments.path("SensitivityResult.write", "folder", folder)
        table = self.table
        csv = CsvAppender(folder / "sensitivity.csv", table.columns)
        for row in table:
            csv.append([f"{row['frequency_hz']:.6g}"] + [f"{row[c]:.8g}" for c in table.columns[1:]])
        csv.close()
        doc = self.to_dict()
        doc["plots"] = write_sensitivity_plots(folder, self.study, self.sensitivity)
        write_json(folder / "summary.json", doc)

    def save(self, folder: str | Path, command: str | None = None) -> Path:
        """Write the sensitivity folder atomically (sensitivity.csv, summary.json,
        the plots); refused (``TargetError``) if ``folder`` holds anything dampopt did not write;
        ``command`` as for ``Result.save``."""
        return _save("SensitivityResult.save", folder, self.write, command)

    def summary(self, folder: str | Path = "") -> str:
        """The lines the command line prints (``folder``: where they say the results are)."""
        folder = arguments.label("SensitivityResult.summary", "folder", folder)
        d = self.to_dict()
        lines = [f"{self.study}: sensitivities in {folder}/ (% change per 1 % change, min … max over "
                 f"{d['frequency_range_hz'][0]:g}-{d['frequency_range_hz'][1]:g} Hz)"]
        for q, per in d["summary"].items():
            lines.append(f"  {q:<4} " + "  ".join(f"{n} {v['min']:+.2f}…{v['max']:+.2f}" for n, v in per.items()))
        return "\n".join(lines)


#: frequencies of a sensitivity analysis over the study's grid range
SENSITIVITY_POINTS = 1000


def characterise(study: StudySpec, params: dict[str, float], amplitudes_m: tuple[float, ...] = dynamometer.AMPLITUDES_M,
                 freq_range_hz: tuple[float, float] = dynamometer.FREQ_RANGE_HZ, points: int = dynamometer.POINTS,
                 nonlinear_points: int = dynamometer.NONLINEAR_POINTS,
                 progress: Callable[[str], None] | None = None) -> Characterisation:
    """The characterisation at tuned values ``params``: verified like
    ``evaluate``, then on the dynamometer (``physics.dynamometer``);
    ``progress`` is told each stage as it begins."""
    show = progress or (lambda stage: None)
    show("evaluate: verification on the dense grid, passivity, road metrics")
    result = summarise(runner.evaluate(study, params))
    values = {k: float(v) for k, v in study.resolved({**study.values, **params}).items()}
    curves = dynamometer.characterise(study.model, values, study.orifice, amplitudes_m, freq_range_hz, points,
                                      nonlinear_points, progress)
    show("done")
    return Characterisation(result, curves)


def sensitivity(study: StudySpec, params: dict[str, float], points: int = SENSITIVITY_POINTS) -> SensitivityResult:
    """The sensitivities at tuned values ``params`` on ``points`` frequencies over the study's grid range."""
    fns = SensitivityFunctions(study)
    freqs = np.linspace(*study.grid.range_hz, points)
    x = np.array([params[n] for n in fns.names])
    return SensitivityResult(study=study.name, model=study.model.name, parameters=dict(zip(fns.names, x.tolist())), sensitivity=fns.evaluate(x, freqs),
                             versions=report.versions(study.linear_solver))
