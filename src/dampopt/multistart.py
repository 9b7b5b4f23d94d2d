"""Seeded space-filling starts, screened, solved in parallel, one record per start.

Start selection: a Latin hypercube of ``factor × starts`` candidates in the
unit-scaled box; each gets a short IPOPT run (``screen_iterations``), and the
``starts`` best (feasible first, then lowest objective after the short run)
are solved to the end from their candidate points. Random points of this
design space often leave the decoupler detuned from the band, where descent
can end in the "decoupler switched off" local minimum; twenty iterations tell
most of those apart (screen_factor 3: 97 % of Model A starts reach the best
optimum, against 87 % unscreened; ``benchmarks/``). Screening time is charged
to the starts it selects.

The NLP (its CasADi graph and IPOPT instances) is built once in the parent and
inherited by forked worker processes, so no worker rebuilds it.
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


_NLP: NLP | None = None  # set in the parent before forking workers


def _run(args: tuple[int, np.ndarray, bool]) -> tuple[int, dict, float]:
    index, z0, screen = args
    assert _NLP is not None
    t0 = time.perf_counter()
    result = _NLP.solve(z0, screen=screen)
    return index, result, time.perf_counter() - t0


def default_workers() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


def solve_starts(nlp: NLP, n_starts: int, seed: int, factor: int = 1, workers: int = 1,
                 on_record: Callable[[StartRecord], None] | None = None) -> tuple[list[StartRecord], int]:
    """Screen ``factor·n_starts`` candidates, solve the best ``n_starts``.

    ``on_record`` sees each record as soon as its start finishes. Returns the
    records (by index) and the number of candidates screened.
    """
    global _NLP
    _NLP = nlp
    cand = latin_hypercube(n_starts * max(factor, 1), nlp.n, seed)
    pool = mp.get_context("fork").Pool(workers) if workers > 1 else None

    def run(jobs: list[tuple[int, np.ndarray, bool]]) -> Iterator[tuple[int, dict, float]]:
        return pool.imap_unordered(_run, jobs) if pool else map(_run, jobs)

    try:
        if factor > 1:
            short = sorted(run([(i, z, True) for i, z in enumerate(cand)]), key=lambda r: r[0])
            order = sorted(range(len(cand)), key=lambda i: (short[i][1]["violation"] > 1e-6,
                                                           short[i][1]["violation"], short[i][1]["objective"]))
            chosen = order[:n_starts]
            starts = [cand[i] for i in chosen]
            screen_cost = sum(r[2] for r in short) / n_starts
            screen_iters = {i: short[i][1]["iterations"] for i in chosen}
        else:
            chosen, starts, screen_cost, screen_iters = list(range(n_starts)), list(cand), 0.0, {}
        records: list[StartRecord] = []
        for k, result, seconds in run([(k, z, False) for k, z in enumerate(starts)]):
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
        _NLP = None
    return sorted(records, key=lambda r: r.index), len(cand)


def best_record(records: Iterable[StartRecord], tol: float = 1e-6) -> StartRecord | None:
    """The lowest objective among feasible starts (constraint excess ≤ tol)."""
    feasible = [r for r in records if r.violation <= tol and np.isfinite(r.objective)]
    return min(feasible, key=lambda r: r.objective) if feasible else None
