"""Seeded space-filling starts, screened, solved in parallel, one record per start.

Start selection: a Latin hypercube of ``factor × starts`` candidates in the
unit-scaled box; each gets a short IPOPT run (``screen_iterations``) on the
study's NLP with every other grid point (``NLP.coarse``, half the
constraints), and the ``starts`` best (feasible first, then lowest objective
after the short run) are continued to the end on the full grids from where
their short run stopped (IPOPT warm started from its primal–dual point, so no
screening iteration is wasted). Random points of this design space often
leave the decoupler detuned from the band, where descent can end in the
"decoupler switched off" local minimum; twenty iterations tell most of those
apart (screen_factor 3: ≥ 95 % of Model A starts reach the best optimum,
against 74 % unscreened; ``benchmarks/slsqp_vs_ipopt.py``). Screening time is
charged to the starts it selects.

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


def _run(args: tuple[int, np.ndarray, bool, dict | None]) -> tuple[int, dict, float]:
    """A screening run (on the coarse NLP), or a full solve from z0 or
    continued from a screening run's warm state."""
    index, z0, screen, warm = args
    assert _NLPS is not None
    nlp, coarse = _NLPS
    t0 = time.perf_counter()
    if screen:
        result = coarse.solve(z0, screen=True)
    else:
        result = nlp.solve(z0, warm=None if warm is None else nlp.warm_from(coarse, warm))
    return index, result, time.perf_counter() - t0


def default_workers() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


def solve_starts(nlp: NLP, n_starts: int, seed: int, factor: int = 1, workers: int = 1,
                 on_record: Callable[[StartRecord], None] | None = None) -> tuple[list[StartRecord], int]:
    """Screen ``factor·n_starts`` candidates, solve the best ``n_starts``.

    ``on_record`` sees each record as soon as its start finishes. Returns the
    records (by index) and the number of candidates screened.
    """
    global _NLPS
    coarse = nlp.coarse if factor > 1 else None
    # build the IPOPT instances here, once, for the forked workers to inherit
    _ = (coarse.screen_solver, nlp.continue_solver) if coarse else nlp.solver
    _NLPS = (nlp, coarse)
    cand = latin_hypercube(n_starts * max(factor, 1), nlp.n, seed)
    pool = mp.get_context("fork").Pool(workers) if workers > 1 else None

    def run(jobs: list[tuple[int, np.ndarray, bool, dict | None]]) -> Iterator[tuple[int, dict, float]]:
        return pool.imap_unordered(_run, jobs) if pool else map(_run, jobs)

    try:
        if factor > 1:
            short = sorted(run([(i, z, True, None) for i, z in enumerate(cand)]), key=lambda r: r[0])
            order = sorted(range(len(cand)), key=lambda i: (short[i][1]["violation"] > 1e-6,
                                                           short[i][1]["violation"], short[i][1]["objective"]))
            chosen = order[:n_starts]
            jobs = [(k, cand[i], False, short[i][1]["warm"]) for k, i in enumerate(chosen)]
            screen_cost = sum(r[2] for r in short) / n_starts
            screen_iters = {i: short[i][1]["iterations"] for i in chosen}
        else:
            chosen, screen_cost, screen_iters = list(range(n_starts)), 0.0, {}
            jobs = [(k, z, False, None) for k, z in enumerate(cand)]
        records: list[StartRecord] = []
        for k, result, seconds in run(jobs):
            i = chosen[k]
            rec = StartRecord(k, nlp.fns.physical(cand[i]), result["x"], result["status"], result["success"],
                              result["iterations"] + screen_iters.get(i, 0), result["objective"],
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
