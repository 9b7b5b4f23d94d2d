"""IPOPT's KKT solver: the arrowhead solver (``dampopt.optimise.kkt``) against MUMPS,
side by side on the same multistarts, in one run.

    python benchmarks/linear_solver.py [CONFIG ...] [--seeds 4]

For each study and seed, the multistart as ``dampopt run`` runs it, on one
core so that the times compare, with each solver in turn (alternating, so
that drift in the machine's speed hits both alike). Prints the wall time,
IPOPT iterations per start, the starts at the best optimum (within 0.01 % of
the best either found) and the time ratio MUMPS / arrowhead.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from _studies import load_studies

from dampopt.optimise.multistart import solve_starts
from dampopt.optimise.problem import SAME_OPTIMUM_RTOL, StudyFunctions
from dampopt.optimise.runner import Grids, study_nlp

SOLVERS = ("mumps", "arrow")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("configs", nargs="*", default=["configs/modelA.yaml"])
    ap.add_argument("--seeds", type=int, default=4, help="multistarts with seeds seed, seed+1, ...")
    args = ap.parse_args()
    studies = load_studies(args.configs, "linear_solver")
    print(f"{'study':<28}{'solver':<8}{'wall s':>8}{'its/start':>10}{'at best':>9}{'succeeded':>10}{'best':>12}")
    for path, study in zip(args.configs, studies):
        fns, grids = StudyFunctions(study), Grids(study)
        nlps = {ls: study_nlp(fns, grids, ls) for ls in SOLVERS}
        wall = dict.fromkeys(SOLVERS, 0.0)
        records: dict[str, list] = {ls: [] for ls in SOLVERS}
        for seed in range(study.multistart.seed, study.multistart.seed + args.seeds):
            for ls in SOLVERS:
                t0 = time.perf_counter()
                recs, _ = solve_starts(nlps[ls], study.multistart.starts, seed, study.multistart.screen_factor, workers=1)
                wall[ls] += time.perf_counter() - t0
                records[ls] += recs
        best = min(r.objective for rs in records.values() for r in rs if r.violation <= 1e-6)
        for ls in SOLVERS:
            rs = records[ls]
            at = sum(1 for r in rs if r.violation <= 1e-6 and r.objective <= best * (1 + SAME_OPTIMUM_RTOL))
            own = min(r.objective for r in rs if r.violation <= 1e-6)
            print(f"{study.name:<28}{ls:<8}{wall[ls]:>8.2f}{np.mean([r.iterations for r in rs]):>10.1f}"
                  f"{f'{at}/{len(rs)}':>9}{f'{sum(r.success for r in rs)}/{len(rs)}':>10}{own:>12.6g}")
        print(f"{study.name:<28}time ratio mumps/arrow {wall['mumps'] / wall['arrow']:.2f}", flush=True)


if __name__ == "__main__":
    main()
