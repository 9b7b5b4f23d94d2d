"""The two jobs on a study: optimise it (multistart + verification) or evaluate
given parameters. Both end in a ``Outcome`` that ``report`` turns into files."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Callable, cast

import numpy as np

from ..errors import InputError, NoFeasibleStart, NonFiniteDesign
from ..constraints import KINDS
from ..study import StudySpec
from .basins import EXCHANGE_WITHIN, Basin, SearchEvidence, SearchStop, StopReason, group, rank
from .exchange import Exchange, Exchanged
from .multistart import Origin, StartRecord, default_workers, executor_for, solve_starts, solve_unscreened, tunnel
from .problem import NLP, SAME_OPTIMUM_RTOL, StudyFunctions
from .verify import Verification, baseline_peak, dense_grid, verify

#: tunnelling looks for designs this much better than the best found (relative) …
TUNNEL_MARGIN = 0.01
#: … in at most this many rounds (a round that finds one starts another below it)
MAX_TUNNEL_ROUNDS = 3


@dataclass(kw_only=True)
class Outcome:
    study: StudySpec
    mode: str  # "optimise" | "evaluate"
    x: np.ndarray  # tuned values
    verification: Verification
    #: every start, in start order (the tunnelling rounds' after the multistart's)
    records: list[StartRecord] = field(default_factory=list)
    wall_s: float = 0.0
    workers: int = 1
    optimiser_grid: dict = field(default_factory=dict)
    at_best: int = 0
    candidates: int = 0
    #: the distinct local optima, best first (the exchanged ones ranked by their converged objective)
    basins: list[Basin] = field(default_factory=list)
    evidence: SearchEvidence | None = None
    #: where the batched unscreened sample stopped
    stop: SearchStop | None = None
    #: the exchange of the reported design (None when it was not run)
    exchange: Exchanged | None = None
    #: tunnelling rounds: the level searched below, starts, how many found a better design
    tunnelling: list[dict] = field(default_factory=list)
    #: the KKT solver IPOPT factorized with (``arrow`` or ``mumps``; None: no NLP was solved)
    linear_solver: str | None = None


class Grids:
    """The optimiser's frequencies (Hz): ``band_points`` over the objective band,
    and each gridded constraint's own (``Quantity.grid_hz``), by its label."""

    def __init__(self, study: StudySpec):
        self.band = study.objective.band_grid(study.grid.band_points)
        self.constraints = {c.label: c.quantity.grid_hz() for c in study.gridded()}

    @property
    def points(self) -> int:
        return len(self.band) + sum(len(g) for g in self.constraints.values())

    def describe(self) -> dict:
        """result.json's ``optimiser_grid``: the points of the band and of each
        gridded kind (0 for the ones result.json always states, where off)."""
        points = {"band_points": int(len(self.band))}
        for kind in KINDS:
            grid = self.constraints.get(kind.label)
            if kind.points_key and (grid is not None or kind.always_reported):
                points[kind.points_key] = 0 if grid is None else int(len(grid))
        return points


def _baseline_peak(fns: StudyFunctions, freqs: np.ndarray) -> float:
    return float(fns.baseline_on(freqs).magnitude(fns.study.objective.metric).max())


def study_nlp(fns: StudyFunctions, grids: Grids, linear_solver: str | None = None, compile: bool = True,
              compile_slots: bool = False) -> NLP:
    """The NLP ``optimise`` solves: the study's objective and constraint
    grids, normalised by the baseline's peak over the band; IPOPT factorizing
    with ``linear_solver`` (``kkt.LINEAR_SOLVERS``; default: the study's),
    evaluating compiled functions with ``compile`` (``NLP``; its exchange's
    slot NLPs too with ``compile_slots``)."""
    study = fns.study
    # several vehicle cases: each case's rows normalised by its baseline's refined peak (what
    # verification divides by), so that the objective is the worst case's ratio
    peaks = tuple(baseline_peak(cf, dense_grid(cf, grids.points), study.objective.metric)
                  for cf in fns.cases) if len(fns.cases) > 1 else None
    return NLP(fns, grids.band, grids.constraints, 1.0 if peaks else _baseline_peak(fns, grids.band),
               study.multistart.screen_iterations, linear_solver or study.linear_solver, compile=compile,
               compile_slots=compile_slots, case_peaks=peaks)


