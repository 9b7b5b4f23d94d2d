"""What tunnelling costs and what it finds, with IPOPT's restoration limit and without.

    python benchmarks/tunnelling.py [CONFIG ...] [--repeat 3] [--screen N] [--trajectories K]

For each study (default: Model A, modelB_relaxed, modelB_relaxed_no_harshness
and embodiment G, whose 1.36 % basin only tunnelling finds),
``Study.optimise(workers=1)`` on one core, BLAS pinned, alternately with the
tunnelling solves' restoration-phase limit as shipped
(``problem.TUNNEL_RESTORATION_ITERATIONS``) and unlimited (IPOPT's default),
``--repeat`` times each: the median run and tunnelling times, the tunnelling
solves' IPOPT statuses, the iterations of each solve that found a design below
the level, and the optimum. The two must find the same designs in the same
iterations and the same optimum; the limit only ends the solves that would fail.

``--screen N`` also solves every tunnelling start for N iterations only and
prints where the successful starts rank in their round by how far that short
solve's design is from the level (normalised excess): the lever "screen the
tunnelling points and finish the most promising" keeps a success only if it
ranks near the top. ``--trajectories K`` prints IPOPT's primal infeasibility
every 5 iterations of each successful search and of the first K failed ones
(a rule that stops a search whose infeasibility stalls must spare the
successes).
"""

from __future__ import annotations

import _pinned  # noqa: F401  (BLAS pinned before NumPy)

import argparse
import collections
import statistics
import time
from pathlib import Path

from dampopt import Study
from dampopt.optimise import problem
from dampopt.optimise.problem import FEASIBLE_ATOL

ROOT = Path(__file__).resolve().parents[1]
DEFAULT = ["configs/modelA.yaml", "configs/modelB_relaxed.yaml", "configs/modelB_relaxed_no_harshness.yaml",
           "configs/embodiments/modelG.yaml"]
UNLIMITED = 3_000_000  # IPOPT's default max_resto_iter
SHIPPED = problem.TUNNEL_RESTORATION_ITERATIONS

#: per tunnelling solve: (level, seconds, iterations, status, found a design below the level, short-solve excess,
#: IPOPT's primal infeasibility at each iteration)
LOG: list[tuple[float, float, int, str, bool, float, list[float]]] = []
_solve = problem.NLP.solve


def _short_excess(nlp: problem.NLP, z0, t_max: float, iterations: int) -> float:
    """How far a tunnelling solve stopped after ``iterations`` ends from the level (normalised):
    max(objective²/level − 1, constraint excess)."""
    full, problem.TUNNEL_ITERATIONS = problem.TUNNEL_ITERATIONS, iterations
    built = nlp._solvers.pop(("tunnel", False), None)
    try:
        r = _solve(nlp, z0, stage="tunnel", t_max=t_max)
    finally:
        problem.TUNNEL_ITERATIONS = full
        nlp._solvers.pop(("tunnel", False), None)
        if built is not None:
            nlp._solvers[("tunnel", False)] = built
    return max((r.objective / nlp.baseline_peak) ** 2 / t_max - 1, r.violation)


def _logged(screen: int):
    def solve(self, z0=None, warm=None, stage="full", points=None, t_max=None):
        t0 = time.perf_counter()
        r = _solve(self, z0, warm, stage, points, t_max)
        if stage == "tunnel":
            seconds = time.perf_counter() - t0
            ok = r.success and r.violation <= FEASIBLE_ATOL and r.warm.x[-1] <= t_max * (1 + FEASIBLE_ATOL)
            inf_pr = list(self.solver("tunnel").stats().get("iterations", {}).get("inf_pr", []))
            excess = _short_excess(self, z0, t_max, screen) if screen else float("nan")
            LOG.append((t_max, seconds, r.iterations, r.status, ok, excess, inf_pr))
        return r
    return solve


