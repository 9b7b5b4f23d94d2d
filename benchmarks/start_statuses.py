"""How starts end: IPOPT's return statuses and the best optimum per seed.

    python benchmarks/start_statuses.py CONFIG [CONFIG ...] [--seeds 2] [--starts 32] [--linear-solver mumps]

For each study, the multistart as ``dampopt run`` runs it (all cores) for
seeds seed, seed+1, …: the count of each IPOPT status over all final starts,
the best feasible optimum of each seed and the wall time. Run it from a
checkout of another commit (its own ``src`` first on ``PYTHONPATH``) to
compare versions on the same studies, or with ``--linear-solver`` to compare
IPOPT's KKT solvers (``dampopt.optimise.kkt``).
"""

from __future__ import annotations

import argparse
import collections
import time

from _studies import load_studies

from dampopt.optimise import kkt
from dampopt.optimise.multistart import default_workers, solve_starts
from dampopt.optimise.problem import StudyFunctions
from dampopt.optimise.runner import Grids, study_nlp


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("configs", nargs="+")
    ap.add_argument("--seeds", type=int, default=2, help="multistarts with seeds seed, seed+1, ...")
    ap.add_argument("--starts", type=int, default=None, help="starts per multistart (default: the config's)")
    ap.add_argument("--linear-solver", choices=kkt.LINEAR_SOLVERS, default="auto", help="IPOPT's KKT solver")
    args = ap.parse_args()
    studies = load_studies(args.configs, "start_statuses")
    total: collections.Counter = collections.Counter()
    for path, study in zip(args.configs, studies):
        nlp = study_nlp(StudyFunctions(study), Grids(study), args.linear_solver)
        statuses: collections.Counter = collections.Counter()
        bests = []
        t0 = time.perf_counter()
        for seed in range(study.multistart.seed, study.multistart.seed + args.seeds):
            records, _ = solve_starts(nlp, args.starts or study.multistart.starts, seed, study.multistart.screen_factor,
                                      workers=default_workers())
            statuses.update(r.status for r in records)
            bests.append(min((r.objective for r in records if r.violation <= 1e-6), default=float("nan")))
        total.update(statuses)
        failed = sum(n for s, n in statuses.items() if s != "Solve_Succeeded")
        print(f"{path}: {sum(statuses.values())} starts, {failed} not Solve_Succeeded {dict(statuses)}; "
              f"best per seed {[f'{b:.6g}' for b in bests]}; {time.perf_counter() - t0:.1f} s", flush=True)
    print(f"all: {dict(total)}")


if __name__ == "__main__":
    main()
