"""Where a sweep's wall time goes, from its store's timestamps: the 100-case
Model A sweep of ``sweep_throughput`` run as ``dampopt sweep --workers 2``
(whole processes, warm cache), optionally interleaved with another
checkout's code.

    python benchmarks/sweep_timeline.py [--runs 3] [--against OTHER_CHECKOUT] [--grid 25 40] [--no-warm-up]

For each run: the wall time; from the process start to the first claim
(import, the sweep read, the first structure built); the case span (first
claim to last finish) and the share of it the two workers were idle (1 −
Σ case seconds ÷ (2 × span)); and from the last finish to the process's
end (the report, its plots, the exit). ``--against`` runs the same sweep
with ``PYTHONPATH=OTHER_CHECKOUT/src`` before each run of this one (build
its arrow library first: ``python setup.py build_ext --inplace`` there), so
that the machine's drift falls on both alike; the medians and each pair's
difference are printed, and whether the two give the same table (every
case's objective and parameters, bit for bit). ``--grid`` sets the mL and
travel limits' counts (25 40: the 1000-case sweep); ``--no-warm-up`` skips
each code's first, uncounted run (the compiled cache already warm).
"""

from __future__ import annotations

import _pinned  # noqa: F401 — first: BLAS pinned to one thread before NumPy is imported
import argparse  # noqa: E402
import os  # noqa: E402
import sqlite3  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).parent))
from sweep_throughput import sweep_file, table  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
WORKERS = 2


def one_run(sweep: Path, out: Path, src: Path) -> dict[str, float]:
    """One whole ``dampopt sweep`` process with ``src`` first on the path, and its store's timeline."""
    env = {**os.environ, "PYTHONPATH": str(src)}
    start = time.time()
    done = subprocess.run([sys.executable, "-m", "dampopt", "sweep", sweep, "--out", out, "--quiet",
                           "--workers", str(WORKERS)], capture_output=True, text=True, env=env)
    end = time.time()
    assert done.returncode == 0, done.stderr
    with sqlite3.connect(out / "sweep.db") as db:
        first, last, busy = db.execute("SELECT MIN(claimed_at), MAX(finished_at), SUM(seconds) FROM cases "
                                       "WHERE status = 'done'").fetchone()
    span = last - first
    return {"wall": end - start, "to_first_claim": first - start, "span": span,
            "idle": 1 - busy / (WORKERS * span), "tail": end - last}


def show(label: str, r: dict[str, float]) -> None:
    print(f"{label:6s} wall {r['wall']:5.2f} s: start to first claim {r['to_first_claim']:.2f} s, cases "
          f"{r['span']:5.2f} s ({100 * r['idle']:.0f} % idle), last finish to exit {r['tail']:.2f} s", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--against", type=Path, help="another checkout, run interleaved with this one")
    ap.add_argument("--grid", type=int, nargs=2, default=(10, 10), metavar=("ML", "TRAVEL"))
    ap.add_argument("--no-warm-up", action="store_true")
    args = ap.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="dampopt-timeline-"))
    mL = [round(float(x), 4) for x in np.linspace(0.1, 1.0, args.grid[0])]
    travel = [round(float(x), 4) for x in np.linspace(1.0, 3.0, args.grid[1])]
    sweep = sweep_file(tmp, "big", mL, travel, None)
    print(f"{len(mL) * len(travel)} cases, {WORKERS} workers", flush=True)
    codes = [("this", ROOT / "src")] + ([("other", args.against.resolve() / "src")] if args.against else [])
    for label, src in codes if not args.no_warm_up else ():  # a first run of each, not counted: the cache filled
        one_run(sweep, tmp / f"warm_{label}", src)
    runs: dict[str, list[dict[str, float]]] = {label: [] for label, _ in codes}
    for i in range(args.runs):
        for label, src in reversed(codes):  # the other checkout first in each pair
            runs[label].append(one_run(sweep, tmp / f"{label}{i}", src))
            show(label, runs[label][-1])
    for label, _ in codes:
        print(f"{label}: median wall {np.median([r['wall'] for r in runs[label]]):.2f} s, idle "
              f"{100 * np.median([r['idle'] for r in runs[label]]):.0f} %, tail "
              f"{np.median([r['tail'] for r in runs[label]]):.2f} s")
    if args.against:
        diffs = [a["wall"] - b["wall"] for a, b in zip(runs["this"], runs["other"])]
        print(f"this − other, pair by pair: {', '.join(f'{d:+.2f}' for d in diffs)} s")
        same = all(table(tmp / f"this{i}" / "sweep.db") == table(tmp / f"other{i}" / "sweep.db")
                   for i in range(args.runs))
        print(f"the same table from both, every case's objective and parameters bit for bit: {same}")


if __name__ == "__main__":
    main()
