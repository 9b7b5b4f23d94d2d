"""What the exchange costs: a study's whole optimisation with it and without
it, side by side in one run.

    OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 python benchmarks/exchange_cost.py [CONFIG ...] [--seeds 4] [--workers 1]

For each study and seed, ``runner.optimise`` as ``dampopt run`` runs it
(screened, unscreened and tunnelling starts), once with the exchange and once
with ``exchange=False`` (the best start's grid optimum verified as it is), in
alternating order so that drift in the machine's speed hits both alike. One
worker by default, so that one core is compared with one core. Prints the
wall times, the ratio with/without (the target is ≤ 1.5 for Model A), and
what the exchange bought: the converged objective against the grid one, and
whether the design without it met its constraints to 1e-6.
"""

from __future__ import annotations

import argparse
import os
import time
from dataclasses import replace

from _studies import load_studies

from dampopt.optimise import runner


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("configs", nargs="*", default=["configs/modelA.yaml"])
    ap.add_argument("--seeds", type=int, default=4, help="multistarts with seeds seed, seed+1, ...")
    ap.add_argument("--workers", type=int, default=1)
    args = ap.parse_args()
    studies = load_studies(args.configs, "exchange_cost")
    threads = {k: os.environ.get(k, "unset") for k in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS")}
    print(f"workers {args.workers}; BLAS threads {threads}")
    print(f"{'study':<28}{'seed':>5}{'with s':>9}{'without s':>11}{'ratio':>7}{'objective with':>16}"
          f"{'without':>12}{'feasible without':>18}{'iterations':>11}")
    for study in studies:
        ratios = []
        for k in range(args.seeds):
            s = study.searching(seed=study.multistart.seed + k)
            times, outcomes = {}, {}
            for exchange in ((True, False) if k % 2 == 0 else (False, True)):
                t0 = time.perf_counter()
                outcomes[exchange] = runner.optimise(s, workers=args.workers, exchange=exchange)
                times[exchange] = time.perf_counter() - t0
            w, wo = outcomes[True], outcomes[False]
            ratio = times[True] / times[False]
            ratios.append(ratio)
            print(f"{study.name:<28}{s.multistart.seed:>5}{times[True]:>9.2f}{times[False]:>11.2f}{ratio:>7.2f}"
                  f"{w.verification.objective_value:>16.7g}{wo.verification.objective_value:>12.7g}"
                  f"{'yes' if wo.verification.feasible else 'no':>18}{w.exchange.iterations:>11}")
        ratios.sort()
        print(f"{study.name}: exchange cost ratio with/without, median {ratios[len(ratios) // 2]:.2f} "
              f"(range {ratios[0]:.2f}-{ratios[-1]:.2f}; target <= 1.5)")


if __name__ == "__main__":
    main()
