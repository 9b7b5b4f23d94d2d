"""A pytest plugin that times the garbage collector in every pytest process
of a run (the controller and each xdist worker): its automatic collections
by generation, the objects alive at the end, and one full collection then
(pytest runs five at a session's end).

    PYTHONPATH=benchmarks python -m pytest -n 2 -p suite_gc; cat /tmp/dampopt-suite-gc/*.txt

Each process writes one line to ``$SUITE_GC_DIR`` (default
/tmp/dampopt-suite-gc), named by its pid.
"""

from __future__ import annotations

import gc
import os
import time
from pathlib import Path

_started: dict[int, float] = {}
_seconds = [0.0, 0.0, 0.0]
_count = [0, 0, 0]


def _timer(phase: str, info: dict) -> None:
    g = info["generation"]
    if phase == "start":
        _started[g] = time.perf_counter()
    else:
        _seconds[g] += time.perf_counter() - _started.pop(g, time.perf_counter())
        _count[g] += 1


gc.callbacks.append(_timer)


def pytest_unconfigure(config) -> None:
    folder = Path(os.environ.get("SUITE_GC_DIR", "/tmp/dampopt-suite-gc"))
    folder.mkdir(parents=True, exist_ok=True)
    alive = len(gc.get_objects())
    t0 = time.perf_counter()
    gc.collect()
    full = time.perf_counter() - t0
    worker = getattr(config, "workerinput", {}).get("workerid", "controller")
    auto = ", ".join(f"gen{g} {_seconds[g]:.2f} s in {_count[g]}" for g in range(3))
    (folder / f"{os.getpid()}.txt").write_text(
        f"{worker}: automatic collections {auto}; {alive} objects at the end, a full collection {full:.2f} s\n")
