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

The NLPs (CasADi graphs and IPOPT instances) are built once in the parent and
inherited by forked worker processes, so no worker rebuilds them.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import queue
import time
from dataclasses import dataclass
from typing import Callable, Iterable

import numpy as np

from .problem import NLP


def latin_hypercube(n_points: int, dim: int, seed: int) -> np.ndarray:
    """n_points in [0, 1]^dim, one per stratum in every coordinate."""
    rng = np.random.default_rng(seed)
    strata = np.stack([rng.permutation(n_points) for _ in range(dim)], axis=1)
    return (strata + rng.random((n_points, dim))) / n_points


@dataclass(frozen=True)
class StartRecord:
    """One start: the candidate it began from (physical values), its result, and
    the cost including its share of screening."""

    index: int
    x0: np.ndarray
    x: np.ndarray
    status: str
    success: bool
    iterations: int
    objective: float
    violation: float
    time_s: float


_NLPS: tuple[NLP, NLP | None] | None = None  # (study NLP, screening NLP), set before forking workers

#: final starts per screening group: 32 starts screen in two groups of 48 candidates
GROUP_STARTS = 16

Screened = list[tuple[int, dict, int]]  # (candidate, warm state, screening iterations), best first


def _screen(job: tuple[int, list[int], np.ndarray, int]) -> tuple[int, Screened, float]:
    """Screen one group of candidates on the coarse NLP: all of them for the
    first half of the screening iterations, the better half (at least
    ``keep``) for the rest; return the best ``keep`` with their states, after
    the index of the group's first start."""
    first, indices, z0s, keep = job
    assert _NLPS is not None and _NLPS[1] is not None
    coarse = _NLPS[1]
    t0 = time.perf_counter()
    results = {i: coarse.solve(z, stage="screen") for i, z in zip(indices, z0s)}
    iterations = {i: r["iterations"] for i, r in results.items()}
    field = _ranked(results)[:max(keep, len(indices) // 2)]
    if coarse.screen_split[1] > 0 and len(field) > keep:
        results = {i: coarse.solve(None, warm=results[i]["warm"], stage="resume") for i in field}
        for i, r in results.items():
            iterations[i] += r["iterations"]
    chosen = [(i, results[i]["warm"], iterations[i]) for i in _ranked(results)[:keep]]
    return first, chosen, time.perf_counter() - t0


def _solve(job: tuple[int, np.ndarray, dict | None]) -> tuple[int, dict, float]:
    """The solve to the end on the study's NLP, from z0 or warm from screening."""
    k, z0, warm = job
    assert _NLPS is not None
    nlp, coarse = _NLPS
    t0 = time.perf_counter()
    result = nlp.solve(z0, warm=None if warm is None else nlp.warm_from(coarse, warm))
    return k, result, time.perf_counter() - t0


def _ranked(results: dict[int, dict]) -> list[int]:
    """Feasible first, then the least excess, then the lowest objective."""
    return sorted(results, key=lambda i: (results[i]["violation"] > 1e-6, results[i]["violation"],
                                          results[i]["objective"]))


def default_workers() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


def solve_starts(nlp: NLP, n_starts: int, seed: int, factor: int = 1, workers: int = 1,
                 on_record: Callable[[StartRecord], None] | None = None) -> tuple[list[StartRecord], int]:
    """Screen ``factor·n_starts`` candidates, solve the best ``n_starts``.

    Candidates are screened in fixed groups (``GROUP_STARTS`` final starts
    each, interleaved rows of the Latin hypercube), each group in one job and
    ranked on its own, so that no worker waits for another between stages
    and the result does not depend on the number of workers. A group's final
    solves are queued as soon as its screening ends, its worse-ranked (longer)
    ones first.

    ``on_record`` sees each record as soon as its start finishes. Returns the
    records (by index) and the number of candidates screened.
    """
    global _NLPS
    coarse = nlp.coarse if factor > 1 else None
    # build the IPOPT instances here, once, for the forked workers to inherit
    if coarse:
        coarse.solver("screen"), coarse.solver("resume", warm=True), nlp.solver("full", warm=True)
    else:
        nlp.solver("full")
    _NLPS = (nlp, coarse)
    cand = latin_hypercube(n_starts * max(factor, 1), nlp.n, seed)
    n_groups = max(1, n_starts // GROUP_STARTS) if coarse else 0
    keeps = [n_starts // n_groups + (g < n_starts % n_groups) for g in range(n_groups)]
    # (first start index, candidates, starts) per group: start indices do not depend on which group ends first
    groups = [(sum(keeps[:g]), list(range(g, len(cand), n_groups)), keeps[g]) for g in range(n_groups)]
    records: list[StartRecord] = []
    pool = mp.get_context("fork").Pool(workers) if workers > 1 else None
    done: queue.SimpleQueue = queue.SimpleQueue()  # the pool's callbacks put results here

    def submit(fn: Callable, job) -> None:
        if pool:
            pool.apply_async(fn, (job,), callback=lambda r: done.put((fn, job, r)), error_callback=done.put)
        else:
            done.put((fn, job, fn(job)))

    def finals(first: int, chosen: Screened, screen_cost: float) -> None:
        """Queue the solves of ``chosen`` (best first) as starts first, first + 1, …,
        the worse-ranked (longer) ones first."""
        for pos in reversed(range(len(chosen))):
            i, warm, iterations = chosen[pos]
            plan[first + pos] = (i, iterations, screen_cost)
            submit(_solve, (first + pos, cand[i], warm))

    plan: dict[int, tuple[int, int, float]] = {}  # start → (candidate, screening iterations, cost)
    try:
        if coarse:
            for first, indices, keep in groups:
                submit(_screen, (first, indices, cand[indices], keep))
        else:
            finals(0, [(i, None, 0) for i in range(n_starts)], 0.0)
        pending = n_groups if coarse else n_starts
        while pending:
            item = done.get()
            if isinstance(item, BaseException):
                raise item
            fn, job, out = item
            pending -= 1
            if fn is _screen:
                first, chosen, seconds = out
                finals(first, chosen, seconds / len(chosen))  # screening time charged to the starts it selected
                pending += len(chosen)
                continue
            k, result, seconds = out
            i, screen_iterations, screen_cost = plan[k]
            rec = StartRecord(k, nlp.fns.physical(cand[i]), result["x"], result["status"], result["success"],
                              result["iterations"] + screen_iterations, result["objective"],
                              result["violation"], seconds + screen_cost)
            records.append(rec)
            if on_record:
                on_record(rec)
    finally:
        if pool:
            pool.terminate()
        _NLPS = None
    return sorted(records, key=lambda r: r.index), len(cand)


def best_record(records: Iterable[StartRecord], tol: float = 1e-6) -> StartRecord | None:
    """The lowest objective among feasible starts (constraint excess ≤ tol)."""
    feasible = [r for r in records if r.violation <= tol and np.isfinite(r.objective)]
    return min(feasible, key=lambda r: r.objective) if feasible else None
