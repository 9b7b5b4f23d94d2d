"""PNG plots in the style of the thesis figures (baseline vs modified over the
grid range, the objective band shaded; a quantity's curve, such as the
decoupler travel, against its limit: ``Quantity.plot``)."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Callable

import numpy as np

from .. import executors
from ..constraints import Plot
from ..optimise.verify import Verification
from ..study import StudySpec
from ..physics.quarter_car import METRICS

#: file stem → (y label, thesis figures it mirrors)
FIGURES = {
    "relative_position": ("|(X2 − Xr)/Xr|", "Fig. 4-15"),
    "absolute_position": ("|X2/Xr|", "Fig. 4-13"),
    "absolute_acceleration": ("|s²X2/Xr| (1/s²)", "Fig. 4-14"),
    "body_acceleration": ("|s²X1/Xr| (1/s²)", "Fig. 3-6"),
    "dynamic_stiffness": ("|D| = |F/δ| (N/m)", "Fig. 4-7"),
    "dynamic_damping": ("|D/s| = |F/(sδ)| (N·s/m)", "Fig. 4-8"),
}


#: processes that draw a run's plots side by side: forked by its painter, which imported
#: matplotlib while the search ran (``write_all``)
PAINTERS = 2


def new_axes(figsize: tuple[float, float] = (6.4, 4.0)):
    """The Axes of a new ``matplotlib.figure.Figure``: no pyplot, so no backend
    is chosen and saving works headless. matplotlib is imported here, when a
    first figure is drawn, so that a command refused on bad input does not
    pay for importing it (0.6 s)."""
    from matplotlib.figure import Figure

    return Figure(figsize=figsize, dpi=110).subplots()


def preload(_: object = None) -> None:
    """Import matplotlib's Figure and its Agg canvas and draw a small figure
    in memory, as the plots do (log axis, labels, legend, span, layout): what
    a painter process (``results.jobs.run_to_folder``) does while the search
    runs, so that its first plot does not also load the fonts, the text
    layout and the renderer (the plots are the same bytes)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    ax = new_axes((2.0, 1.5))
    ax.semilogy([1.0, 2.0], [1.0, 10.0], label="a")
    ax.axvspan(1.0, 1.5, alpha=0.1)
    _style(ax, "|X| (Hz)", "|X|")
    ax.legend(fontsize=8)
    ax.figure.tight_layout()
    FigureCanvasAgg(ax.figure).draw()


def write_all(jobs: list[tuple[Callable, Any]]) -> list:
    """Each (write, plot job)'s result. In a painter, a pool worker that
    imported matplotlib while the search ran (``preload``,
    ``results.jobs.run_to_folder``), drawn side by side by ``PAINTERS``
    processes forked from it, which start with matplotlib imported (one
    import during the search instead of one a process); here, in order,
    elsewhere (a caller's own process is never forked) or where the
    platform does not fork by default."""
    if executors.in_worker() and executors.DEFAULT_START_METHOD == "fork" and len(jobs) > 1:
        # the jobs are the drawers' state: inherited by the fork, not pickled to them again
        with executors.choose("local", min(PAINTERS, len(jobs)), state=jobs, stateful=True,
                              method="fork") as drawers:
            return executors.run_all([(_write_one, i) for i in range(len(jobs))], drawers)()
    return [write(job) for write, job in jobs]


def _write_one(jobs: list[tuple[Callable, Any]], i: int) -> Any:
    """In a drawer: job i of the painter's (``write_all``)."""
    write, job = jobs[i]
    return write(job)


def _new():
    ax = new_axes()
    return ax.figure, ax


def _style(ax, title: str, ylabel: str) -> None:
    ax.set_title(title, fontsize=10)
    ax.set_xlabel("Frequency (Hz)")
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)


def kinds(ver: Verification, study: StudySpec) -> dict[str, Plot | None]:
    """The response plots a verification has, by name: the metrics, D and D/s
    (None: drawn here), then each quantity's own (``Quantity.plot``)."""
    out: dict[str, Plot | None] = dict.fromkeys([*study.metrics(), "dynamic_stiffness", "dynamic_damping"])
    for q in study.quantities:
        plot = q.plot(ver.modified, study.limit(q))
        if plot is not None:
            out[plot.name] = plot
    return out


