"""Trade-off fronts by the ε-constraint method: the study's objective against
a second metric (one of its constraint kinds, or the decoupler mass mL),
each point the study with that constraint at one level, optimised and
verified like any optimum.

The schedule is fixed by the levels, never by timing or workers: pass 1
solves the levels loose → tight, each seeded with the design of the looser
neighbour just solved; pass 2 visits them tight → loose and re-solves every
point that is *dominated* (a tighter level has a better objective, so the
looser problem's search missed a design it admits), seeded with both
neighbours and the dominating point, keeping the better of the two solves.
What is still dominated after that is reported per point. Without given
levels, the loose end is the metric at the study's optimum with that
constraint off (for mL, the study as given) and the tight end the smallest
level, found by bisection, whose optimum still beats the baseline (by more
than ``DOMINANCE_RTOL``): tighter than that the modified absorber is no
better than the conventional damper on the objective, so the trade-off is
over. :class:`Front` holds the points and
saves, loads and plots itself.
"""

from __future__ import annotations

import csv
import logging
import math
import time
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any, Callable, Mapping, Protocol, Sequence

import numpy as np

from .. import arguments
from ..config.errors import ConfigError
from ..config.yamlfile import read_json_file
from ..constraints import KINDS, Quantity
from ..errors import NoFeasibleStart, argument_error
from ..optimise import runner
from ..physics.quarter_car import METRICS as RESPONSE_METRICS
from ..physics.response import ResponseFunction
from ..results.output import api_call, save_folder, write_json, write_manifest
from ..results.plots import new_axes
from ..results.postprocess import summarise
from ..results.result import Result, write_folder
from ..study import StudySpec
from .cases import structure_key



class StudyLike(Protocol):
    """What a front uses of ``dampopt.api.Study`` (the API sits above this module)."""

    spec: StudySpec

    @property
    def name(self) -> str: ...

    @property
    def tuned(self) -> dict[str, tuple[float, float]]: ...

    def with_overrides(self, overrides: Mapping[str, Any]) -> "StudyLike": ...

    def seeded(self, points: list[Mapping[str, float]]) -> "StudyLike": ...

    def evaluate(self, params: str | Mapping[str, float] = "thesis") -> Result: ...

    def canonical(self) -> dict[str, Any]: ...


log = logging.getLogger("dampopt")

#: a point is dominated when a tighter level's objective is lower than its own by more than this (relative):
#: the exchange's tolerance, within which two verified optima are the same optimum
DOMINANCE_RTOL = 1e-6
#: bisection steps for the default tight end: its level to 1/32 of the span between the floor and the loose end
BISECTION_STEPS = 5
#: the default number of levels, and the most a front takes
POINTS = 8
MAX_POINTS = 64
FRONT_FORMAT = 1
#: the conventional damper's curve where a study tunes b12: its rates, and the objective's quadrature points
DAMPER_POINTS = 65
DAMPER_BAND_POINTS = 2**13 + 1


