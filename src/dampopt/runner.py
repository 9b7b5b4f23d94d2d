"""The two jobs on a study: optimise it (multistart + verification) or evaluate
given parameters. Both end in a ``Outcome`` that ``report`` turns into files."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from .multistart import StartRecord, best_record, default_workers, solve_starts
from .problem import NLP, SAME_OPTIMUM_RTOL, BaselineResponse, StudyFunctions, band_grid
from .study import Study
from .verify import Verification, verify

MAX_REFINEMENTS = 5


class NoFeasibleStart(RuntimeError):
    """No start reached a feasible point."""


@dataclass
class Outcome:
    study: Study
    mode: str  # "optimise" | "evaluate"
    x: np.ndarray  # tuned values
    verification: Verification
    records: list[StartRecord] = field(default_factory=list)
    wall_s: float = 0.0
    workers: int = 1
    optimiser_grid: dict = field(default_factory=dict)
    refinements: list[dict[str, list[float]]] = field(default_factory=list)
    at_best: int = 0
    candidates: int = 0


class Grids:
    """The optimiser's frequencies (Hz): ``band_points`` over the objective band,
    and the grid (``grid_points`` over its range) within the travel range."""

    def __init__(self, study: Study):
        # a road integral weights low frequencies (G ∝ 1/f²) and the body mode: log spacing
        space = np.geomspace if study.objective.aggregate == "road_rms" else np.linspace
        self.band = space(*study.objective.band_hz, study.band_points)
        rng = study.travel_range_hz
        self.travel = (band_grid(*study.grid_range_hz, study.grid_points, (rng,))
                       if study.travel_limit is not None else None)
        if self.travel is not None:
            self.travel = self.travel[(self.travel >= rng[0]) & (self.travel <= rng[1])]
        self.harshness = (np.geomspace(*study.harshness_band_hz, study.harshness_points)
                          if study.harshness_epsilon is not None else None)

    @property
    def points(self) -> int:
        return len(self.band) + sum(len(g) for g in (self.travel, self.harshness) if g is not None)

    def describe(self) -> dict:
        return {"band_points": int(len(self.band)),
                "travel_points": 0 if self.travel is None else int(len(self.travel)),
                "harshness_points": 0 if self.harshness is None else int(len(self.harshness))}


def _baseline_peak(study: Study, freqs: np.ndarray) -> float:
    return float(BaselineResponse(study).evaluate(freqs)[study.objective.metric].max())


def study_nlp(fns: StudyFunctions, grids: Grids, linear_solver: str = "auto") -> NLP:
    """The NLP ``optimise`` solves: the study's objective, travel and harshness
    grids, normalised by the baseline's peak over the band; IPOPT factorizing
    with ``linear_solver`` (``kkt.LINEAR_SOLVERS``)."""
    study = fns.study
    return NLP(fns, grids.band, grids.travel, _baseline_peak(study, grids.band), study.screen_iterations,
               grids.harshness, linear_solver)


def optimise(study: Study, workers: int | None = None,
             on_record: Callable[[StartRecord], None] | None = None,
             starts: int | None = None) -> Outcome:
    """Multistart IPOPT on the study's NLP, then dense-grid verification with
    refinement of the travel grid where the dense grid finds a violation."""
    t_start = time.perf_counter()
    workers = workers or default_workers()
    fns = StudyFunctions(study)
    grids = Grids(study)
    nlp = study_nlp(fns, grids)
    records, candidates = solve_starts(nlp, starts or study.starts, study.seed, study.screen_factor,
                                       workers, on_record)
    best = best_record(records)
    if best is None:
        raise NoFeasibleStart(f"none of {len(records)} starts reached a feasible point "
                              f"(statuses: {sorted({r.status for r in records})})")
    at_best = sum(1 for r in records if r.violation <= 1e-6
                  and r.objective <= best.objective * (1 + SAME_OPTIMUM_RTOL))
    x, z = best.x, np.asarray([t.to_unit(v) for t, v in zip(study.tuned, best.x)])
    ver = verify(fns, x, grids.points)
    refinements: list[dict[str, list[float]]] = []
    extra = {"travel": grids.travel, "harshness": grids.harshness}
    while ver.worst_hz and len(refinements) < MAX_REFINEMENTS:
        refinements.append(ver.worst_hz)
        for kind, freqs in ver.worst_hz.items():
            extra[kind] = np.unique(np.concatenate([extra[kind], freqs]))
        r = NLP(fns, grids.band, extra["travel"], nlp.baseline_peak, study.screen_iterations,
                extra["harshness"], nlp.linear_solver).solve(z)
        if r["violation"] > 1e-6:
            break
        x, z = r["x"], r["z"]
        ver = verify(fns, x, grids.points)
    desc = grids.describe()
    desc.update({f"{k}_points_after_refinement": int(len(v)) for k, v in extra.items() if v is not None})
    return Outcome(study, "optimise", np.asarray(x), ver, records, time.perf_counter() - t_start,
                   workers, desc, refinements, at_best, candidates)


def evaluate(study: Study, values: dict[str, float]) -> Outcome:
    """Verify given tuned values (every tuned parameter must be given)."""
    t_start = time.perf_counter()
    fns = StudyFunctions(study)
    x = np.array([values[name] for name in fns.names], dtype=float)
    grids = Grids(study)
    ver = verify(fns, x, grids.points)
    return Outcome(study, "evaluate", x, ver, wall_s=time.perf_counter() - t_start,
                   optimiser_grid=grids.describe())
