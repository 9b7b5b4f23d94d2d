"""Where a seeded sweep case's time goes, measured in one process.

    OPENBLAS_NUM_THREADS=1 python benchmarks/sweep_case_profile.py [--cases 40]

The first ``--cases`` cases of issue 19's 100-case sweep (Model A, mL limit ×
travel limit, ``sweep_throughput.sweep_file``) are computed in case order by
``campaign.compute.run_case``, as a sweep's worker does (one ``Structures``,
seeds from the earlier cases' optima). The seeded cases after the first ten
run under cProfile; printed are their median time and the mean time per case
of the starts, the exchange (its verifications apart) and ``summarise``
(its road metrics apart), their IPOPT solves by kind (calls, iterations and
milliseconds per case: the cold evidence starts, the seeds solved warm, the
exchange's rounds) and the ``--top`` functions by their own time. cProfile
adds its own overhead to every figure (least to IPOPT's, which is C).
"""

from __future__ import annotations

import _pinned  # noqa: F401 — first: BLAS pinned to one thread before NumPy is imported
import argparse  # noqa: E402
import cProfile  # noqa: E402
import pstats  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).parent))
from sweep_throughput import sweep_file  # noqa: E402

from dampopt.campaign.cases import load_sweep  # noqa: E402
from dampopt.campaign.compute import run_case  # noqa: E402
from dampopt.optimise.problem import NLP  # noqa: E402
from dampopt.optimise.runner import Structures  # noqa: E402

#: (label, the profiled function: file suffix and name)
PARTS = (("starts (solve_starts)", "multistart.py", "solve_starts"),
         ("exchange (Exchange.run)", "exchange.py", "run"),
         ("  of it, verifications", "verify.py", "verify"),
         ("summarise", "postprocess.py", "summarise"),
         ("  of it, road metrics", "postprocess.py", "road_metrics"))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cases", type=int, default=40)
    ap.add_argument("--top", type=int, default=12, help="functions listed by their own time")
    args = ap.parse_args()
    solves: dict[tuple[str, str], list[float]] = {}  # kind -> [calls, iterations, seconds]
    solve, profiled = NLP.solve, False

    def counted(nlp, z0=None, warm=None, stage="full", points=None, t_max=None):
        t0 = time.perf_counter()
        r = solve(nlp, z0, warm, stage, points, t_max)
        if profiled:
            kind = (stage, "warm" if warm is not None else "cold")
            c = solves.setdefault(kind, [0, 0, 0.0])
            c[0], c[1], c[2] = c[0] + 1, c[1] + r.iterations, c[2] + time.perf_counter() - t0
        return r

    NLP.solve = counted  # type: ignore[method-assign]
    mL = [round(float(x), 4) for x in np.linspace(0.1, 1.0, 10)]
    travel = [round(float(x), 4) for x in np.linspace(1.0, 3.0, 10)]
    sweep = load_sweep(sweep_file(Path(tempfile.mkdtemp(prefix="dampopt-profile-")), "big", mL, travel, None))
    structures, optima = Structures(), {}
    profile, seconds = cProfile.Profile(), []
    for case in sweep.cases[:args.cases]:
        seeds = tuple(optima[i] for i in case.seeds if i in optima)
        job = (case.key, case.config, sweep.base, "optimise", None, seeds)
        profiled = bool(case.wave) and case.id >= 10
        if profiled:
            profile.enable()
        _, result, error, s = run_case(structures, job)
        if profiled:
            profile.disable()
            seconds.append(s)
        if error is not None:
            raise SystemExit(f"case {case.id}: {error}")
        optima[case.id] = {name: result["parameters"][name] for name in result["tuned"]}
    stats = pstats.Stats(profile).stats  # (file, line, name) -> (calls, ..., cumulative, ...)
    n = len(seconds)
    print(f"{n} seeded cases profiled: median {np.median(seconds):.3f} s a case (cProfile on)")
    for label, file, name in PARTS:
        total = sum(v[3] for (f, _, fn), v in stats.items() if f.endswith(file) and fn == name)
        print(f"  {label:<28}{1e3 * total / n:>8.1f} ms a case")
    print("IPOPT solves (stage, start)     calls  iterations  ms a case")
    for (stage, start), (calls, iterations, seconds) in sorted(solves.items(), key=lambda kv: -kv[1][2]):
        print(f"  {stage + ', ' + start:<28}{calls / n:>7.2f}{iterations / calls:>12.1f}{1e3 * seconds / n:>11.1f}")
    print(f"the {args.top} functions with the most own time (ms a case)")
    top = sorted(stats.items(), key=lambda kv: -kv[1][2])[:args.top]
    for (f, line, fn), v in top:
        print(f"  {1e3 * v[2] / n:8.2f}  {fn} ({Path(f).name}:{line})")


if __name__ == "__main__":
    main()