def draw(ax, ver: Verification, kind: str, study_name: str, band_hz: tuple[float, float],
         quantity: Plot | None = None) -> object:
    """One response plot onto ``ax``: baseline and modified over the
    verification grid (the objective band shaded), or a quantity's curve
    against its limit. Returns ``ax``."""
    f = ver.freqs_hz
    if quantity is not None:
        _style(ax, f"{study_name}: {quantity.title} (cf. thesis {quantity.figure})", quantity.ylabel)
        ax.plot(f, quantity.curve, color="C0", lw=1.6, label=quantity.curve_label)
        if quantity.limit is not None:
            ax.axhline(quantity.limit, color="C3", ls="--", lw=1.2, label="Max allowed")
        ax.set_ylim(bottom=0)
    else:
        ylabel, fig_ref = FIGURES[kind]
        if kind in METRICS:
            base, mod = ver.baseline.magnitude(kind), ver.modified.magnitude(kind)
        else:
            scale = 2 * np.pi * f if kind == "dynamic_damping" else 1.0
            # D = F2/δ, the absorber's dynamic stiffness: Z22 of its port matrix
            base, mod = np.abs(ver.baseline.stiffness) / scale, np.abs(ver.modified.stiffness) / scale
        what = METRICS.get(kind, kind.replace("_", " "))
        _style(ax, f"{study_name}: {what.split(' |')[0]} (cf. thesis {fig_ref})", ylabel)
        if kind in METRICS and ver.cases:  # each vehicle case, baseline dashed in the same colour
            for i, (name, case) in enumerate(ver.cases.items()):
                worst = " (worst)" if name == ver.worst_case else ""
                ax.plot(case.freqs_hz, case.baseline.magnitude(kind), color=f"C{i}", ls="--", lw=0.9)
                ax.plot(case.freqs_hz, case.modified.magnitude(kind), color=f"C{i}", lw=1.4, label=name + worst)
        else:
            ax.plot(f, base, color="0.35", lw=1.4, label="Baseline")
            ax.plot(f, mod, color="C0", lw=1.6, label="Modified")
        if kind in METRICS:
            ax.axvspan(*band_hz, color="C1", alpha=0.15, label="Objective band")
    ax.set_xlim(f[0], f[-1])
    ax.legend(fontsize=7 if ver.cases else 8, title="dashed: baselines" if ver.cases and kind in METRICS else None,
              title_fontsize=7)
    return ax


#: one response plot to write: (folder, kind, study name, verification,
#: objective band (Hz), the quantity's plot or None); plain data, so that a painter process can take it
PlotJob = tuple[Path, str, str, Verification, tuple[float, float], Plot | None]


def plot_jobs(folder: Path, ver: Verification, study: StudySpec) -> list[PlotJob]:
    """The response plots that apply (``kinds``), each a job for :func:`write_plot`."""
    return [(folder, kind, study.name, ver, study.objective.band_hz, quantity)
            for kind, quantity in kinds(ver, study).items()]


def write_plot(job: PlotJob) -> str:
    """Write one response plot as ``<kind>.png``; return its file name."""
    folder, kind, study_name, ver, band_hz, quantity = job
    fig, ax = _new()
    draw(ax, ver, kind, study_name, band_hz, quantity)
    fig.tight_layout()
    fig.savefig(folder / f"{kind}.png")
    return f"{kind}.png"


SENSITIVITY_FIGURES = {"F": ("dynamic stiffness", "Fig. 5-5"), "F/s": ("dynamic damping", "Fig. 5-6"),
                       "XL": ("decoupler movement", "Fig. 5-7")}


