"""A front two ways, side by side: ``Study.front`` against each level optimised on its own.

    python benchmarks/front_points.py [--config configs/modelA.yaml] [--metric mL]
                                      [--levels 0.1,0.3,0.5,0.7,1.0] [--repeat 3]

* front: ``Study.front(metric, levels, workers=1)``, the levels sharing one
  NLP, each seeded from its looser neighbour, dominated points re-solved
  (what dampopt ships; its nominal optimum included in its time);
* independent: each level's study (``Study.with_overrides`` at the level)
  optimised cold, ``optimise(workers=1)``, one after another, plus the
  nominal optimum, so both compute the same designs.

One core each, BLAS pinned to one thread, interleaved repetitions, medians.
Prints the time per point of each and their ratio, and, per level, whether
the front's objective is at most the independent one's (1e-6 relative): a
seeded, shared-NLP front that were faster but worse would prove nothing.
"""

from __future__ import annotations

import _pinned  # noqa: F401 — first: BLAS pinned to one thread before NumPy is imported
import argparse
import statistics
import time
from pathlib import Path

from dampopt import Study
from dampopt.campaign.front import METRICS

ROOT = Path(__file__).resolve().parents[1]


def independent(study: Study, metric: str, levels: list[float]) -> list[float]:
    """The nominal optimum, then every level's cold optimum: the objectives by level."""
    study.optimise(workers=1)
    bounded = METRICS[metric].bounded
    return [study.with_overrides(bounded(lv)).optimise(workers=1).objective.value for lv in levels]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--config", default=str(ROOT / "configs/modelA.yaml"))
    ap.add_argument("--metric", default="mL")
    ap.add_argument("--levels", default="0.1,0.3,0.5,0.7,1.0")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    levels = [float(v) for v in args.levels.split(",")]
    study = Study.from_yaml(args.config)
    study.optimise(workers=1)  # warm: the compiled cache built, imports done
    t_front, t_alone = [], []
    for i in range(args.repeat):
        t = time.perf_counter()
        front = study.front(args.metric, levels=levels, workers=1)
        t_front.append(time.perf_counter() - t)
        t = time.perf_counter()
        alone = independent(study, args.metric, sorted(levels))
        t_alone.append(time.perf_counter() - t)
        print(f"repetition {i + 1}: front {t_front[-1]:.2f} s, independent {t_alone[-1]:.2f} s", flush=True)
    n = len(levels)
    a, b = statistics.median(t_front) / n, statistics.median(t_alone) / n
    print(f"\n{study.name} against {args.metric}, {n} levels, one core each, median of {args.repeat} "
          f"(the nominal optimum in both)")
    print(f"  front (shared NLP, seeded)    {a:6.2f} s a point")
    print(f"  each level on its own, cold   {b:6.2f} s a point   ({b / a:.2f}x the front's)")
    for p, value in zip(front.points, alone):
        print(f"  level {p.level:g}: front {p.objective:.8g}, independent {value:.8g}: "
              f"{'no worse' if p.objective <= value * (1 + 1e-6) else 'WORSE'}")


if __name__ == "__main__":
    main()