@dataclass(frozen=True, kw_only=True)
class Metric:
    """A front's second metric: a constraint kind that declares its front
    (``Quantity.front_key``), or the decoupler mass mL (a tuned bound). How a
    level bounds the study (``bounded``), how it is loosened (``loose``,
    None: the study as given), where it is read on a result (``measure``,
    None where the result does not report it), the baseline's value
    (``baseline_of``) and the lowest level that makes sense (``floor``, exclusive)."""

    name: str
    label: str
    #: the constraint kind it bounds (None: the tuned upper bound of ``name``)
    kind: type[Quantity] | None = None

    def refusal(self, study: StudyLike) -> str | None:
        """Why this metric makes no front of ``study``, or None: the kind's
        own refusal of its section in this study (its config reader's)."""
        if self.kind is None:
            return None if self.name in study.tuned else f"{self.name} is not tuned in {study.spec.name}"
        try:
            study.with_overrides(self.bounded(1.0))
        except ConfigError as err:
            why = str(err).removeprefix(f"{study.spec.path}: ")
            if "missing" in why and why.startswith(f"constraints.{self.kind.key}."):
                why += (f" (the front sets constraints.{self.kind.key}.{self.kind.front_key}; give the section's "
                        "other keys in the config)")
            return why
        return None

    def quantity(self, study: StudyLike) -> Quantity | None:
        """The quantity it bounds in ``study`` (None: mL)."""
        if self.kind is None:
            return None
        return next(q for q in study.with_overrides(self.bounded(1.0)).spec.quantities if isinstance(q, self.kind))

    def axis(self, study: StudyLike) -> tuple[str, str]:
        """(what it is, its unit) in ``study``."""
        q = self.quantity(study)
        return (self.label, "kg") if q is None else q.front_axis()

    def floor(self, study: StudyLike) -> float:
        """Levels must lie above this: the tuned lower bound (mL), else 0 (a limit on a magnitude)."""
        return study.tuned[self.name][0] if self.kind is None else 0.0

    def bounded(self, level: float) -> dict[str, Any]:
        """The overrides that put the constraint at ``level`` (a section set by
        nesting, so that its other keys stay and an ``off`` section is replaced)."""
        if self.kind is None:
            return {f"tuned.{self.name}.upper": level}
        return {"constraints": {self.kind.key: {self.kind.front_key: level - self.kind.front_offset}}}

    def loose(self) -> dict[str, Any] | None:
        return None if self.kind is None else {"constraints": {self.kind.key: "off"}}

    def measure(self, result: Result) -> float | None:
        return result.parameters[self.name] if self.kind is None else self.kind.reported(result.to_dict())

    def baseline_of(self, result: Result) -> float | None:
        """The baseline's value, as ``result`` reports it (the baseline has no decoupler mass)."""
        return 0.0 if self.kind is None else self.kind.reported_baseline(result.to_dict())


METRICS: dict[str, Metric] = {
    **{k.key: Metric(name=k.key, label=k.label, kind=k) for k in KINDS if k.front_key is not None},
    "mL": Metric(name="mL", label="decoupler mass mL"),
}


@dataclass(kw_only=True)
class FrontPoint:
    """One point of a front: the level (the metric's unit), the verified
    optimum there (objective, improvement %, the metric measured at the
    design), its verdicts, whether pass 2 solved it again, its solve time
    (s, both passes), its tuned values (SI) and its Result."""

    level: float
    objective: float
    improvement_pct: float
    metric: float
    verified: bool
    conclusive: bool
    dominated: bool
    resolved: bool
    seconds: float
    design: dict[str, float]
    #: where the study tunes b12: the conventional damper's best objective at this point's metric, b12 varied
    #: (``Front.damper``; None: no damper curve, or the damper cannot reach the metric)
    damper_objective: float | None = None
    result: Result | None = field(default=None, repr=False, compare=False)


@dataclass(kw_only=True)
class Marker:
    """A design marked on the front's plot: the metric at it (None: the
    baseline has none), its objective and improvement %; a point of the
    conventional damper's curve also its rate b12 (N·s/m)."""

    label: str
    metric: float | None
    objective: float
    improvement_pct: float
    b12: float | None = None


