"""A sweep folder's report: report.md with the case table of the current
sweep, an improvement surface over its first two numeric axes and Pareto
fronts, built from :class:`~.results.SweepResults` and each case's
:class:`~dampopt.results.result.Result` (its own verdicts, units and bands;
no parameter named here: a Pareto front is drawn against each tuned
parameter whose bounds are an axis of the sweep)."""

from __future__ import annotations

import dataclasses
import hashlib
import json
from pathlib import Path

import numpy as np

from ..results.output import replace_files
from ..results.plots import new_axes
from ..results.result import Result
from .results import SweepResults
from .store import check_report_folder, folder_lock


def write_report(folder: Path, if_changed: bool = False) -> Path:
    """report.md with the case table of the CURRENT sweep (the cases sweep.json
    lists, looked up by key), an improvement surface (two axes) and Pareto
    fronts. Stored cases no longer in the sweep are counted, not shown. With
    ``if_changed``, a report.md already rendered from the same listing and
    rows is left as it is (a rerun that computed nothing changes no file).
    StoreError on a broken folder, before anything is written."""
    folder = Path(folder)
    check_report_folder(folder)
    with folder_lock(folder):
        check_report_folder(folder)
        sweep = SweepResults.read(folder)
        stored = sorted((c.listed.key, c.row.status, c.row.finished_at, c.row.computed)
                        for c in sweep.cases if c.row is not None)
        digest = hashlib.sha256(json.dumps([dataclasses.asdict(sweep.listing), sweep.others, stored],
                                           sort_keys=True, default=str).encode()).hexdigest()[:16]
        stamp = f"<!-- dampopt report of store state {digest} -->"
        report = folder / "report.md"
        if if_changed and report.is_file() and stamp in report.read_text(errors="replace"):
            return report
        # the report is report.md and its PNGs: one an earlier report drew and this one does not is stale
        replace_files(folder, lambda into: _render(folder, into, sweep, stamp),
                      owns=lambda name: name == "report.md" or name.endswith(".png"))
        return report


def _render(folder: Path, into: Path, sweep: SweepResults, stamp: str) -> None:
    """Write the report of ``folder`` into ``into`` (``replace_files`` moves it in)."""
    listing, axes = sweep.listing, sweep.axes
    done = [(c.listed.label, c.result) for c in sweep.cases if c.result is not None]
    metric = done[0][1].objective.metric if done else "relative_position"
    finished = sum(1 for c in sweep.cases if c.status in ("done", "failed"))
    failed = sum(1 for c in sweep.cases if c.status == "failed")
    note = (f" {sweep.others} stored case{'s are' if sweep.others != 1 else ' is'} not in this sweep (edited "
            "axes); kept in `sweep.db`." if sweep.others else "")
    lines = [f"# Sweep {listing.name} ({listing.mode})", "",
             f"Base study `{listing.base}`, sweep file `{listing.path}`; {finished} of {len(sweep.cases)} cases "
             f"finished, {failed} failed.{note} Regenerate with `dampopt report {folder}`.", "",
             "| case | " + " | ".join(axes) + f" | {metric.replace('_', ' ')} improvement (%) | harshness | "
             "travel max | passive | fair | verified | s |", "|---" * (len(axes) + 8) + "|"]
    for c in sweep.cases:
        res, label = c.result, c.listed.label
        seconds = _seconds(None if c.row is None else c.row.seconds)
        cells = [str(c.listed.id)] + [f"{label[a]:g}" if isinstance(label[a], float) else str(label[a])
                                      for a in axes]
        if res is not None:
            tr = res.constraints.travel_ratio_max
            cells += [f"{res.improvement_pct[metric]:.2f}", f"{res.harshness.value:.3f}",
                      "–" if tr is None else f"{tr:.3f}", _yes(res.passive.passive, plain=True),
                      _yes(res.fair), _yes(res.verified), seconds]
        elif c.row is not None and c.row.status == "failed":
            why = " ".join(str(c.row.error).split()).replace("|", "\\|")
            cells += [f"failed: {why}", "", "", "", "", "", seconds]
        else:
            cells += ["being computed" if c.status == "claimed" else "not computed yet", "", "", "", "", "", ""]
        lines.append("| " + " | ".join(cells) + " |")
    figures = []
    numeric = [a for a in axes if all(isinstance(label[a], (int, float)) for label, _ in done)]
    if len(numeric) >= 2 and done:
        figures.append(_surface(into, listing.name, done, numeric[0], numeric[1], metric))
    if done:
        imp = np.array([res.improvement_pct[metric] for _, res in done])
        lo, hi = done[0][1].harshness.band_hz
        fronts = [("harshness", "harshness", f"harshness max |D|/|D_baseline| ({lo:g}-{hi:g} Hz)",
                   np.array([res.harshness.value for _, res in done]))]
        fronts += [(name, name, f"{name} at the optimum ({done[0][1].units.get(name, '-')})",
                    np.array([res.parameters[name] for _, res in done]))
                   for name in _swept_tuned(axes, done)]
        ylabel = f"{metric.replace('_', ' ')} improvement (%)"
        for stem, what, xlabel, cost in fronts:
            _pareto_plot(into / f"pareto_{stem}.png", cost, imp, xlabel, ylabel,
                         f"{listing.name}: improvement against {what}")
            figures.append((f"Pareto front: improvement against {what}", f"pareto_{stem}.png"))
    lines += [""] + [f"## {title}\n\n![{title}]({png})\n" for title, png in figures] + [stamp]
    (into / "report.md").write_text("\n".join(lines) + "\n")


