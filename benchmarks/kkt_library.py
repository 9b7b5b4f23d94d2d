"""This checkout's arrowhead KKT library against another checkout's, side by
side in one process.

    python benchmarks/kkt_library.py --against OTHER_CHECKOUT [CONFIG ...] [--starts 24] [--repeat 5]
    python benchmarks/kkt_library.py --held [CONFIG ...] [--starts 96] [--repeat 12]

(``OTHER_CHECKOUT``: a checkout, such as ``git worktree add /tmp/wt REV``,
whose ``src/dampopt/optimise/libdampopt_arrow.so`` is built: ``python
setup.py build_ext --inplace`` there; or the library file itself. BLAS is
pinned to one thread; default configs configs/modelA.yaml and
configs/modelB_relaxed.yaml.)

Everything but IPOPT's KKT library is this checkout's: per study, the same
``--starts`` cold starts (a Latin hypercube, the study's seed) through
``NLP.solver("full")`` with each library, and the default search
(``Study.optimise(workers=1)``) with each, alternating ``--repeat`` times
(this, other, other, this, …) so that the machine's drift falls on both.
Prints the median time of each, the ratio this/other, and whether every
start ended at the same point in the same number of iterations and the
searches at the same optimum (a library that factorizes differently would
move them).

``--held``: this checkout's library alone, with the process holding it open
(``kkt._held``, as dampopt does) and without (IPOPT then maps it at every
solve and unmaps it after), alternating: ``--starts`` screening solves (the
shortest a run makes, ``NLP.solve(stage="screen")`` on the coarse NLP) each
time; the median time a solve of each and their difference.
"""

from __future__ import annotations

import _pinned  # noqa: F401 — first: BLAS pinned to one thread before NumPy is imported
import _ctypes  # noqa: E402
import argparse  # noqa: E402
import ctypes  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from _studies import load_studies  # noqa: E402

from dampopt import Study  # noqa: E402
from dampopt.optimise import kkt  # noqa: E402
from dampopt.optimise.multistart import latin_hypercube  # noqa: E402
from dampopt.optimise.problem import StudyFunctions, load_libraries  # noqa: E402
from dampopt.optimise.runner import Grids, study_nlp  # noqa: E402

DEFAULT_CONFIGS = ("configs/modelA.yaml", "configs/modelB_relaxed.yaml")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("configs", nargs="*", default=list(DEFAULT_CONFIGS))
    ap.add_argument("--against", help="another checkout (its built library) or a library file")
    ap.add_argument("--held", action="store_true", help="the library held open by the process against not")
    ap.add_argument("--starts", type=int)
    ap.add_argument("--repeat", type=int)
    args = ap.parse_args()
    if args.held:
        return held(args.configs, args.starts or 96, args.repeat or 12)
    if not args.against:
        raise SystemExit("kkt_library: --against OTHER_CHECKOUT, or --held")
    args.starts, args.repeat = args.starts or 24, args.repeat or 5
    other = Path(args.against)
    if other.is_dir():
        other = other / "src/dampopt/optimise" / kkt.LIBRARY
    if not other.is_file():
        raise SystemExit(f"kkt_library: {other}: no such library (build it: python setup.py build_ext --inplace)")
    this = kkt.library()
    if this is None:
        raise SystemExit("kkt_library: this checkout's library is not built (python setup.py build_ext --inplace)")
    libraries = {"this": this, "other": str(other)}
    print(f"this {this}\nother {other}\n{args.starts} cold starts and the default search, {args.repeat} alternating "
          "runs each, one core, BLAS 1 thread; medians")
    for path, study in zip(args.configs, load_studies(args.configs, "kkt_library")):
        starts, search, same_starts, same_search = compare(path, study, libraries, args.starts, args.repeat)
        for label, t, same in (("cold start", starts, same_starts), ("default search", search, same_search)):
            print(f"{path:<30} {label:<15} this {1e3 * np.median(t['this']):8.1f} ms  other "
                  f"{1e3 * np.median(t['other']):8.1f} ms  this/other {np.median(t['this']) / np.median(t['other']):.3f}"
                  f"  the same {'points and iterations' if label == 'cold start' else 'optimum'}: {same}")


def held(configs: list[str], n_starts: int, repeat: int) -> None:
    path = kkt.library()
    if path is None:
        raise SystemExit("kkt_library: this checkout's library is not built (python setup.py build_ext --inplace)")
    print(f"{path}\n{n_starts} screening solves, {repeat} alternating runs (not held, held), one core; medians")
    for config, study in zip(configs, load_studies(configs, "kkt_library")):
        nlp = study_nlp(StudyFunctions(study), Grids(study))
        load_libraries([nlp, nlp.coarse])
        coarse = nlp.coarse
        points = latin_hypercube(n_starts, nlp.n, study.multistart.seed)
        coarse.solve(points[0], stage="screen")
        ours = kkt._held(path)  # held since the solver's options were made
        if ours is not None:
            _ctypes.dlclose(ours._handle)  # type: ignore[attr-defined]  # let go: IPOPT's opening is the only one
        times: dict[bool, list[float]] = {False: [], True: []}
        for rep in range(repeat):
            hold = ctypes.CDLL(path) if rep % 2 else None
            t0 = time.perf_counter()
            for z in points:
                coarse.solve(z, stage="screen")
            times[hold is not None].append((time.perf_counter() - t0) / n_starts)
            if hold is not None:
                _ctypes.dlclose(hold._handle)  # type: ignore[attr-defined]
        if ours is not None:
            ctypes.CDLL(path)  # held again, as it was
        plain, kept = np.median(times[False]), np.median(times[True])
        print(f"{config:<30} not held {1e3 * plain:.3f} ms, held {1e3 * kept:.3f} ms a screening solve: "
              f"{1e3 * (plain - kept):+.3f} ms")


def use(library: str) -> None:
    """IPOPT instances built from now on load ``library`` (``kkt.library`` is what ``kkt.ipopt_options`` reads)."""
    kkt.library = lambda: library  # type: ignore[method-assign]


def compare(path: str, study, libraries: dict[str, str], n_starts: int, repeat: int):
    nlps = {}
    for name, library in libraries.items():
        use(library)
        nlp = study_nlp(StudyFunctions(study), Grids(study))
        load_libraries([nlp])
        nlp.solver("full")
        nlps[name] = nlp
    points = latin_hypercube(n_starts, nlps["this"].n, study.multistart.seed)
    starts: dict[str, list[float]] = {name: [] for name in libraries}
    search: dict[str, list[float]] = {name: [] for name in libraries}
    records, optima = {}, {}
    for rep in range(repeat):
        for name in (("this", "other") if rep % 2 == 0 else ("other", "this")):
            t0 = time.perf_counter()
            solved = [nlps[name].solve(z) for z in points]
            starts[name].append((time.perf_counter() - t0) / n_starts)
            records[name] = [(r.iterations, r.objective, tuple(r.x)) for r in solved]
            use(libraries[name])
            run = Study.from_yaml(path)
            t0 = time.perf_counter()
            result = run.optimise(workers=1)
            search[name].append(time.perf_counter() - t0)
            optima[name] = (result.objective.value, tuple(sorted(result.parameters.items())))
    return starts, search, records["this"] == records["other"], optima["this"] == optima["other"]


if __name__ == "__main__":
    main()