@dataclass(kw_only=True)
class Front:
    """An ε-constraint front of ``study``: ``points`` by increasing level,
    the baseline, the study's nominal optimum and (where the config has
    ``reference.optimum``) the thesis design marked; ``levels_rule`` says
    where the levels came from; ``seconds`` is the whole front's wall time."""

    study: str
    metric: str
    metric_label: str
    unit: str
    objective_metric: str
    objective_label: str
    levels_rule: str
    points: list[FrontPoint]
    baseline: Marker
    nominal: Marker
    thesis: Marker | None
    seconds: float
    workers: int
    study_config: dict[str, Any]
    #: where the study tunes b12: the conventional damper's own curve, b12 varied over its tuned range
    #: (each marker's label gives its b12), by increasing b12; empty otherwise
    damper: list[Marker] = field(default_factory=list)

    @property
    def monotone(self) -> bool:
        """No point is dominated: the objective never rises as the level loosens (to ``DOMINANCE_RTOL``)."""
        return not any(p.dominated for p in self.points)

    # ------------------------------------------------------------------ presenting
    def to_dict(self) -> dict[str, Any]:
        """front.json: every field, each point's Result named by its folder."""
        doc: dict[str, Any] = {"format": FRONT_FORMAT}
        for f in fields(self):
            value = getattr(self, f.name)
            doc[f.name] = (asdict(value) if isinstance(value, Marker) else
                           [asdict(m) for m in value] if f.name == "damper" else value)
        doc["points"] = [{**{f.name: getattr(p, f.name) for f in fields(p) if f.name != "result"},
                          "folder": _folder(i)} for i, p in enumerate(self.points)]
        return doc

    def plot(self, ax=None, y: str | None = None):
        """The front onto ``ax`` (a new Figure's Axes when None): the
        improvement % (``y="improvement"``) or the objective (``"objective"``,
        the default where the front has a conventional damper's curve)
        against the metric measured at each design, dominated points circled
        in red, the baseline, the nominal optimum, the thesis design and the
        conventional damper's own curve (b12 varied) marked. Returns the Axes."""
        ax = arguments.axes("Front.plot", "ax", ax)
        y = arguments.text("Front.plot", "y", y or ("objective" if self.damper else "improvement"),
                           ("improvement", "objective"))
        if ax is None:
            ax = new_axes()

        def value(m: FrontPoint | Marker) -> float:
            return m.improvement_pct if y == "improvement" else m.objective

        def draw(on, legend: bool) -> None:
            xs, ys = [p.metric for p in self.points], [value(p) for p in self.points]
            on.plot(xs, ys, "-o", color="C0", ms=4, label=f"front ({self.metric_label} bounded)")
            bad = [p for p in self.points if p.dominated]
            if bad:
                on.plot([p.metric for p in bad], [value(p) for p in bad], "o", mfc="none", mec="C3", ms=9,
                        label="dominated")
            if self.damper:
                on.plot([m.metric for m in self.damper], [value(m) for m in self.damper], "--", color="C1", lw=1.2,
                        label="conventional damper, b12 varied")
            on.axhline(value(self.baseline), color="0.35", ls="--", lw=1.0, label="baseline")
            for marker, style in ((self.baseline, "s"), (self.nominal, "*"), (self.thesis, "D")):
                if marker is not None and marker.metric is not None:
                    on.plot(marker.metric, value(marker), style, ms=10 if style == "*" else 7, color={
                        "s": "0.35", "*": "C2", "D": "C1"}[style], zorder=3,
                        label="_nolegend_" if marker is self.baseline or not legend else marker.label)
            on.grid(True, alpha=0.3)
        draw(ax, True)
        if self.damper:  # the damper's curve spans its whole b12 range: the trade-off itself, enlarged
            inset = ax.inset_axes((0.5, 0.42, 0.47, 0.4))
            draw(inset, False)
            xs, ys = [p.metric for p in self.points], [value(p) for p in self.points]
            dx, dy = (max(xs) - min(xs)) or abs(xs[0]) * 0.01, (max(ys) - min(ys)) or abs(ys[0]) * 0.01
            inset.set_xlim(min(xs) - 0.3 * dx, max(xs) + 0.3 * dx)
            inset.set_ylim(min(ys) - 0.3 * dy, max(ys) + 0.3 * dy)
            inset.tick_params(labelsize=7)
        ax.set_xlabel(f"{self.metric_label} ({self.unit})")
        ax.set_ylabel(f"{self.objective_metric.replace('_', ' ')} improvement (%)" if y == "improvement"
                      else self.objective_label)
        ax.set_title(f"{self.study}: {self.objective_metric.replace('_', ' ')} against {self.metric_label}",
                     fontsize=10)
        ax.legend(fontsize=8, loc="upper left")
        return ax

    def save(self, folder: str | Path, command: str | None = None) -> Path:
        """Write the front's folder atomically: front.csv (units in the
        header), front.json, front.png and each point's results folder
        (points/NN/); refused (``TargetError``) if ``folder`` holds anything
        dampopt did not write. ``command``: what the manifest records
        (default: this call). Needs the computed front (a loaded one's points
        hold no curves: compute it again)."""
        folder = arguments.path("Front.save", "folder", folder)
        command = arguments.command("Front.save", command) or api_call("Front.save", folder)
        for p in self.points:
            if p.result is None or p.result._outcome is None:
                raise ValueError("Front.save needs the computed front (this one was read from front.json)")
        return save_folder(folder, lambda stage: self._write(stage, command), command)

    def _write(self, stage: Path, command: str) -> None:
        for i, p in enumerate(self.points):
            assert p.result is not None  # save checked it
            (stage / _folder(i)).mkdir(parents=True)
            write_folder(p.result, stage / _folder(i))
            # each point is a results folder of its own (Result.load, the checks of a study's folder); the
            # front's manifest then records its manifest like any file, so a changed point is seen from both
            write_manifest(stage / _folder(i), command=command)
        tuned = list(self.points[0].design) if self.points else []
        units = self.points[0].result.units if self.points and self.points[0].result else {}
        with (stage / "front.csv").open("w", newline="") as fh:
            out = csv.writer(fh)
            out.writerow([f"level ({self.unit})", f"objective: {self.objective_label}",
                          f"{self.objective_metric} improvement (%)", f"{self.metric} at the design ({self.unit})",
                          "verified", "conclusive", "dominated", "resolved", "seconds (s)",
                          "conventional damper's objective at the metric (b12 varied)",
                          *(f"{n} ({units.get(n, '-')})" for n in tuned), "folder"])
            for i, p in enumerate(self.points):
                out.writerow([repr(p.level), repr(p.objective), repr(p.improvement_pct), repr(p.metric),
                              p.verified, p.conclusive, p.dominated, p.resolved, f"{p.seconds:.2f}",
                              "" if p.damper_objective is None else repr(p.damper_objective),
                              *(repr(p.design[n]) for n in tuned), _folder(i)])
        write_json(stage / "front.json", self.to_dict())
        ax = self.plot()
        ax.figure.tight_layout()
        ax.figure.savefig(stage / "front.png")

    @classmethod
    def load(cls, folder: str | Path) -> "Front":
        """Read a front's folder back (front.json, each point's result.json);
        refused in one line naming the argument or the file and key."""
        folder = arguments.path("Front.load", "folder", folder)
        if not (folder / "front.json").is_file():
            raise argument_error("Front.load", "folder", f"{folder} holds no front.json: not a front's folder")
        doc = read_json_file(folder / "front.json", "front")
        try:
            points = [FrontPoint(**{k: v for k, v in p.items() if k != "folder"},
                                 result=Result.load(folder / p["folder"])) for p in doc["points"]]
            marked = ("baseline", "nominal", "thesis")
            return cls(**{k: v for k, v in doc.items() if k not in ("format", "points", "damper", *marked)},
                       points=points, damper=[Marker(**m) for m in doc.get("damper", [])],
                       baseline=Marker(**doc["baseline"]), nominal=Marker(**doc["nominal"]),
                       thesis=None if doc["thesis"] is None else Marker(**doc["thesis"]))
        except (KeyError, TypeError) as err:
            raise argument_error("Front.load", "folder", f"{folder}/front.json is not a front's "
                                 f"({type(err).__name__}: {err})") from None

    def summary(self, folder: str | Path = "") -> str:
        """The lines the command line prints: one per point."""
        lines = [f"{self.study}: front of {self.objective_metric} against {self.metric} ({len(self.points)} points, "
                 f"{self.seconds:.0f} s; {self.levels_rule})",
                 f"  {'level':>10} {self.metric:>12} {'objective':>10} {'impr %':>8}  verified conclusive dominated"]
        for p in self.points:
            lines.append(f"  {p.level:>10.5g} {p.metric:>12.6g} {p.objective:>10.6g} {p.improvement_pct:>8.3f}  "
                         f"{_yes(p.verified):>8} {_yes(p.conclusive):>10} {_yes(p.dominated):>9}"
                         f"{' (re-solved)' if p.resolved else ''}")
        if self.damper:
            best = min(self.damper, key=lambda m: m.objective)
            lines.append(f"  conventional damper, b12 varied over {self.damper[0].b12:g}-{self.damper[-1].b12:g} N·s/m: "
                         f"best objective {best.objective:.6g} at {best.label} ({self.metric} {best.metric:.6g})")
            for p in self.points:
                if p.damper_objective is not None:
                    lines.append(f"    at {self.metric} {p.metric:.6g}: decoupler {p.objective:.6g}, damper "
                                 f"{p.damper_objective:.6g} (the decoupler {100 * (1 - p.objective / p.damper_objective):.3f} % lower)")
                else:
                    lines.append(f"    at {self.metric} {p.metric:.6g}: decoupler {p.objective:.6g}, beyond the "
                                 f"damper's reach")
        lines.append(f"  monotone: {_yes(self.monotone)}" + (f"; results in {folder}/" if folder else ""))
        return "\n".join(lines)


