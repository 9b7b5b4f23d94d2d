"""Seeded space-filling starts, screened, solved in parallel, one record per start.

Start selection: a Latin hypercube of ``factor × starts`` candidates in the
unit-scaled box, screened by short IPOPT runs on the study's NLP with every
other constraint-grid point (``NLP.coarse``), in groups of ``3 × GROUP_STARTS``
candidates: in each group all candidates get half of ``screen_iterations``,
the better half of them the other half, and the group's share of the
``starts`` best (feasible first, then lowest objective) are continued to the
end on the full grids from where screening stopped (IPOPT warm started from
its primal–dual point, so no screening iteration is wasted). Random points
of this design space often leave the decoupler detuned from the band, where
descent can end in the "decoupler switched off" local minimum; twenty
iterations tell most of those apart (screen_factor 3: ≥ 95 % of Model A
starts reach the best optimum, against 74 % unscreened;
``benchmarks/slsqp_vs_ipopt.py``). Screening time is charged to the starts
it selects.

The NLPs (CasADi graphs and IPOPT instances) are built once, here; the jobs
get them as their first argument, the executor's state (``dampopt.executors``),
never from a module global: in this process the object itself, in a pool's
workers what its initialiser gave them (under ``fork`` the objects as they
are, the IPOPT instances built here; under ``forkserver`` and ``spawn`` the
NLPs pickled, CasADi Functions serialised, each worker building the IPOPT
instances it uses from the same graphs). So two multistarts in two threads
of one process do not share anything, and results are the same under every
start method (tests/test_executors.py).

Determinism: a start's point, screening group and index follow from the seed
and the candidate order, and an IPOPT instance carries nothing from one solve
to the next, so each record is a function of its start index alone, whichever
worker solved it after whichever others; records are returned in start order
(``on_record`` sees them in the order they finish). tests/test_determinism.py
holds this on 1 and 2 workers.
"""

from __future__ import annotations

import os
import queue
import time
import enum
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from typing import Callable, Iterator, Sequence

import numpy as np

from .. import executors
from ..executors import Executor
from .problem import FEASIBLE_ATOL, NLP, Solve, WarmState, load_libraries


def latin_hypercube(n_points: int, dim: int, seed: int | tuple[int, ...]) -> np.ndarray:
    """n_points in [0, 1]^dim, one per stratum in every coordinate; ``seed``:
    an int or a tuple of them (``np.random.default_rng``'s entropy)."""
    rng = np.random.default_rng(seed)
    strata = np.stack([rng.permutation(n_points) for _ in range(dim)], axis=1)
    return (strata + rng.random((n_points, dim))) / n_points


class Origin(enum.Enum):
    """Where a start came from."""

    SCREENED = "screened"      # survivor of the screening
    UNSCREENED = "unscreened"  # a plain Latin-hypercube draw, run to its end: the basin estimate's sample
    INITIAL = "initial"        # given by the study (``multistart.initial_points``)
    TUNNELLING = "tunnelling"  # a search below the best objective found (``tunnel``)


@dataclass(kw_only=True, frozen=True)
class StartRecord:
    """One start: the candidate it began from (physical values), where it
    ended (``result``: the design, IPOPT's status, the objective, the excess,
    the active constraints and the primal–dual point the exchange continues
    from), the cost including its share of screening, and where it came from."""

    index: int
    x0: np.ndarray
    result: Solve = field(repr=False, compare=False)
    time_s: float
    origin: Origin = Origin.SCREENED
    #: screening iterations spent on this start before its solve
    screen_iterations: int = 0

    x = property(lambda self: self.result.x, doc="the design reached (physical values)")
    status = property(lambda self: self.result.status, doc="IPOPT's return status")
    success = property(lambda self: self.result.success)
    objective = property(lambda self: self.result.objective, doc="the objective reached (physical)")
    violation = property(lambda self: self.result.violation, doc="the largest design-constraint excess on the grid")
    active = property(lambda self: self.result.active, doc="the constraints active at the end")

    @property
    def iterations(self) -> int:
        """IPOPT iterations, screening included."""
        return self.result.iterations + self.screen_iterations

    @property
    def feasible(self) -> bool:
        """IPOPT converged, and the design meets its constraints on the NLP's grid."""
        return self.success and self.violation <= FEASIBLE_ATOL


