"""The peak refinement of verification: Brent's method (``models.peaks``)
against the golden-section search it replaced, on the same peaks.

    OPENBLAS_NUM_THREADS=1 python benchmarks/refine_cost.py [CONFIG ...] [--repeat 5]

(default configs: configs/modelA.yaml, configs/modelB_relaxed.yaml,
configs/external.yaml). Each study's committed optimum
(results/thesis/<stem>/result.json) is verified with each refinement in
turn, interleaved, one core; printed per study: the response evaluations
per verification, the median time of a verification (``runner.evaluate``:
dense grid, every peak refined, passivity, harshness), and the largest
relative difference of the verified objective and of the measured
constraint values between the two. The golden-section search is the one of
commit 68c793d: 40 iterations of two evaluations each, all peaks together.
"""

from __future__ import annotations

import _pinned  # noqa: F401 — first: BLAS pinned to one thread before NumPy is imported
import argparse  # noqa: E402
import json  # noqa: E402
import time  # noqa: E402
from contextlib import contextmanager  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Callable, Iterator  # noqa: E402

import numpy as np  # noqa: E402

from _studies import load_studies  # noqa: E402
from dampopt.models import peaks  # noqa: E402
from dampopt.optimise import runner  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
INV_PHI = (np.sqrt(5.0) - 1.0) / 2.0


def golden(fun: Callable[[np.ndarray], np.ndarray], f: np.ndarray, y: np.ndarray,
           level: float | None = None, scale: float | None = None) -> peaks.Peaks:
    """The refinement before Brent's: golden section, 40 iterations (``scale`` unused)."""
    f, y = np.asarray(f, dtype=float), np.asarray(y, dtype=float)
    idx = peaks.to_refine(y, level)  # the same peaks as Brent's
    if not len(idx):
        return peaks.Peaks(np.array([np.nan]), np.array([np.nan]))
    a, b = f[np.maximum(idx - 1, 0)], f[np.minimum(idx + 1, len(f) - 1)]
    best_f, best_y = f[idx].copy(), y[idx].copy()
    for _ in range(40):
        c, d = b - INV_PHI * (b - a), a + INV_PHI * (b - a)
        vals = fun(np.concatenate([c, d]))
        yc, yd = vals[:len(c)], vals[len(c):]
        for fx, yx in ((c, yc), (d, yd)):
            better = yx > best_y
            best_f[better], best_y[better] = fx[better], yx[better]
        left = yc >= yd
        b = np.where(left, d, b)
        a = np.where(left, a, c)
    order = np.argsort(-best_y)
    return peaks.Peaks(best_f[order], best_y[order])


#: the modules that refine peaks, each holding its own reference to ``refine``
USERS = ("dampopt.optimise.verify", "dampopt.constraints.travel", "dampopt.constraints.harshness",
         "dampopt.constraints.working_space")


@contextmanager
def refinement(fn: Callable, calls: list[int]) -> Iterator[None]:
    """``fn`` as every module's ``refine``, counting its function evaluations in ``calls``."""
    import importlib

    def counted(fun, f, y, level=None, scale=None):
        def each(q):
            calls[0] += 1
            return fun(q)
        return fn(each, f, y, level, scale)

    modules = [importlib.import_module(m) for m in USERS]
    saved = [m.refine for m in modules]
    for m in modules:
        m.refine = counted
    try:
        yield
    finally:
        for m, r in zip(modules, saved):
            m.refine = r


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("configs", nargs="*", default=["configs/modelA.yaml", "configs/modelB_relaxed.yaml",
                                                   "configs/external.yaml"])
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    studies = load_studies(args.configs, "refine_cost.py")
    print(f"{'study':<16}{'refinement':<14}{'evaluations':>12}{'verify s':>10}{'objective Δ':>13}{'constraints Δ':>15}")
    for study, path in zip(studies, args.configs):
        stored = json.loads((ROOT / "results/thesis" / Path(path).stem / "result.json").read_text())
        x = {t.name: stored["parameters"][t.name] for t in study.tuned}
        times: dict[str, list[float]] = {"golden": [], "brent": []}
        calls: dict[str, list[int]] = {"golden": [0], "brent": [0]}
        out = {}
        runner.evaluate(study, x)  # the study's functions and maps built once, for both
        for rep in range(args.repeat):
            for name, fn in (("golden", golden), ("brent", peaks.refine)):
                with refinement(fn, calls[name]):
                    t0 = time.perf_counter()
                    out[name] = runner.evaluate(study, x).verification
                    times[name].append(time.perf_counter() - t0)
        g, b = out["golden"], out["brent"]
        d_obj = abs(g.objective_value - b.objective_value) / abs(g.objective_value)
        d_con = max((abs(g.measured[k].value - b.measured[k].value) / abs(g.measured[k].value)
                     for k in g.measured if g.measured[k].value), default=0.0)
        for name in ("golden", "brent"):
            print(f"{study.name:<16}{name:<14}{calls[name][0] / args.repeat:>12.0f}"
                  f"{float(np.median(times[name])):>10.4f}"
                  + (f"{d_obj:>13.1e}{d_con:>15.1e}" if name == "brent" else ""))


if __name__ == "__main__":
    main()