def _folder(i: int) -> str:
    return f"points/{i:02d}"


def _yes(v: bool) -> str:
    return "yes" if v else "no"


def _design(r: Result) -> dict[str, float]:
    return {n: r.parameters[n] for n in r.tuned}


def _objective_label(r: Result) -> str:
    """What the objective is, with its unit, from result.json's objective section."""
    o = r.objective
    if o.aggregate == "road_rms":  # per unit road displacement integrated over the road's PSD (m²/Hz)
        unit = "m/s²" if o.metric.endswith("acceleration") else "m"
        return f"RMS {o.metric.replace('_', ' ')} on the road, {o.band_hz[0]:g}-{o.band_hz[1]:g} Hz ({unit})"
    unit = RESPONSE_METRICS[o.metric].rsplit("(", 1)[-1].rstrip(")")
    return f"{o.aggregate} of {o.metric} over {o.band_hz[0]:g}-{o.band_hz[1]:g} Hz ({unit})"


# ---------------------------------------------------------------------- the schedule
Solve = Callable[[int, list[dict[str, float]]], Result]


def passes(n: int, solve: Solve, first: list[dict[str, float]],
           progress: Callable[[str], None] | None = None) -> tuple[list[Result], list[bool], list[float]]:
    """The two passes over ``n`` levels (index 0 the tightest): ``solve(i,
    seeds)`` is the optimum at level i from those seeds (tuned values);
    ``first`` seeds the loosest. Returns each level's result, whether pass 2
    solved it again, and its solve time (s)."""
    solved: list[Result | None] = [None] * n
    resolved, seconds = [False] * n, [0.0] * n

    def timed(i: int, seeds: list[dict[str, float]]) -> Result:
        t0 = time.perf_counter()
        r = solve(i, seeds)
        seconds[i] += time.perf_counter() - t0
        if progress:
            progress(f"level {i + 1}/{n}: objective {r.objective.value:.6g} ({seconds[i]:.1f} s)")
        return r
    for i in reversed(range(n)):
        solved[i] = timed(i, first if i == n - 1 else [_design(solved[i + 1])])  # type: ignore[arg-type]
    done: list[Result] = solved  # type: ignore[assignment]
    for i in range(n):
        j = dominator(done, i)
        if j is None:
            continue
        seeds = [_design(done[k]) for k in dict.fromkeys((i - 1, i + 1, j)) if 0 <= k < n]
        again = timed(i, seeds)
        resolved[i] = True
        if again.objective.value < done[i].objective.value:
            done[i] = again
    return done, resolved, seconds


