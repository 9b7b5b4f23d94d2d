"""A sweep folder read back: :class:`SweepResults`, the current cases (those
its sweep.json lists) with their stored rows and each finished case's
:class:`~dampopt.results.result.Result`; the report (:mod:`.report`) and the
API (``dampopt.SweepResults``, ``Sweep.run``) are built from it."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

from .. import arguments
from ..errors import argument_error
from ..results.plots import new_axes
from ..results.result import Result, Table
from .compute import Summary
from .store import Listed, Listing, Row, Store, check_report_folder, read_listing


@dataclasses.dataclass(frozen=True, kw_only=True)
class SweepCase:
    """One case of the current sweep: as listed, and its stored row (None before it is claimed)."""

    listed: Listed
    row: Row | None

    @property
    def status(self) -> str | None:
        """claimed, done, failed, or None (not in the store yet)."""
        return None if self.row is None else self.row.status

    @property
    def result(self) -> Result | None:
        """The case's result where it is done."""
        return None if self.row is None else self.row.result


class SweepResults:
    """A sweep folder's current cases (those its sweep.json lists), read from
    its store: one row per case with its axis values and headline numbers, and
    each finished case's :class:`Result`."""

    def __init__(self, folder: Path, listing: Listing, cases: tuple[SweepCase, ...], others: int,
                 summary: Summary | None = None):
        self.folder, self.listing, self.cases = folder, listing, cases
        #: stored cases that are not in this sweep (its axes were edited since they ran)
        self.others = others
        #: what the run that returned this did (``Sweep.run``); None when only loaded
        self.summary = summary

    @classmethod
    def load(cls, folder: str | Path) -> "SweepResults":
        """Read a sweep folder: InputError naming ``folder`` if it is none,
        StoreError (one line) if its store or listing is broken."""
        folder = arguments.path("SweepResults.load", "folder", folder)
        if not folder.is_dir() or not (folder / "sweep.db").exists():
            what = ("is a study's results folder: read it with Result.load" if (folder / "result.json").exists()
                    else "is a file" if folder.is_file() else "holds no sweep.db" if folder.is_dir()
                    else "no such folder")
            raise argument_error("SweepResults.load", "folder", f"{folder}: {what}; expected a sweep folder")
        check_report_folder(folder)
        return cls.read(folder)

    @classmethod
    def read(cls, folder: Path) -> "SweepResults":
        """The folder's listing and the rows of its cases (only those: a corrupt
        row of a case no longer listed is not in the way); the caller has checked
        the folder (``store.check_report_folder``)."""
        listing = read_listing(folder)
        store = Store(folder / "sweep.db", readonly=True)
        try:
            stored = store.rows(c.key for c in listing.cases)
            listed = {c.key for c in listing.cases}
            others = sum(1 for k in store.statuses() if k not in listed)
        finally:
            store.close()
        return cls(folder, listing, tuple(SweepCase(listed=c, row=stored.get(c.key)) for c in listing.cases), others)

    @property
    def name(self) -> str:
        return self.listing.name

    @property
    def axes(self) -> list[str]:
        return list(self.listing.axes)

    def results(self) -> list[Result | None]:
        """Each case's Result (None where it failed or is not yet computed)."""
        return [c.result for c in self.cases]

    @property
    def table(self) -> Table:
        """One row per case: its axis values, status, objective, improvement, verdicts, seconds."""
        columns = ["case", *self.axes, "status", "objective", "improvement_pct", "harshness", "fair",
                   "verified", "seconds"]
        rows = []
        for c in self.cases:
            res = c.result
            row = {"case": c.listed.id, **{a: c.listed.label[a] for a in self.axes}, "status": c.status,
                   "seconds": None if c.row is None else c.row.seconds}
            if res is not None:
                row |= {"objective": res.objective.value,
                        "improvement_pct": res.improvement_pct[res.objective.metric],
                        "harshness": res.harshness.value, "fair": res.fair, "verified": res.verified}
            rows.append({k: row.get(k) for k in columns})
        return Table(rows, columns)

    def to_frame(self):
        """The table as a pandas DataFrame (needs pandas: ``pip install 'dampopt[dataframe]'``)."""
        return self.table.to_frame()

    def plot_improvement(self, axis: str | None = None, ax=None):
        """Improvement against one numeric axis (the first by default), one
        line per value of the next axis; returns the Axes."""
        call = "SweepResults.plot_improvement"
        ax = arguments.axes(call, "ax", ax)
        rows = [r for r in self.table if r["improvement_pct"] is not None]
        numeric = [a for a in self.axes if all(isinstance(r[a], (int, float)) for r in rows)]
        if axis is not None:
            arguments.text(call, "axis", axis, numeric)
        if not numeric:
            raise argument_error(call, "axis", "this sweep has no numeric axis to plot against")
        if ax is None:
            ax = new_axes()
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
        ax.set_title(f"{self.name}: improvement against {x}", fontsize=10)
        ax.grid(True, alpha=0.3)
        if others:
            ax.legend(fontsize=8)
        return ax