#: the jobs' state: (the study NLP, its coarse NLP (screening, tunnelling) or None)
State = tuple[NLP, NLP | None]


def prepare(nlp: NLP, factor: int = 1, tunnelling: bool = False) -> State:
    """The jobs' state for a multistart screening ``factor`` × its starts
    (and tunnelling, which solves its feasibility problems on the coarse NLP)."""
    return nlp, nlp.coarse if factor > 1 or tunnelling else None


def _coarse(state: State) -> NLP:
    """The state's coarse NLP, which screening, tunnelling and the solves warm
    from screening need (``prepare`` makes it for them)."""
    coarse = state[1]
    if coarse is None:
        raise ValueError("the multistart's state has no coarse NLP: prepare it with factor > 1 or tunnelling")
    return coarse


def build_solvers(state: State, screening: bool = False, cold: bool = True, tunnelling: bool = False,
                  seeded: bool = False) -> None:
    """The IPOPT instances the jobs use (screening's with ``screening``, the
    cold solve's with ``cold``, tunnelling's with ``tunnelling``, the given
    points' with ``seeded``), built now:
    before a pool that forks starts its workers, so that each is built once
    and inherited (under spawn and forkserver each worker builds those it uses)."""
    nlp = state[0]
    if screening:
        coarse = _coarse(state)
        coarse.solver("screen"), coarse.solver("resume", warm=True), nlp.solver("full", warm=True)
    if cold:
        nlp.solver("full")
    if tunnelling:
        _coarse(state).solver("tunnel"), nlp.solver("full", warm=True)
    if seeded:
        nlp.solver("full", warm=True)


def make_executor(state: State, workers: int = 1, start_method: str | None = None) -> Executor:
    """The executor of a multistart's jobs: this process for one worker, else
    a local pool of ``workers`` processes started by ``start_method``
    (``executors.START_METHODS``), each given ``state``."""
    return executors.choose("local", workers, state=state, stateful=True, method=start_method, in_process=True)


#: final starts per screening group: 32 starts screen in two groups of 48 candidates
GROUP_STARTS = 16

Screened = list[tuple[int, WarmState, int]]  # (candidate, warm state, screening iterations), best first