def dominator(solved: Sequence[Result], i: int) -> int | None:
    """The tighter level (index < i) with the lowest objective, if it beats level i's by ``DOMINANCE_RTOL``."""
    if i == 0:
        return None
    j = min(range(i), key=lambda k: solved[k].objective.value)
    return j if solved[j].objective.value < solved[i].objective.value * (1 - DOMINANCE_RTOL) else None


# ---------------------------------------------------------------------- tracing a front
def check_levels(study: StudyLike, metric: Metric, levels: Any, points: Any) -> tuple[tuple[float, ...] | None, int]:
    """``levels`` (None, or 2 to ``MAX_POINTS`` distinct numbers above the
    metric's floor, in its unit) and ``points`` (None, or 2 to ``MAX_POINTS``;
    not with levels), checked for ``Study.front``."""
    call = "Study.front"
    if levels is not None and points is not None:
        raise argument_error(call, "points", "give levels or points, not both (points spreads the default levels)")
    points = POINTS if points is None else arguments.integer(call, "points", points, 2, MAX_POINTS)
    if levels is None:
        return None, points
    floor = metric.floor(study)
    levels = arguments.numbers(call, "levels", levels, floor, 1e15, metric.axis(study)[1], MAX_POINTS, min_length=2)
    if len(set(levels)) != len(levels):
        raise argument_error(call, "levels", f"a level is given twice: {sorted(levels)}")
    return tuple(sorted(levels)), len(levels)