def run(config: str, limit: int, screen: int = 0) -> dict:
    problem.TUNNEL_RESTORATION_ITERATIONS = limit
    problem.NLP.solve = _logged(screen)
    LOG.clear()
    try:
        study = Study.from_yaml(ROOT / config)
        t0 = time.perf_counter()
        res = study.optimise(workers=1)
        wall = time.perf_counter() - t0
    finally:
        problem.NLP.solve = _solve
        problem.TUNNEL_RESTORATION_ITERATIONS = SHIPPED
    found = [(i, e[2]) for i, e in enumerate(LOG) if e[4]]
    ranks = []
    if screen:  # each success's rank in its round (same level) by its short solve's excess, 1 = closest
        for i, _ in found:
            level = LOG[i][0]
            peers = sorted(j for j, entry in enumerate(LOG) if entry[0] == level)
            order = sorted(peers, key=lambda j: LOG[j][5])
            ranks.append(f"{order.index(i) + 1} of {len(peers)}")
    return {"wall": wall, "tunnel": sum(e[1] for e in LOG), "solves": len(LOG), "objective": res.objective.value,
            "statuses": collections.Counter(e[3] for e in LOG), "found": [n for _, n in found], "ranks": ranks,
            "inf_pr": [(e[4], e[6]) for e in LOG]}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("configs", nargs="*", default=DEFAULT)
    ap.add_argument("--repeat", type=int, default=3, help="runs of each variant, interleaved (median)")
    ap.add_argument("--screen", type=int, default=0, metavar="N",
                    help="rank the successful starts by a solve of N iterations (0: not)")
    ap.add_argument("--trajectories", type=int, default=0, metavar="K",
                    help="print the infeasibility of the successful searches and of K failed ones")
    args = ap.parse_args()
    print(f"tunnelling solves' restoration limit: {SHIPPED} successive iterations (shipped) against "
          f"unlimited; one core, median of {args.repeat}")
    for config in args.configs:
        run(config, SHIPPED)  # warm-up: the compiled library, the baseline's caches
        runs: dict[int, list[dict]] = {SHIPPED: [], UNLIMITED: []}
        for _ in range(args.repeat):
            for limit in runs:
                runs[limit].append(run(config, limit))
        print(f"\n{config}")
        for limit, rs in runs.items():
            r = rs[0]
            print(f"  {'shipped  ' if limit == SHIPPED else 'unlimited'}: run {statistics.median(x['wall'] for x in rs):.2f} s, "
                  f"tunnelling {statistics.median(x['tunnel'] for x in rs):.2f} s in {r['solves']} solves, "
                  f"optimum {r['objective']:.9g}; below the level: {len(r['found'])} "
                  f"(iterations {r['found']}); statuses {dict(r['statuses'])}")
        a, b = runs[SHIPPED][0], runs[UNLIMITED][0]
        same = a["found"] == b["found"] and abs(a["objective"] - b["objective"]) <= 1e-12 * abs(b["objective"])
        ratio = statistics.median(x["wall"] for x in runs[SHIPPED]) / statistics.median(x["wall"] for x in runs[UNLIMITED])
        print(f"  run time shipped / unlimited: {ratio:.2f}; same successes and optimum: {'yes' if same else 'NO'}")
        if args.screen:
            s = run(config, UNLIMITED, args.screen)
            print(f"  screened for {args.screen} iterations, the successes rank {s['ranks'] or 'none'} in their rounds")
        if args.trajectories:
            print("  primal infeasibility every 5 iterations (shipped limit):")
            failed = [inf for ok, inf in a["inf_pr"] if not ok][:args.trajectories]
            for label, inf in [("found", inf) for ok, inf in a["inf_pr"] if ok] + [("failed", inf) for inf in failed]:
                print(f"    {label:6s} {len(inf):2d} iterates: {' '.join(f'{v:.0e}' for v in inf[::5])}")


if __name__ == "__main__":
    main()