def _swept_tuned(axes: list[str], done: list[tuple[dict, Result]]) -> list[str]:
    """The tuned parameters whose bounds an axis sets (``tuned.mL.upper``,
    ``tuned.mL``), in axis order, where every finished case tunes them: what
    the cost of a design is measured in along the sweep."""
    names = dict.fromkeys(a.split(".")[1] for a in axes if a.startswith("tuned."))
    return [n for n in names if all(n in res.tuned for _, res in done)]


#: the surface's most columns and rows whose cells are labelled with their value (more overlap at 8 pt,
#: and drawing them was most of a 1000-case report's time), and the most values an axis names
LABELLED = (12, 16)
TICKS = 12


def _ticks(values: list) -> tuple[range, list[str]]:
    """Positions and labels of at most ``TICKS`` of an axis's sorted values, evenly spaced, the first included."""
    at = range(0, len(values), -(-len(values) // TICKS))
    return at, [f"{values[i]:g}" for i in at]


def _surface(into: Path, name: str, done: list[tuple[dict, Result]], a: str, b: str, metric: str) -> tuple[str, str]:
    """The improvement over the axes ``a`` (x) and ``b`` (y): surface.png."""
    xs, ys = sorted({label[a] for label, _ in done}), sorted({label[b] for label, _ in done})
    at_x, at_y = {x: i for i, x in enumerate(xs)}, {y: i for i, y in enumerate(ys)}
    Z = np.full((len(ys), len(xs)), np.nan)
    for label, res in done:
        Z[at_y[label[b]], at_x[label[a]]] = res.improvement_pct[metric]
    ax = new_axes((6.4, 4.4))
    fig = ax.figure
    im = ax.imshow(Z, origin="lower", aspect="auto", cmap="viridis")
    ax.set_xticks(*_ticks(xs))
    ax.set_yticks(*_ticks(ys))
    ax.set_xlabel(a)
    ax.set_ylabel(b)
    if len(xs) <= LABELLED[0] and len(ys) <= LABELLED[1]:
        for (i, j), z in np.ndenumerate(Z):
            if np.isfinite(z):
                ax.text(j, i, f"{z:.1f}", ha="center", va="center", color="w", fontsize=8)
    fig.colorbar(im, label=f"{metric.replace('_', ' ')} improvement (%)")
    ax.set_title(f"{name}: improvement surface", fontsize=10)
    fig.tight_layout()
    fig.savefig(into / "surface.png")
    return "Improvement surface", "surface.png"


def _pareto_plot(path: Path, cost: np.ndarray, gain: np.ndarray, xlabel: str, ylabel: str, title: str) -> None:
    """Cases and their Pareto front: least cost, most gain (a PNG at ``path``)."""
    front = pareto_front(cost, gain)
    ax = new_axes()
    fig = ax.figure
    ax.plot(cost, gain, "o", color="0.6", label="cases")
    ax.plot(cost[front], gain[front], "-o", color="C3", label="Pareto front")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path)


def pareto_front(cost: np.ndarray, gain: np.ndarray) -> list[int]:
    """The cases no other case dominates (as little cost, as much gain, one
    of them strictly), by increasing cost: one pass over the cases sorted by
    cost, then gain (a scan of every pair was 10^8 steps at the case cap)."""
    front: list[int] = []
    for i in sorted(range(len(gain)), key=lambda i: (cost[i], -gain[i])):
        last = front[-1] if front else None
        if last is None or gain[i] > gain[last] or (gain[i] == gain[last] and cost[i] == cost[last]):
            front.append(i)
    return front


def _yes(verdict: bool, plain: bool = False) -> str:
    """A verdict in the table: a failed fairness or verification stands out in bold."""
    return "yes" if verdict else "no" if plain else "**no**"


def _seconds(seconds: float | None) -> str:
    """A case's time; "–" where a store of an older dampopt recorded none."""
    return "–" if seconds is None else f"{seconds:.1f}"
