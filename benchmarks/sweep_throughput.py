"""Sweep throughput and the 100-case benchmark, in one run.

    python benchmarks/sweep_throughput.py [--big-cases 100] [--big-starts 32]

1. Starts per second for the same Model A sweep (8 cases: mL limit × travel
   limit, 16 starts each) on the local pool with 1 and 2 workers, on a Dask
   LocalCluster (2 single-threaded worker processes on loopback), and as the
   SciPy SLSQP loop a user would write (finite differences, raw LHS starts,
   serial), with the share of cases where SLSQP finds dampopt's optimum.
2. Issue 19's goal 3 (``--only-goal`` runs this alone): a 100-case sweep
   (10 × 10 grid of mL limit × travel limit, Model A's default search, warm
   starts in waves) on 2 cores, timed beside one default Model A run on one
   core; every case verified with its search evidence; 8 cases, evenly
   spread, against a fresh 64-start run each. (A killed and resumed sweep
   gives the uninterrupted table: tests/test_sweep_warm.py.)
"""

from __future__ import annotations

import _pinned  # noqa: F401 — first: BLAS pinned to one thread before NumPy is imported
import argparse
import json
import os
import signal
import sqlite3
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from slsqp_vs_ipopt import slsqp  # noqa: E402

from dampopt.campaign.cases import load_sweep  # noqa: E402
from dampopt.campaign.compute import run_sweep  # noqa: E402
from dampopt.config.reader import parse_study  # noqa: E402
from dampopt.optimise.multistart import latin_hypercube  # noqa: E402
from dampopt.optimise.problem import StudyFunctions  # noqa: E402
from dampopt.optimise.runner import Grids, study_nlp  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def sweep_file(folder: Path, name: str, mL: list, travel: list, starts: int | None) -> Path:
    """A Model A sweep over mL limit × travel limit (``starts``: screened starts per case, default the study's)."""
    f = folder / f"{name}.yaml"
    search = f"set: {{multistart: {{starts: {starts}}}}}\n" if starts else ""
    f.write_text(f"sweep: {name}\nbase: {ROOT / 'configs/modelA.yaml'}\nmode: optimise\n{search}axes:\n"
                 f"  - {{key: tuned.mL.upper, values: {mL}}}\n"
                 f"  - {{key: constraints.travel_ratio.limit, values: {travel}}}\n")
    return f


def table(db: Path) -> list:
    with sqlite3.connect(db) as c:
        return [(i, json.loads(r)["objective"]["value"], json.loads(r)["parameters"])
                for i, r in c.execute("SELECT key, result FROM cases WHERE status = 'done' ORDER BY key")]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--big-cases", type=int, default=100, help="a square number of cases")
    ap.add_argument("--sample", type=int, default=8, help="cases checked against a fresh 64-start run")
    ap.add_argument("--only-goal", action="store_true", help="part 2 only")
    args = ap.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="dampopt-bench-"))
    if args.only_goal:
        return big_goal(tmp, args.big_cases, args.sample)
    small = load_sweep(sweep_file(tmp, "small", [0.25, 0.5, 0.75, 1.0], [2, 3], 16))
    n_starts = len(small.cases) * 16
    print(f"1. throughput: {len(small.cases)} cases × 16 starts of Model A")
    rows = {}
    for label, kw in (("local pool, 1 worker", {"workers": 1}), ("local pool, 2 workers", {"workers": 2})):
        t0 = time.perf_counter()
        run_sweep(small, tmp / label.replace(" ", "_").replace(",", ""), **kw)
        rows[label] = time.perf_counter() - t0
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, host="127.0.0.1", dashboard_address=None) as cluster:
        t0 = time.perf_counter()
        run_sweep(small, tmp / "dask", 1, executor=cluster.scheduler_address)
        rows["Dask LocalCluster, 2 workers"] = time.perf_counter() - t0
    ref = {i: v for i, v, _ in table(tmp / "local_pool_2_workers" / "sweep.db")}
    t0 = time.perf_counter()
    found = 0
    for case in small.cases:
        study = parse_study(case.config, small.base)
        nlp = study_nlp(StudyFunctions(study), Grids(study))
        best = min((o for o, v, _, _ in (slsqp(nlp, z) for z in latin_hypercube(16, nlp.n, study.multistart.seed)) if v <= 1e-6),
                   default=np.inf)
        found += best <= ref[case.key] * (1 + 1e-3)  # dense-grid value vs optimiser-grid: 0.1 %
    rows["SciPy SLSQP-FD loop, serial"] = time.perf_counter() - t0
    print(f"{'executor':<32}{'wall s':>8}{'starts/s':>10}")
    for label, wall in rows.items():
        print(f"{label:<32}{wall:>8.1f}{n_starts / wall:>10.1f}")
    print(f"SLSQP loop found dampopt's optimum (within 0.1 %) in {found}/{len(small.cases)} cases")

    big_goal(tmp, args.big_cases, args.sample)


