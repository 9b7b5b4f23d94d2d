"""Issue 19, item 4: does the search verdict hold on embodiment G?

Model G (configs/embodiments/modelG.yaml) has a small basin, about 1 % of
random starts, that is its best optimum. This runs the study with seeds 1–6
(``--budget N`` sets ``multistart.unscreened``, the unscreened sample's
budget) and prints, per seed, the best objective, whether it is the best
found over all six seeds (to ``--rtol``, relative), the independent sample
and the verdict. The last line is "goal met" iff no seed misses the best
basin while saying "conclusive" (exit status 0; else 1):

    python studies/verdict_check.py [--budget 320] [--workers 2]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from dampopt import Study

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "configs" / "embodiments" / "modelG.yaml"
SEEDS = range(1, 7)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--budget", type=int, help="multistart.unscreened (default: the config's)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--rtol", type=float, default=1e-6, help="a seed found the best basin if within this of it")
    args = ap.parse_args(argv)
    base = Study.from_yaml(CONFIG)
    if args.budget is not None:
        base = base.with_overrides({"multistart.unscreened": args.budget})
    runs, seconds = {}, {}
    for seed in SEEDS:
        t0 = time.perf_counter()
        runs[seed] = base.with_overrides({"multistart.seed": seed}).optimise(workers=args.workers, progress=False)
        seconds[seed] = time.perf_counter() - t0
    best = min(r.objective.value for r in runs.values())
    print(f"{CONFIG.relative_to(ROOT)}, seeds {SEEDS.start}-{SEEDS.stop - 1}, budget "
          f"{runs[SEEDS.start].search.stop.budget} unscreened starts in batches of "
          f"{runs[SEEDS.start].search.stop.batch}, {args.workers} workers; best over the seeds {best:.6g}")
    print(f"{'seed':>4} {'objective':>10} {'best basin':>10} {'sample':>6} {'basins':>6} {'unseen share':>12} "
          f"{'1 % seen':>8} {'stop':>19}  verdict")
    wrong = []
    for seed, r in runs.items():
        se = r.search
        found = r.objective.value <= best * (1 + args.rtol)
        if se.conclusive and not found:
            wrong.append(seed)
        stop = f"{se.stop.reason}, {se.stop.batches}×{se.stop.batch}"
        print(f"{seed:>4} {r.objective.value:>10.6g} {'found' if found else 'MISSED':>10} {se.sample_starts:>6} "
              f"{se.sample_basins:>6} {100 * se.unseen_probability:>11.2f} % {100 * se.seen_probability:>6.0f} % "
              f"{stop:>19}  {'conclusive' if se.conclusive else 'NOT conclusive'}  ({seconds[seed]:.0f} s)")
    print("goal met" if not wrong else
          f"goal NOT met: seed{'s' if len(wrong) > 1 else ''} {', '.join(map(str, wrong))} missed the best basin "
          f"and said conclusive")
    return 1 if wrong else 0


if __name__ == "__main__":
    from script import run

    run(lambda: sys.exit(main()))