def _screen(state: State, job: tuple[int, list[int], np.ndarray, int]) -> tuple[int, Screened, float]:
    """Screen one group of candidates on the coarse NLP: all of them for the
    first half of the screening iterations, the better half (at least
    ``keep``) for the rest; return the best ``keep`` with their states, after
    the index of the group's first start."""
    first, indices, z0s, keep = job
    coarse = _coarse(state)
    t0 = time.perf_counter()
    results = {i: coarse.solve(z, stage="screen") for i, z in zip(indices, z0s)}
    iterations = {i: r.iterations for i, r in results.items()}
    field = _ranked(results)[:max(keep, len(indices) // 2)]
    if coarse.screen_split[1] > 0 and len(field) > keep:
        results = {i: coarse.solve(None, warm=results[i].warm, stage="resume") for i in field}
        for i, r in results.items():
            iterations[i] += r.iterations
    chosen = [(i, results[i].warm, iterations[i]) for i in _ranked(results)[:keep]]
    return first, chosen, time.perf_counter() - t0


def _solve(state: State, job: tuple[int, np.ndarray, WarmState | None, Origin]) -> tuple[int, Solve, float]:
    """The solve to the end on the study's NLP: cold from z0, warm from
    screening (the coarse NLP's state), or for a given point (``INITIAL``:
    an optimum of a neighbouring problem, a sweep's or a front's seed) warm
    from z0 itself, so that it is polished where it is instead of being
    pushed back to the centre by μ = 0.1 (``NLP.seeded``; cold if that fails)."""
    k, z0, warm, origin = job
    nlp = state[0]
    t0 = time.perf_counter()
    if origin is Origin.INITIAL:
        result = nlp.solve(warm=nlp.seeded(z0))
        if not result.success:
            cold = nlp.solve(z0)
            result = replace(cold, iterations=cold.iterations + result.iterations)
    else:
        result = nlp.solve(z0, warm=None if warm is None else nlp.warm_from(_coarse(state), warm))
    return k, replace(result, active=nlp.active_set(result.warm)), time.perf_counter() - t0


def _tunnel(state: State, job: tuple[int, np.ndarray, float]) -> tuple[int, Solve, float]:
    """A feasibility solve with the epigraph bounded by ``level`` (t ≤ level,
    normalised) on the coarse NLP, then, if it found such a design, the solve
    to its optimum on the study's NLP from there. The coarse NLP (every other
    travel and harshness point, the whole band) is a relaxation: its bounded
    problem is solved sooner and more often, and only the polished design
    on the study's grid counts as found (``tunnel``; its measured gain in
    docs/benchmarks.md)."""
    k, z0, level = job
    nlp, coarse = state[0], _coarse(state)
    t0 = time.perf_counter()
    result = coarse.solve(z0, stage="tunnel", t_max=level)
    # a design below the level: IPOPT solved the bounded problem (so its band
    # rows hold too), within the design constraints
    if result.success and result.violation <= FEASIBLE_ATOL and result.warm.x[-1] <= level * (1 + FEASIBLE_ATOL):
        polished = nlp.solve(None, warm=nlp.warm_from(coarse, result.warm))
        polished = replace(polished, iterations=polished.iterations + result.iterations)
        return k, replace(polished, active=nlp.active_set(polished.warm)), time.perf_counter() - t0
    return k, replace(result, active=coarse.active_set(result.warm)), time.perf_counter() - t0


def _ranked(results: dict[int, Solve]) -> list[int]:
    """Feasible first, then the least excess, then the lowest objective."""
    return sorted(results, key=lambda i: (results[i].violation > FEASIBLE_ATOL, results[i].violation,
                                          results[i].objective))


def default_workers() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


@contextmanager
def executor_for(nlp: NLP, workers: int, start_method: str | None = None, factor: int = 1, cold: bool = True,
                 tunnelling: bool = False, seeded: bool = False) -> Iterator[Executor]:
    """The one way a multistart gets its executor: :func:`make_executor` of
    :func:`prepare`'s state for ``nlp`` and ``factor``, its IPOPT instances
    (``cold`` finishes, ``tunnelling``, ``seeded`` given points) built here
    once when the workers share this process's memory (in-process, fork),
    closed at the end."""
    state = prepare(nlp, factor, tunnelling)
    # the compiled libraries found (or built) here, once, before any worker starts
    load_libraries([each for each in state if each is not None])
    with make_executor(state, workers, start_method) as executor:
        if executor.shares_memory:
            build_solvers(state, screening=factor > 1, cold=cold, tunnelling=tunnelling, seeded=seeded)
        yield executor


def unscreened_points(seed: int, batch: int, size: int, dim: int) -> np.ndarray:
    """The unit-scaled points of batch ``batch`` of the unscreened sample: a
    Latin hypercube of ``size`` points on a stream of its own, so a start's
    point follows from the seed, its batch and its place in it, however many
    batches run. Batch 0 is on the stream the whole sample was drawn from
    before it came in batches, so a sample of one batch keeps its points."""
    return latin_hypercube(size, dim, (seed, 1) if batch == 0 else (seed, 1, batch))


def solve_starts(nlp: NLP, n_starts: int, seed: int, factor: int = 1, workers: int = 1,
                 on_record: Callable[[StartRecord], None] | None = None, unscreened: int = 0,
                 initial: tuple[np.ndarray, ...] = (), executor: Executor | None = None) -> tuple[list[StartRecord], int]:
    """Screen ``factor·n_starts`` candidates, solve the best ``n_starts``.

    Candidates are screened in fixed groups (``GROUP_STARTS`` final starts
    each, interleaved rows of the Latin hypercube), each group in one job and
    ranked on its own, so that no worker waits for another between stages
    and the result does not depend on the number of workers. A group's final
    solves are queued as soon as its screening ends, its worse-ranked (longer)
    ones first.

    Beside them, the first batch of the unscreened sample (``unscreened``
    starts, :func:`unscreened_points` batch 0) are solved to the end cold and
    the ``initial`` points (unit-scaled) warm from themselves (``_solve``);
    their records follow the screened ones. Further batches: :func:`solve_unscreened`.

    The jobs run on ``executor`` (one of :func:`executor_for` this ``nlp``
    and ``factor``), or on one made here of ``workers`` processes and closed
    at the end.

    ``on_record`` sees each record as soon as its start finishes. Returns the
    records (by index) and the number of candidates screened.
    """
    cold = [(z, Origin.UNSCREENED) for z in unscreened_points(seed, 0, unscreened, nlp.n)]
    cold += [(np.asarray(z, dtype=float), Origin.INITIAL) for z in initial]
    if executor is None:
        with executor_for(nlp, workers, factor=factor, cold=factor <= 1 or bool(cold), seeded=bool(initial)) as own:
            return _solve_starts(nlp, n_starts, seed, factor, own, on_record, cold, n_starts)
    return _solve_starts(nlp, n_starts, seed, factor, executor, on_record, cold, n_starts)


def solve_unscreened(nlp: NLP, seed: int, batch: int, size: int, first: int, executor: Executor,
                     on_record: Callable[[StartRecord], None] | None = None) -> list[StartRecord]:
    """Batch ``batch`` (≥ 1) of the unscreened sample, ``size`` starts solved
    to the end cold on ``executor`` (the multistart's), numbered from
    ``first``; the records in start order."""
    cold = [(z, Origin.UNSCREENED) for z in unscreened_points(seed, batch, size, nlp.n)]
    return _solve_starts(nlp, 0, seed, 1, executor, on_record, cold, first)[0]


def _solve_starts(nlp: NLP, n_starts: int, seed: int, factor: int, executor: Executor,
                  on_record: Callable[[StartRecord], None] | None, cold: list[tuple[np.ndarray, Origin]],
                  first_cold: int) -> tuple[list[StartRecord], int]:
    """``n_starts`` screened (or, for ``factor`` 1, plain) starts numbered from
    0 and the ``cold`` points (unscreened ones cold, initial ones warm from
    themselves: ``_solve``), numbered from ``first_cold``."""
    coarse = factor > 1
    cand = latin_hypercube(n_starts * max(factor, 1), nlp.n, seed)
    n_groups = max(1, n_starts // GROUP_STARTS) if coarse else 0
    keeps = [n_starts // n_groups + (g < n_starts % n_groups) for g in range(n_groups)]
    # (first start index, candidates, starts) per group: start indices do not depend on which group ends first
    groups = [(sum(keeps[:g]), list(range(g, len(cand), n_groups)), keeps[g]) for g in range(n_groups)]
    records: list[StartRecord] = []
    done: queue.SimpleQueue = queue.SimpleQueue()  # the futures' callbacks put them here as they finish

    def submit(fn: Callable, job) -> None:
        executor.submit(fn, job).add_done_callback(lambda fut: done.put((fn, job, fut)))

    def finals(first: int, chosen: Sequence[tuple[int, WarmState | None, int]], screen_cost: float) -> None:
        """Queue the solves of ``chosen`` (``Screened``, best first; a warm
        state of None: a cold start) as starts first, first + 1, …, the
        worse-ranked (longer) ones first."""
        for pos in reversed(range(len(chosen))):
            i, warm, iterations = chosen[pos]
            origin = Origin.SCREENED if coarse else Origin.UNSCREENED
            plan[first + pos] = (cand[i], iterations, screen_cost, origin)
            submit(_solve, (first + pos, cand[i], warm, origin))

    # start → (unit-scaled start point, screening iterations, cost, origin)
    plan: dict[int, tuple[np.ndarray, int, float, Origin]] = {}
    if coarse:
        for first, indices, keep in groups:
            submit(_screen, (first, indices, cand[indices], keep))
    else:
        finals(0, [(i, None, 0) for i in range(n_starts)], 0.0)
    for k, (z, origin) in enumerate(cold, start=first_cold):
        plan[k] = (z, 0, 0.0, origin)
        submit(_solve, (k, z, None, origin))
    pending = (n_groups if coarse else n_starts) + len(cold)
    while pending:
        fn, job, fut = done.get()
        out = executors.result(fut)  # a job's exception (or a worker lost: one line) is raised here
        pending -= 1
        if fn is _screen:
            first, chosen, seconds = out
            finals(first, chosen, seconds / len(chosen))  # screening time charged to the starts it selected
            pending += len(chosen)
            continue
        k, result, seconds = out
        z0, screen_iterations, screen_cost, origin = plan[k]
        rec = StartRecord(index=k, x0=nlp.fns.physical(z0), result=result, time_s=seconds + screen_cost, origin=origin, screen_iterations=screen_iterations)
        records.append(rec)
        if on_record:
            on_record(rec)
    return sorted(records, key=lambda r: r.index), len(cand)


#: the spread of the tunnelling points around the best design (unit-scaled)
HOP_SIGMA = 0.5


def tunnel(nlp: NLP, below: float, n_starts: int, seed: int, first: int, incumbent: np.ndarray,
           workers: int = 1, on_record: Callable[[StartRecord], None] | None = None,
           round_: int = 0, executor: Executor | None = None) -> list[StartRecord]:
    """Search for a design better than ``below`` (the objective, physical):
    from ``n_starts`` points, IPOPT solves the NLP with its epigraph bounded
    by that level, a feasibility problem whose only solutions lie in better
    basins (the level-set idea of the tunnelling methods, Levy & Montalvo
    1985), each feasible end polished to its local optimum. Half the points
    are a Latin hypercube over the box, half the ``incumbent`` (the best
    design, unit-scaled) perturbed by N(0, ``HOP_SIGMA``) in every coordinate
    (basin hopping's move, Wales & Doye 1997), since better basins often share
    bounds with the best one. Successful starts are new basins; if none
    succeeds, the round is evidence that no design better than ``below`` was
    within reach. Only for epigraph (max) objectives. Records are numbered
    from ``first``; each round (``round_``) draws its own points. The jobs
    run on ``executor`` (as for :func:`solve_starts`), or on one made here
    of ``workers`` processes."""
    if executor is None:
        with executor_for(nlp, workers, cold=False, tunnelling=True) as own:
            return tunnel(nlp, below, n_starts, seed, first, incumbent, workers, on_record, round_, own)
    level = (below / nlp.baseline_peak) ** 2
    hops = n_starts // 2
    rng = np.random.default_rng((seed, 3, round_))
    cand = np.concatenate([latin_hypercube(n_starts - hops, nlp.n, (seed, 2, round_)),
                           np.clip(incumbent + rng.normal(0.0, HOP_SIGMA, (hops, nlp.n)), 0.0, 1.0)])
    records: list[StartRecord] = []
    done: queue.SimpleQueue = queue.SimpleQueue()
    jobs = iter(enumerate(cand))

    def submit_next() -> None:
        i, z = next(jobs, (None, None))
        if i is not None:
            executor.submit(_tunnel, (first + i, z, level)).add_done_callback(done.put)

    # a few jobs ahead of the workers, so that records stream in (in this process too)
    for _ in range(min(len(cand), 2 * executor.capacity())):
        submit_next()
    for _ in cand:
        out = executors.result(done.get())
        submit_next()
        records.append(_record(nlp, out, cand[out[0] - first]))
        if on_record:
            on_record(records[-1])
    return sorted(records, key=lambda r: r.index)


def _record(nlp: NLP, out: tuple[int, Solve, float], z0: np.ndarray) -> StartRecord:
    k, result, seconds = out
    return StartRecord(index=k, x0=nlp.fns.physical(z0), result=result, time_s=seconds, origin=Origin.TUNNELLING)