def trace(study: StudyLike, metric: Metric, levels: tuple[float, ...] | None, points: int, workers: int,
          progress: Callable[[str], None] | None = None) -> Front:
    """The front of ``study`` against ``metric`` (checked by the caller,
    ``Study.front``): each level's study built (so validated) before any
    solve; the loose end and bisection first where ``levels`` is None."""
    t0 = time.perf_counter()
    at = {lv: study.with_overrides(metric.bounded(lv)) for lv in levels or ()}
    structures = runner.Structures()

    def optimum(s: StudyLike, seeds: list[dict[str, float]]) -> Result:
        spec = (s.seeded([*seeds]) if seeds else s).spec
        # the levels share one NLP (the limits and bounds are its parameters): built once, like a sweep's cases
        return summarise(runner.optimise(spec, workers, nlp=structures.nlp(spec, structure_key(spec.canonical, spec))))

    def say(line: str) -> None:
        if progress:
            progress(line)
    nominal = optimum(study, [])
    say(f"nominal optimum: objective {nominal.objective.value:.6g}")
    baseline_objective = nominal.objective.baseline_value
    if levels is None:
        loose_study = study.with_overrides(metric.loose() or {})
        loose = nominal if metric.loose() is None else optimum(loose_study, [_design(nominal)])
        loose_level = _measured(metric, loose, study if metric.loose() is None else
                                study.with_overrides(metric.bounded(1.0)))
        floor = metric.floor(study)
        if not loose_level > floor:
            raise NoFeasibleStart(f"the {metric.name} at the optimum with it loose is {loose_level:g}, "
                                  f"not above {floor:g}: no front to trace")
        say(f"loose end: {metric.name} {loose_level:.6g} at the optimum with it {'off' if metric.loose() else 'as given'}")
        lo, hi, seeds = floor, loose_level, [_design(loose)]
        for _ in range(BISECTION_STEPS):
            mid = (lo + hi) / 2
            try:
                r = optimum(study.with_overrides(metric.bounded(mid)), seeds)
                beats = r.objective.value < baseline_objective * (1 - DOMINANCE_RTOL)
            except NoFeasibleStart:
                r, beats = None, False
            say(f"bisection: {metric.name} <= {mid:.6g}: {'beats' if beats else 'does not beat'} the baseline")
            if beats and r is not None:
                hi, seeds = mid, [_design(r), _design(loose)]
            else:
                lo = mid
        levels = tuple(float(v) for v in np.linspace(hi, loose_level, points))
        at = {lv: study.with_overrides(metric.bounded(lv)) for lv in levels}
        first = [_design(loose)]
        rule = (f"default levels: {points} from the tight end {hi:.6g} (the smallest level whose optimum beats the "
                f"baseline, bisection in {BISECTION_STEPS} steps above {floor:g}) to the loose end "
                f"{loose_level:.6g} (the {metric.name} at the optimum with it "
                f"{'off' if metric.loose() else 'as given'})")
    else:
        first = [_design(nominal)]
        rule = f"levels given: {', '.join(f'{v:g}' for v in levels)}"
    solved, resolved, seconds = passes(len(levels), lambda i, seeds: optimum(at[levels[i]], seeds), first, say)
    loosest = at[levels[-1]]
    damper = _damper(study, metric, baseline_objective)
    front_points = []
    for i, (lv, r) in enumerate(zip(levels, solved)):
        measured = _measured(metric, r, at[lv])
        front_points.append(FrontPoint(
            level=lv, objective=r.objective.value, improvement_pct=r.improvement_pct[r.objective.metric],
            metric=measured, verified=r.verified,
            conclusive=bool(r.search is not None and r.search.conclusive), dominated=dominator(solved, i) is not None,
            resolved=resolved[i], seconds=seconds[i], design=_design(r), result=r,
            damper_objective=_damper_at(damper, measured)))
    for i, p in enumerate(front_points):
        if p.dominated:
            log.warning("%s: front against %s: the point at level %g is still dominated after pass 2 (objective "
                        "%.7g, a tighter level has %.7g)", study.name, metric.name, p.level, p.objective,
                        min(q.objective for q in front_points[:i]))
    thesis = None
    if study.spec.reference.get("optimum"):
        t = loosest.evaluate("thesis")
        thesis = Marker(label="thesis design", metric=_measured(metric, t, loosest), objective=t.objective.value,
                        improvement_pct=t.improvement_pct[t.objective.metric])
    label, unit = metric.axis(study)
    return Front(
        study=study.name, metric=metric.name, metric_label=label, unit=unit, damper=damper,
        objective_metric=nominal.objective.metric, objective_label=_objective_label(nominal), levels_rule=rule,
        points=front_points,
        baseline=Marker(label="baseline", metric=metric.baseline_of(solved[-1]), objective=baseline_objective,
                        improvement_pct=0.0),
        nominal=Marker(label="nominal optimum", metric=_measured(metric, nominal, loosest),
                       objective=nominal.objective.value,
                       improvement_pct=nominal.improvement_pct[nominal.objective.metric]),
        thesis=thesis, seconds=time.perf_counter() - t0, workers=workers, study_config=study.canonical())


