"""Sweep throughput and the 100-case benchmark, in one run.

    python benchmarks/sweep_throughput.py [--big-cases 100] [--big-starts 32]

1. Starts per second for the same Model A sweep (8 cases: mL limit × travel
   limit, 16 starts each) on the local pool with 1 and 2 workers, on a Dask
   LocalCluster (2 single-threaded worker processes on loopback), and as the
   SciPy SLSQP loop a user would write (finite differences, raw LHS starts,
   serial), with the share of cases where SLSQP finds dampopt's optimum.
2. A 100-case sweep (10 × 10 grid of mL limit × travel limit, 32 starts each)
   on 2 cores, timed; then the same sweep killed (SIGKILL) part-way and
   resumed, and its final table compared with the uninterrupted one.
"""

from __future__ import annotations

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

from dampopt.campaign.sweep import load_sweep, run_sweep  # noqa: E402
from dampopt.config.reader import parse_study  # noqa: E402
from dampopt.optimise.multistart import latin_hypercube  # noqa: E402
from dampopt.optimise.problem import StudyFunctions  # noqa: E402
from dampopt.optimise.runner import Grids, study_nlp  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def sweep_file(folder: Path, name: str, mL: list, travel: list, starts: int) -> Path:
    f = folder / f"{name}.yaml"
    f.write_text(f"sweep: {name}\nbase: {ROOT / 'configs/modelA.yaml'}\nmode: optimise\n"
                 f"set: {{multistart: {{starts: {starts}}}}}\naxes:\n"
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
    ap.add_argument("--big-starts", type=int, default=32)
    args = ap.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="dampopt-bench-"))
    small = load_sweep(sweep_file(tmp, "small", [0.25, 0.5, 0.75, 1.0], [2, 3], 16))
    n_starts = len(small["cases"]) * 16
    print(f"1. throughput: {len(small['cases'])} cases × 16 starts of Model A")
    rows = {}
    for label, kw in (("local pool, 1 worker", {"workers": 1}), ("local pool, 2 workers", {"workers": 2})):
        t0 = time.perf_counter()
        run_sweep(small, tmp / label.replace(" ", "_").replace(",", ""), quiet=True, **kw)
        rows[label] = time.perf_counter() - t0
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, host="127.0.0.1", dashboard_address=None) as cluster:
        t0 = time.perf_counter()
        run_sweep(small, tmp / "dask", 1, quiet=True, scheduler=cluster.scheduler_address)
        rows["Dask LocalCluster, 2 workers"] = time.perf_counter() - t0
    ref = {i: v for i, v, _ in table(tmp / "local_pool_2_workers" / "sweep.db")}
    t0 = time.perf_counter()
    found = 0
    for case in small["cases"]:
        study = parse_study(case["config"], small["base"])
        nlp = study_nlp(StudyFunctions(study), Grids(study))
        best = min((o for o, v, _, _ in (slsqp(nlp, z) for z in latin_hypercube(16, nlp.n, study.seed)) if v <= 1e-6),
                   default=np.inf)
        found += best <= ref[case["key"]] * (1 + 1e-3)  # dense-grid value vs optimiser-grid: 0.1 %
    rows["SciPy SLSQP-FD loop, serial"] = time.perf_counter() - t0
    print(f"{'executor':<32}{'wall s':>8}{'starts/s':>10}")
    for label, wall in rows.items():
        print(f"{label:<32}{wall:>8.1f}{n_starts / wall:>10.1f}")
    print(f"SLSQP loop found dampopt's optimum (within 0.1 %) in {found}/{len(small['cases'])} cases")

    side = int(round(args.big_cases ** 0.5))
    mL = [round(float(x), 4) for x in np.linspace(0.1, 1.0, side)]
    travel = [round(float(x), 4) for x in np.linspace(1.0, 3.0, side)]
    big = sweep_file(tmp, "big", mL, travel, args.big_starts)
    print(f"2. {side * side} cases × {args.big_starts} starts on 2 cores")
    t0 = time.perf_counter()
    full = subprocess.run([sys.executable, "-m", "dampopt", "sweep", big, "--out", tmp / "full", "--quiet",
                           "--workers", "2"], capture_output=True, text=True)
    wall = time.perf_counter() - t0
    assert full.returncode == 0, full.stderr
    print(f"   uninterrupted: {wall:.1f} s wall, {side * side * args.big_starts / wall:.1f} starts/s")
    p = subprocess.Popen([sys.executable, "-m", "dampopt", "sweep", big, "--out", tmp / "killed", "--quiet",
                          "--workers", "2"], stderr=subprocess.DEVNULL)  # its orphaned workers complain
    db = tmp / "killed" / "sweep.db"
    while True:
        time.sleep(0.2)
        try:
            with sqlite3.connect(db) as c:
                n = c.execute("SELECT COUNT(*) FROM cases WHERE status = 'done'").fetchone()[0]
        except sqlite3.Error:
            n = 0
        if n >= side * side * 2 // 5:
            break
    os.kill(p.pid, signal.SIGKILL)
    p.wait()
    t0 = time.perf_counter()
    resumed = subprocess.run([sys.executable, "-m", "dampopt", "sweep", big, "--out", tmp / "killed", "--quiet",
                              "--workers", "2"], capture_output=True, text=True)
    assert resumed.returncode == 0, resumed.stderr
    same = table(tmp / "killed" / "sweep.db") == table(tmp / "full" / "sweep.db")
    print(f"   killed (SIGKILL) after {n} cases, resumed in {time.perf_counter() - t0:.1f} s; "
          f"final table identical to the uninterrupted run: {same}")
    print(f"   (scratch folder {tmp})")


if __name__ == "__main__":
    main()