class Structures:
    """The study NLPs built in one process, by the structure of their study:
    what decides the graph (model, vehicle, fixed values, objective, grids,
    which constraints are on), not the numbers the NLP takes as parameters
    (tuned bounds, travel and harshness limits, rod-area ratio). A study of
    a structure met before gets a view of its NLP (``NLP.for_study``): no
    graph built, no library compiled or loaded, no IPOPT instance made
    again. A sweep's workers each hold one, given by their pool's
    initialiser (``campaign.compute``); the caller names the structure."""

    def __init__(self, compile: bool = True):
        self.compile = compile
        self._nlps: dict[str, NLP] = {}

    def nlp(self, study: StudySpec, structure: str) -> NLP:
        """The NLP of ``study``, whose structure ``structure`` names."""
        if structure not in self._nlps:
            # many studies share the exchange's slot NLPs too: their compiled library repays its build
            self._nlps[structure] = study_nlp(StudyFunctions(study), Grids(study), compile=self.compile,
                                              compile_slots=self.compile)
        base = self._nlps[structure]
        return base.for_study(base.fns.for_study(study))

    def __len__(self) -> int:
        return len(self._nlps)


def optimise(study: StudySpec, workers: int | None = None,
             on_record: Callable[[StartRecord], None] | None = None,
             starts: int | None = None, exchange: bool = True, start_method: str | None = None,
             compile: bool = True, nlp: NLP | None = None) -> Outcome:
    """Multistart IPOPT on the study's NLP (screened, unscreened and given
    starts, the unscreened sample in batches until the search is conclusive
    or its budget is spent, then tunnelling below the best), the starts
    grouped into basins,
    the exchange run from the representative of every basin within
    ``EXCHANGE_WITHIN`` of the best (and of any further basin whose grid
    optimum is below the best converged one), and the best converged one
    reported. ``exchange=False`` verifies the best start's design as it is
    (for benchmarks). Every start's point and seed follow from the study
    and its start index, and every choice from the records in start order,
    so the outcome does not depend on ``workers`` or on the order starts
    finish in (docs/results.md, "Determinism"); only ``wall_s``, the
    starts' times and ``workers`` record the run. The starts and the
    tunnelling rounds run on one executor (``multistart.executor_for``):
    this process for one worker, else a pool of ``workers`` processes
    started by ``start_method`` (``executors.START_METHODS``; the same
    results under each). ``compile``: the multistart's NLPs evaluate
    compiled functions (``optimise.compiled``; the same results). ``nlp``:
    the study's NLP as built before (``Structures``), instead of a new one."""
    t_start = time.perf_counter()
    workers = workers or default_workers()
    grids = Grids(study)
    if nlp is None:
        nlp = study_nlp(StudyFunctions(study), grids, compile=compile)
    fns = nlp.fns
    initial = tuple(np.array([t.to_unit(p[t.name]) for t in study.tuned]) for p in study.initial_points)
    ms = study.multistart
    tunnels = bool(nlp.epigraph and ms.tunnelling)
    # one executor for the starts and every tunnelling round: a pool starts once
    with executor_for(nlp, workers, start_method, ms.screen_factor, tunnelling=tunnels,
                      cold=ms.screen_factor <= 1 or bool(ms.unscreened or initial), seeded=bool(initial)) as executor:
        budget, size = ms.unscreened, ms.batch
        records, candidates = solve_starts(nlp, starts or ms.starts, ms.seed, ms.screen_factor,
                                           workers, on_record, min(size, budget), initial, executor)
        basins = group(records)
        batches, sampled = int(budget > 0), min(size, budget)
        evidence = SearchEvidence.of(basins, Origin.UNSCREENED)
        # each decision on the records of the batches so far, in start order
        while sampled < budget and not evidence.conclusive:
            n = min(size, budget - sampled)
            records += solve_unscreened(nlp, ms.seed, batches, n, len(records), executor, on_record)
            basins = group(records)
            evidence = SearchEvidence.of(basins, Origin.UNSCREENED)
            batches, sampled = batches + 1, sampled + n
        stop = SearchStop(batch=size, budget=budget, batches=batches,
                          reason=StopReason.RULE_MET if evidence.conclusive else StopReason.BUDGET_SPENT)
        if not basins:
            why = (f"no fair design within the bounds (the quasi-static damping held at b12 = "
                   f"{study.values['b12']:g} N·s/m as an equality, Rh tuned): " if study.damping_in_nlp else "")
            raise NoFeasibleStart(f"{why}none of {len(records)} starts reached a feasible point "
                                  f"(statuses: {sorted({r.status for r in records})})")
        tunnelling: list[dict[str, float]] = []
        while tunnels and len(tunnelling) < MAX_TUNNEL_ROUNDS:
            below = basins[0].objective * (1 - TUNNEL_MARGIN)
            found = tunnel(nlp, below, ms.tunnelling, ms.seed, len(records),
                           basins[0].representative.result.z, workers, on_record, len(tunnelling), executor)
            records += found
            better = sum(1 for r in found if r.feasible and r.objective <= below)
            tunnelling.append({"below": below, "starts": len(found), "found": better})
            basins = group(records)
            if not better:
                break
    if exchange:
        # a basin's grid optimum is a relaxation of its continuous one (fewer
        # rows), so once the next basin's grid value is no better than the best
        # converged value found, no basin left can beat it
        ex = Exchange(nlp, grids.points)
        best_converged = math.inf
        for b in basins:
            if b.objective > basins[0].objective * (1 + EXCHANGE_WITHIN) and b.objective >= best_converged:
                break
            b.exchanged = ex.run(b.representative.result)
            if b.exchanged.converged:
                best_converged = min(best_converged, b.exchanged.verification.objective_value)
        basins = rank(basins)
        # the best basin is always exchanged (the loop's first), and rank puts the exchanged first
        result = cast(Exchanged, basins[0].exchanged)
        x, ver = result.x, result.verification
    else:
        result = None
        x = basins[0].representative.x
        ver = verify(fns, x, grids.points)
    best = basins[0].representative
    at_best = sum(1 for r in records if r.feasible and r.objective <= best.objective * (1 + SAME_OPTIMUM_RTOL))
    return Outcome(study=study, mode="optimise", x=np.asarray(x), verification=ver, records=records, wall_s=time.perf_counter() - t_start,
                   workers=workers, optimiser_grid=grids.describe(), at_best=at_best, candidates=candidates, basins=basins,
                   evidence=SearchEvidence.of(basins, Origin.UNSCREENED), stop=stop, exchange=result, tunnelling=tunnelling, linear_solver=nlp.linear_solver)


def evaluate(study: StudySpec, values: dict[str, float]) -> Outcome:
    """Verify given tuned values (every tuned parameter must be given)."""
    t_start = time.perf_counter()
    fns = StudyFunctions(study)
    x = np.array([values[name] for name in fns.names], dtype=float)
    grids = Grids(study)
    try:
        ver = verify(fns, x, grids.points)
    except NonFiniteDesign as err:  # the values were given: bad input, not a failed search
        raise InputError(study.path, "tuned values", str(err)) from None
    return Outcome(study=study, mode="evaluate", x=x, verification=ver, wall_s=time.perf_counter() - t_start,
                   optimiser_grid=grids.describe())