def _damper(study: StudyLike, metric: Metric, baseline_objective: float) -> list[Marker]:
    """Where ``study`` tunes b12 (and the metric is defined for a plain
    damper): the conventional damper's own curve, its objective against the
    metric at ``DAMPER_POINTS`` rates b12 geometric over the tuned range, each
    the same evaluation as the study's baseline at that rate."""
    quantity = metric.quantity(study)
    spec = study.spec
    if not spec.b12_tuned or quantity is None:
        return []
    obj = spec.objective
    f = obj.band_grid(DAMPER_BAND_POINTS)
    out = []
    for b12 in np.geomspace(*study.tuned["b12"], DAMPER_POINTS):
        values = {**spec.values, "b12": float(b12)}
        damper = ResponseFunction.of_baseline(values, spec.vehicle, spec.model.includes_spring)
        at = lambda freqs: damper([], freqs)  # noqa: E731
        value = quantity.of_damper(at, values)
        if value is None:  # the metric means nothing for a plain damper (a decoupler's travel)
            return []
        objective = obj.value(at(f).magnitude(obj.metric), f)
        out.append(Marker(label=f"b12 = {b12:.5g} N·s/m", metric=value, objective=objective,
                          improvement_pct=100 * (1 - objective / baseline_objective), b12=float(b12)))
    return out


def _damper_at(damper: list[Marker], metric: float) -> float | None:
    """The damper's best objective with its metric at most ``metric`` (its own
    ε-constraint front, the curve linear between its rates); None without a
    curve or below its smallest metric."""
    pts = [(m.metric, m.objective) for m in damper if m.metric is not None]
    if not pts or metric < min(m for m, _ in pts):
        return None
    best = min(o for m, o in pts if m <= metric)
    for (m0, o0), (m1, o1) in zip(pts, pts[1:]):
        if (m0 - metric) * (m1 - metric) < 0:  # the segment crosses the level
            best = min(best, o0 + (o1 - o0) * (metric - m0) / (m1 - m0))
    return best


def _measured(metric: Metric, r: Result, bounded: StudyLike) -> float:
    """The metric at ``r``'s design: as ``r`` reports it, else (a kind a study
    reports only where it bounds it) from ``bounded``, a study that bounds it,
    evaluated there."""
    value = metric.measure(r)
    if value is None:
        value = metric.measure(bounded.evaluate(_design(r)))
    if value is None or not math.isfinite(value):
        raise ValueError(f"{metric.name} is not measured on {r.study}")  # a kind checked by refusal always is
    return float(value)
