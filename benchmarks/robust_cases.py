"""A robust study two ways, side by side: the all-cases NLP against a case-exchange loop.

    python benchmarks/robust_cases.py [--config configs/modelA_robust.yaml] [--repeat 3]

* all cases: ``Study.optimise(workers=1)`` on the robust config, every case's
  rows in one NLP (what dampopt ships);
* case exchange: solve with the nominal case, evaluate the design on every
  case, add the worst case not yet in the study, solve again seeded with the
  design so far, until no case left out exceeds the study's worst by more
  than 1e-6 (relative); each solve is the same verified multistart.

One core each, BLAS pinned to one thread, interleaved repetitions, medians;
both must end at the same worst-case objective (to 1e-6 relative).
"""

from __future__ import annotations

import _pinned  # noqa: F401 — first: BLAS pinned to one thread before NumPy is imported
import argparse
import statistics
import time
from pathlib import Path

from dampopt import Study

ROOT = Path(__file__).resolve().parents[1]


def with_cases(study: Study, names: list[str]) -> Study:
    """The robust study with only the cases ``names`` beside the nominal one (as named cases)."""
    config = {k: v for k, v in study.config.items() if k != "cases"}
    named = [{"name": c.name, **c.overrides} for c in study.spec.cases if c.name in names]
    return Study({**config, **({"cases": {"named": named}} if named else {})}, study.path)


def case_exchange(study: Study) -> tuple[float, int, list[str]]:
    """The loop: (worst-case objective on every case, solves, the cases it needed)."""
    active: list[str] = []
    points: list[dict[str, float]] = []
    solves = 0
    while True:
        sub = with_cases(study, active)
        r = (sub.seeded(points) if points else sub).optimise(workers=1)
        solves += 1
        design = {k: r.parameters[k] for k in r.tuned}
        full = study.evaluate(design)
        worst = full.cases.worst
        level = r.objective.value if r.cases else r.objective.value / r.objective.baseline_value
        if full.objective.value <= level * (1 + 1e-6) or worst in active or worst == "nominal":
            return full.objective.value, solves, active
        active.append(worst)
        points = [design]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--config", default=str(ROOT / "configs/modelA_robust.yaml"))
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    study = Study.from_yaml(args.config)
    study.optimise(workers=1)  # warm: the compiled cache built, imports done
    t_all, t_loop = [], []
    for i in range(args.repeat):
        t = time.perf_counter()
        r = study.optimise(workers=1)
        t_all.append(time.perf_counter() - t)
        t = time.perf_counter()
        loop_value, solves, needed = case_exchange(study)
        t_loop.append(time.perf_counter() - t)
        print(f"repetition {i + 1}: all cases {t_all[-1]:.2f} s (worst {r.objective.value:.8f}); case exchange "
              f"{t_loop[-1]:.2f} s, {solves} solves, cases added {needed} (worst {loop_value:.8f})", flush=True)
    same = abs(loop_value - r.objective.value) <= 1e-6 * r.objective.value
    a, b = statistics.median(t_all), statistics.median(t_loop)
    print(f"\n{study.name}: {len(study.spec.cases)} cases, one core each, median of {args.repeat}")
    print(f"  all-cases NLP     {a:6.2f} s")
    print(f"  case exchange     {b:6.2f} s   ({b / a:.2f}x the all-cases NLP)")
    print(f"  the same worst-case objective to 1e-6: {same} ({r.objective.value:.8f} / {loop_value:.8f})")


if __name__ == "__main__":
    main()