def draw_sensitivity(ax, study_name: str, sens, quantity: str, summary: bool = False):
    """% change of ``quantity`` (F, F/s or XL) per 1 % of each parameter over
    frequency onto ``ax``, or with ``summary`` its min and max per parameter
    (the style of Figs. 5-5 to 5-7). Returns ``ax``."""
    what, fig_ref = SENSITIVITY_FIGURES[quantity]
    values = sens.values[quantity]
    if not summary:
        _style(ax, f"{study_name}: sensitivity of the {what}", f"% change in {what} per 1 %")
        for i, name in enumerate(sens.names):
            ax.plot(sens.freqs_hz, values[i], lw=1.3, label=name)
        ax.set_xlim(sens.freqs_hz[0], sens.freqs_hz[-1])
        ax.legend(fontsize=8, ncol=4)
        return ax
    idx = np.arange(len(sens.names))
    ax.plot(idx, values.max(axis=1), "^", color="C0", label="Max sensitivity")
    ax.plot(idx, values.min(axis=1), "v", color="C3", label="Min sensitivity")
    ax.set_xticks(idx, sens.names)
    ax.axhline(0, color="0.5", lw=0.8)
    ax.set_ylabel(f"% change in {what}")
    ax.set_title(f"{study_name}: sensitivity summary, {what} (cf. thesis {fig_ref})", fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return ax


def write_sensitivity_plots(folder: Path, study_name: str, sens) -> list[str]:
    """Per quantity, the curves and the summary (``draw_sensitivity``) as PNGs."""
    written = []
    for q in sens.values:
        stem = q.replace("/", "_per_")
        for summary, name in ((False, f"sensitivity_{stem}.png"), (True, f"summary_{stem}.png")):
            fig, ax = _new()
            draw_sensitivity(ax, study_name, sens, q, summary)
            fig.tight_layout()
            fig.savefig(folder / name)
            written.append(name)
    return written


def draw_fv(ax, study_name: str, rows: list[dict], b12: float):
    """Force at peak velocity against peak velocity, both directions (cf. Figs.
    4-10, 4-11, 4-33): frequency-domain lines, time-domain markers, baseline;
    onto ``ax``, returned."""
    _style(ax, f"{study_name}: dynamometer F–v (force at peak velocity)", "Force (N)")
    ax.set_xlabel("Velocity (m/s)")
    amplitudes = sorted({r["amplitude_m"] for r in rows})
    vmax = max(r["velocity_m_s"] for r in rows)
    ax.plot([-vmax, vmax], [-b12 * vmax, b12 * vmax], color="0.35", lw=1.4, label="Baseline")
    for k, a in enumerate(amplitudes):
        sel = [r for r in rows if r["amplitude_m"] == a]
        v = np.array([r["velocity_m_s"] for r in sel])
        Ff = np.array([r["force_frequency_domain_N"] for r in sel])
        Ft = np.array([r["force_time_domain_N"] for r in sel])
        ax.plot(np.concatenate([-v[::-1], v]), np.concatenate([-Ff[::-1], Ff]), color=f"C{k}", lw=1.5,
                label=f"Modified, a = {1000 * a:g} mm")
        ax.plot(np.concatenate([-v, v]), np.concatenate([-Ft, Ft]), "o", ms=3, mfc="none", color=f"C{k}",
                label=f"time domain, a = {1000 * a:g} mm")
    ax.legend(fontsize=7)
    return ax


#: the nonlinear plots: file stem → (title, curves (label, row key, colour))
NONLINEAR_FIGURES = {
    "force_velocity_nonlinear": ("four-zone orifice F–v (cf. thesis Figs. 5-2, 5-3)",
                                 [("Baseline", "baseline", "0.35"), ("Modified", "modified", "C0")]),
    "force_velocity_semi_active": ("semi-active valve F–v (cf. thesis Figs. 5-8, 5-9)",
                                   [("Baseline", "baseline", "0.35"), ("Modified, passive orifice", "modified", "C0"),
                                    ("Modified, semi-active", "semi_active", "C3")]),
    "control_signal": ("orifice control signal (cf. thesis Fig. 5-10)", [("", "control", "C3")]),
}


def draw_nonlinear(ax, study_name: str, rows: list[dict], kind: str):
    """A nonlinear-orifice plot (``NONLINEAR_FIGURES``), both stroke directions, onto ``ax``."""
    title, curves = NONLINEAR_FIGURES[kind]
    v = np.array([r["velocity_m_s"] for r in rows])
    vv = np.concatenate([-v[::-1], v])
    _style(ax, f"{study_name}: {title}", "Control signal (larger = more open)" if kind == "control_signal"
           else "Force (N)")
    ax.set_xlabel("Velocity (m/s)")
    for label, key, color in curves:
        suffix = ("_compression", "_rebound") if key == "control" else ("_compression_N", "_rebound_N")
        y = np.concatenate([[r[key + suffix[1]] for r in rows][::-1], [r[key + suffix[0]] for r in rows]])
        ax.plot(vv, y, color=color, lw=1.5, label=label or None)
    if len(curves) > 1:
        ax.legend(fontsize=8)
    return ax


def write_fv_plots(folder: Path, study_name: str, rows: list[dict], b12: float,
                   nonlinear: list[dict]) -> list[str]:
    """force_velocity.png and, with nonlinear rows, the three nonlinear plots."""
    written = []
    for kind in ["force_velocity"] + (list(NONLINEAR_FIGURES) if nonlinear else []):
        fig, ax = _new()
        if kind == "force_velocity":
            draw_fv(ax, study_name, rows, b12)
        else:
            draw_nonlinear(ax, study_name, nonlinear, kind)
        fig.tight_layout()
        fig.savefig(folder / f"{kind}.png")
        written.append(f"{kind}.png")
    return written


#: an event's panels: (history key or None for the suspension travel x2 − x1, y label, scale)
EVENT_PANELS = (("a1", "Body accel. (m/s²)", 1.0), ("tyre_load", "Dyn. tyre load (kN)", 1e-3),
                (None, "Susp. travel (mm)", 1e3))


def event_kind(name: str) -> str:
    """The plot kind (file stem) of the road event ``name``."""
    return f"event_{name}"


def draw_event(ax, study_name: str, pair) -> list:
    """A road event's time histories (``results.events.EventPair``), baseline
    and modified: body acceleration, dynamic tyre load and suspension travel,
    in three Axes stacked in the place of ``ax`` (returned, top first), up to
    the later settling time."""
    fig, spec = ax.figure, ax.get_subplotspec()
    ax.remove()
    axes = [fig.add_subplot(s) for s in spec.subgridspec(len(EVENT_PANELS), 1, hspace=0.1)]
    e = pair.event
    end = min(e.window_s, 1.1 * max(pair.modified.metrics["settling_time_s"], pair.baseline.metrics["settling_time_s"]))
    for a, (key, label, scale) in zip(axes, EVENT_PANELS):
        for run, name, style in ((pair.baseline, "Baseline", {"color": "0.35", "lw": 1.1}),
                                 (pair.modified, "Modified", {"color": "C0", "lw": 1.3})):
            h = run.histories
            y = h["x2"] - h["x1"] if key is None else h[key]
            sel = run.t <= end
            a.plot(run.t[sel], scale * y[sel], label=name, **style)
        a.set_ylabel(label, fontsize=8)
        a.set_xlim(0, end)
        a.grid(True, alpha=0.3)
        a.tick_params(labelsize=7)
    for a in axes[:-1]:
        a.tick_params(labelbottom=False)
    axes[-1].set_xlabel("Time (s)")
    axes[0].set_title(f"{study_name}: {e.name}, {1000 * e.height_m:g} mm × {e.length_m:g} m at {e.speed_m_s:g} m/s "
                      f"(free quarter car)", fontsize=10)
    axes[0].legend(fontsize=8)
    return axes


#: one event plot to write: (folder, study name, the event's runs, a ``results.events.EventPair``);
#: plain data, for a painter process
EventPlotJob = tuple[Path, str, Any]


def write_event_plot(job: EventPlotJob) -> str:
    """Write one road event's plot as ``event_<name>.png``; return its file name."""
    folder, study_name, pair = job
    ax = new_axes((6.4, 6.0))
    fig = ax.figure
    draw_event(ax, study_name, pair)
    fig.tight_layout()
    name = f"{event_kind(pair.event.name)}.png"
    fig.savefig(folder / name)
    return name