def big_goal(tmp: Path, cases: int, sample: int) -> None:
    """Issue 19, item 3: the sweep of ``cases`` (a square: mL limit × travel
    limit, Model A's default search, warm starts on) on 2 cores against one
    default Model A run on one core, measured here; every case verified with
    its search evidence; ``sample`` cases, evenly spread, against a fresh
    64-start run of each."""
    from dampopt import Study

    side = int(round(cases ** 0.5))
    mL = [round(float(x), 4) for x in np.linspace(0.1, 1.0, side)]
    travel = [round(float(x), 4) for x in np.linspace(1.0, 3.0, side)]
    model_a = Study.from_yaml(ROOT / "configs/modelA.yaml")
    model_a.optimise(workers=1)  # the compiled cache warm, as for the sweep's second run
    one = []
    for _ in range(3):
        t0 = time.perf_counter()
        model_a.optimise(workers=1)
        one.append(time.perf_counter() - t0)
    one_s = float(np.median(one))
    big = sweep_file(tmp, "big", mL, travel, None)
    walls = []
    for run in range(2):  # the first run also builds the compiled libraries if the cache lacks them
        t0 = time.perf_counter()
        done = subprocess.run([sys.executable, "-m", "dampopt", "sweep", big, "--out", tmp / f"big{run}",
                               "--quiet", "--workers", "2"], capture_output=True, text=True)
        walls.append(time.perf_counter() - t0)
        assert done.returncode == 0, done.stderr
    wall = walls[-1]
    with sqlite3.connect(tmp / "big1" / "sweep.db") as c:
        results = [json.loads(r) for r, in c.execute("SELECT result FROM cases WHERE status = 'done'")]
    verified = sum(1 for r in results if r["constraints"]["satisfied"] and r["verification"]["exchange"]["converged"]
                   and r["search"]["sample_starts"] >= 1)
    print(f"2. {side * side} cases (mL limit × travel limit, Model A's default search, warm starts) on 2 cores")
    print(f"   one default Model A run, 1 core (Study.optimise, median of 3): {one_s:.2f} s")
    print(f"   the sweep (dampopt sweep --workers 2, whole process, warm cache): {wall:.1f} s "
          f"(first run {walls[0]:.1f} s); {wall / one_s:.1f}× one run: "
          f"{'met' if wall <= 5 * one_s else 'NOT met'} (≤ 5×); ≤ 10 s: {'met' if wall <= 10 else 'NOT met'}")
    print(f"   cases verified (constraints met, exchange converged) with search evidence: {verified}/{len(results)}")
    sweep = load_sweep(big)
    picked = [sweep.cases[round(i)] for i in np.linspace(0, len(sweep.cases) - 1, sample)]
    worst = 0.0
    for case in picked:
        ref = Study.from_yaml(ROOT / "configs/modelA.yaml").with_overrides(
            {**case.label, "multistart.starts": 64}).optimise(workers=2)
        got = next(r for r in results if r["study"] == case.config["study"])
        worst = max(worst, abs(got["objective"]["value"] - ref.objective.value) / ref.objective.value)
    print(f"   {sample} sampled cases against a fresh 64-start run each: largest relative difference {worst:.1e}: "
          f"{'met' if worst <= 1e-6 else 'NOT met'} (≤ 1e-6)")


if __name__ == "__main__":
    main()
