"""Seeds solved warm against seeds solved cold, on the seeded cases of
issue 19's 100-case sweep (Model A, mL limit × travel limit).

    OPENBLAS_NUM_THREADS=1 python benchmarks/warm_seeds.py [--cases 100]

The cases are computed in case order, one core, as the sweep plans them
(``warm`` defaults: the first wave searched in full, later cases seeded from
their nearest earlier cases' optima). For every seed of every seeded case,
IPOPT solves the case's NLP from the seed twice: cold (μ from 0.1, as every
initial point was solved before) and warm (``NLP.seeded``: the seed as the
primal point, multipliers zero, μ from 1e-5, as ``multistart._solve`` now
does). Printed: the iterations of each (median, 90th percentile, largest),
the share that end at the case's best optimum (within 1e-6), and the cases
whose best only a cold unscreened start found.
"""

from __future__ import annotations

import _pinned  # noqa: F401 — first: BLAS pinned to one thread before NumPy is imported
import argparse  # noqa: E402
import dataclasses  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).parent))
from sweep_throughput import sweep_file  # noqa: E402

from dampopt.campaign.cases import load_sweep, structure_key  # noqa: E402
from dampopt.config.reader import parse_study  # noqa: E402
from dampopt.optimise import runner  # noqa: E402
from dampopt.optimise.multistart import Origin  # noqa: E402
from dampopt.optimise.problem import SAME_OPTIMUM_RTOL  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cases", type=int, default=100, help="a square number of cases")
    args = ap.parse_args()
    side = int(round(args.cases ** 0.5))
    mL = [round(float(x), 4) for x in np.linspace(0.1, 1.0, side)]
    travel = [round(float(x), 4) for x in np.linspace(1.0, 3.0, side)]
    sweep = load_sweep(sweep_file(Path(tempfile.mkdtemp(prefix="dampopt-seeds-")), "big", mL, travel, None))
    structures = runner.Structures()
    optima: dict[int, dict[str, float]] = {}
    its: dict[str, list[int]] = {"cold": [], "warm": []}
    at_best: dict[str, list[bool]] = {"cold": [], "warm": []}
    only_cold = 0
    for case in sweep.cases:
        study = parse_study(case.config, sweep.base)
        seeds = [{t.name: min(max(optima[i][t.name], t.lower), t.upper) for t in study.tuned} for i in case.seeds]
        nlp = structures.nlp(study, structure_key(case.config, study))
        outcome = runner.optimise(dataclasses.replace(study, initial_points=tuple(seeds)), workers=1, nlp=nlp)
        optima[case.id] = dict(zip([t.name for t in study.tuned], outcome.x))
        if not case.wave:
            continue
        best = outcome.basins[0].objective

        def ends_at_best(r) -> bool:
            return r.success and r.violation <= 1e-6 and r.objective <= best * (1 + SAME_OPTIMUM_RTOL)

        seeded_best = False
        for seed in seeds:
            z = np.array([t.to_unit(seed[t.name]) for t in study.tuned])
            for kind, solve in (("cold", lambda: nlp.solve(z)), ("warm", lambda: nlp.solve(warm=nlp.seeded(z)))):
                r = solve()
                its[kind].append(r.iterations)
                at_best[kind].append(ends_at_best(r))
                seeded_best |= kind == "warm" and ends_at_best(r)
        cold_found = any(ends_at_best(r.result) for r in outcome.records if r.origin is Origin.UNSCREENED)
        only_cold += cold_found and not seeded_best
    n = len(at_best["warm"])
    print(f"{n} seeds of {sum(1 for c in sweep.cases if c.wave)} seeded cases")
    print(f"{'seed solved':<12}{'median it':>10}{'90 % it':>9}{'max it':>8}{'at the best':>13}")
    for kind in ("cold", "warm"):
        v = np.array(its[kind])
        print(f"{kind:<12}{np.median(v):>10.0f}{np.percentile(v, 90):>9.0f}{v.max():>8d}"
              f"{sum(at_best[kind]) / n:>13.1%}")
    print(f"cases whose best only a cold unscreened start found (no warm seed): {only_cold}")


if __name__ == "__main__":
    main()
