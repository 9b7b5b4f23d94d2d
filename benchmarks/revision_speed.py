"""Speed of this checkout against an earlier commit, side by side in one run.

    python benchmarks/revision_speed.py --base REV [--repeats 3] [config ...]

checks REV out into a temporary git worktree (which this script creates and
removes), builds its KKT library, and then times, for each config, the same
jobs in both trees: ``optimise`` (the multistart, the exchange and the
verification, one worker) and ``evaluate`` of the config's reference
optimum, or else of its default values (verification alone), each in a fresh process pinned to one core with
BLAS threads at 1, the two trees alternating (base, head, base, head, …) so
that the machine's drift falls on both. It prints the median wall time of
each and the ratio head/base, with each run's objective, which must agree.
Exit status 2 on bad input.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_CONFIGS = ["configs/modelA.yaml", "configs/modelB_relaxed.yaml", "configs/modelA_road.yaml", "configs/external.yaml"]

#: the job a child process runs: both trees have load_study at the top level and optimise.runner's
#: optimise and evaluate (imported by module name: in older trees dampopt.optimise is a function)
CHILD = r"""
import json, os, sys, time
os.sched_setaffinity(0, {int(sys.argv[3])})
import importlib
import dampopt
runner = importlib.import_module("dampopt.optimise.runner")
study = dampopt.load_study(sys.argv[1])
t0 = time.perf_counter()
if sys.argv[2] == "optimise":
    out = runner.optimise(study, workers=1)
else:
    point = (study.reference or {}).get("optimum") or {t.name: study.values[t.name] for t in study.tuned}
    out = runner.evaluate(study, point)
print(json.dumps({"seconds": time.perf_counter() - t0, "objective": float(out.verification.objective_value)}))
"""


def run(tree: Path, config: str, job: str, core: int) -> dict:
    env = {**os.environ, "PYTHONPATH": str(tree / "src"), "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
           "MKL_NUM_THREADS": "1"}
    done = subprocess.run([sys.executable, "-c", CHILD, str(ROOT / config), job, str(core)], cwd=tree, env=env,
                          capture_output=True, text=True)
    if done.returncode:
        raise RuntimeError(f"{tree.name}: {job} {config} failed:\n{done.stderr[-2000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--base", required=True, help="the commit to compare with")
    ap.add_argument("--repeats", type=int, default=3, help="runs of each job in each tree (default 3)")
    ap.add_argument("--jobs", default="optimise,evaluate", help="comma-separated: optimise, evaluate")
    ap.add_argument("configs", nargs="*", default=DEFAULT_CONFIGS)
    args = ap.parse_args(argv)
    for c in args.configs:
        if not (ROOT / c).is_file():
            print(f"revision_speed: {c}: no such config", file=sys.stderr)
            return 2
    jobs = [j for j in args.jobs.split(",") if j]
    if any(j not in ("optimise", "evaluate") for j in jobs) or args.repeats < 1:
        print("revision_speed: --jobs takes optimise and/or evaluate, --repeats a positive count", file=sys.stderr)
        return 2
    rev = subprocess.run(["git", "rev-parse", "--short", args.base], cwd=ROOT, capture_output=True, text=True)
    if rev.returncode:
        print(f"revision_speed: --base {args.base}: not a commit of this repository", file=sys.stderr)
        return 2
    head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True).stdout.strip()
    core = sorted(os.sched_getaffinity(0))[0]
    with tempfile.TemporaryDirectory(prefix="dampopt-base-") as tmp:
        base = Path(tmp) / "tree"
        subprocess.run(["git", "worktree", "add", "--detach", "-q", str(base), args.base], cwd=ROOT, check=True)
        try:
            subprocess.run([sys.executable, "setup.py", "build_ext", "--inplace"], cwd=base, check=True,
                           capture_output=True)
            print(f"base {rev.stdout.strip()} against head {head} (working tree {ROOT}), one core (#{core}), "
                  f"BLAS threads 1, {args.repeats} alternating runs each; median wall s")
            print(f"{'config':34s} {'job':9s} {'base s':>8s} {'head s':>8s} {'head/base':>9s}  objective (base, head)")
            ratios = []
            for config in args.configs:
                for job in jobs:
                    times: dict[str, list[float]] = {"base": [], "head": []}
                    objective: dict[str, float] = {}
                    for _ in range(args.repeats):
                        for name, tree in (("base", base), ("head", ROOT)):
                            r = run(tree, config, job, core)
                            times[name].append(r["seconds"])
                            objective[name] = r["objective"]
                    b, h = statistics.median(times["base"]), statistics.median(times["head"])
                    ratios.append(h / b)
                    print(f"{config:34s} {job:9s} {b:8.2f} {h:8.2f} {h / b:9.3f}  "
                          f"{objective['base']:.10g}, {objective['head']:.10g}")
            print(f"geometric mean head/base: {statistics.geometric_mean(ratios):.3f}")
        finally:
            subprocess.run(["git", "worktree", "remove", "--force", str(base)], cwd=ROOT, check=False)
    return 0


if __name__ == "__main__":
    sys.exit(main())
