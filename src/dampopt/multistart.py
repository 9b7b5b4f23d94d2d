"""Seeded space-filling starts, screened, solved in parallel, one record per start.

Start selection: a Latin hypercube of ``factor × starts`` candidates in the
unit-scaled box, screened by short IPOPT runs on the study's NLP with every
other constraint-grid point (``NLP.coarse``): all candidates get half of
``screen_iterations``, the better half of them the other half, and the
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
import time
from dataclasses import dataclass
from typing import Callable, Iterable, Iterator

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

Job = tuple[int, np.ndarray, str, dict | None]  # (index, start z0, stage, warm state)


def _run(job: Job) -> tuple[int, dict, float]:
    """One stage of one candidate: screening and its resumption on the coarse
    NLP; the full solve on the study's, from z0 or warm from screening."""
    index, z0, stage, warm = job
    assert _NLPS is not None
    nlp, coarse = _NLPS
    t0 = time.perf_counter()
    if stage == "full":
        result = nlp.solve(z0, warm=None if warm is None else nlp.warm_from(coarse, warm))
    else:
        result = coarse.solve(z0, warm=warm, stage=stage)
    return index, result, time.perf_counter() - t0


def _ranked(results: dict[int, dict]) -> list[int]:
    """Feasible first, then the least excess, then the lowest objective."""
    return sorted(results, key=lambda i: (results[i]["violation"] > 1e-6, results[i]["violation"],
                                          results[i]["objective"]))


def default_workers() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


def solve_starts(nlp: NLP, n_starts: int, seed: int, factor: int = 1, workers: int = 1,
                 on_record: Callable[[StartRecord], None] | None = None) -> tuple[list[StartRecord], int]:
    """Screen ``factor·n_starts`` candidates, solve the best ``n_starts``.

    Screening halves the field: every candidate gets the first half of the
    screening iterations, the better half of them (at least ``n_starts``) the
    rest, and the best ``n_starts`` are solved to the end.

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
    pool = mp.get_context("fork").Pool(workers) if workers > 1 else None

    def run(jobs: list[Job], chunksize: int = 1) -> Iterator[tuple[int, dict, float]]:
        return pool.imap_unordered(_run, jobs, chunksize) if pool else map(_run, jobs)

    try:
        screen_s, screen_iters, warm = 0.0, {i: 0 for i in range(len(cand))}, {}
        if coarse:
            field = list(range(len(cand)))
            rounds = [("screen", max(n_starts, len(cand) // 2))]
            if coarse.screen_split[1] > 0 and rounds[0][1] > n_starts:
                rounds.append(("resume", n_starts))
            for stage, keep in rounds:
                results = {}
                # screening runs take ~5 ms: batches of 4 spare the pool's
                # per-job round trip (~5 % of a multistart's wall time)
                for i, result, seconds in run([(i, cand[i], stage, warm.get(i)) for i in field], chunksize=4):
                    results[i] = result
                    screen_s += seconds
                    screen_iters[i] += result["iterations"]
                    warm[i] = result["warm"]
                field = _ranked(results)[:keep]
            chosen = field
        else:
            chosen = list(range(n_starts))
        screen_cost = screen_s / n_starts  # charged to the starts it selected
        records: list[StartRecord] = []
        # the worse-ranked starts take longer (more iterations left): handing
        # them out first keeps a long one from finishing alone at the end
        jobs = [(k, cand[i], "full", warm.get(i)) for k, i in enumerate(chosen)][::-1]
        for k, result, seconds in run(jobs):
            i = chosen[k]
            rec = StartRecord(k, nlp.fns.physical(cand[i]), result["x"], result["status"], result["success"],
                              result["iterations"] + screen_iters[i], result["objective"],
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
