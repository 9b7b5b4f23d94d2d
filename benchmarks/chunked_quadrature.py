"""The exchange's refined quadrature bands, inline (SX) against mapped chunks
(MX, ``NLP(chunked=True)``, what the exchange builds), side by side.

    OPENBLAS_NUM_THREADS=1 python benchmarks/chunked_quadrature.py [CONFIG] [--doublings 5] [--repeat 3]

(the script pins BLAS to one thread itself; default configs/modelA_road.yaml,
whose exchange refines a losing basin's band from 121 to 3841 points). One
core. For each refinement of the study's band (1 … DOUBLINGS doublings,
``Quadrature.doubled``): the exchange's NLP on that band (``Exchange``'s
slots) built inline and chunked, in alternating order, each then building its
exchange IPOPT instance and solving the exchange stage once from the same
primal–dual point (the study NLP's solve from the middle of the box, carried
over by ``NLP.warm_from``). Prints, median over REPEAT, the NLP's build, the
IPOPT instance's (the derivatives: most of a big band's cost), the solve
(its iterations and objective, which must agree), and the ratio of the
totals inline ÷ chunked.
"""

from __future__ import annotations

import _pinned  # noqa: F401 — first: BLAS pinned to one thread before NumPy is imported

import argparse  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from _studies import load_studies  # noqa: E402

from dampopt.optimise.exchange import ROOM, SLOTS  # noqa: E402
from dampopt.optimise.problem import NLP, StudyFunctions  # noqa: E402
from dampopt.optimise.runner import Grids, study_nlp  # noqa: E402


def timed(base: NLP, band: np.ndarray, chunked: bool, warm) -> tuple[float, float, float, int, float]:
    """(NLP build s, IPOPT instance s, solve s, iterations, objective) of one arrangement."""
    t0 = time.perf_counter()
    nlp = NLP(base.fns, band, base.grids, base.baseline_peak, base.screen_iterations, base.linear_solver,
              slots=ROOM * SLOTS, case_peaks=base.case_peaks, chunked=chunked)
    t1 = time.perf_counter()
    nlp.solver("exchange", warm=True)
    t2 = time.perf_counter()
    r = nlp.solve(warm=nlp.warm_from(base, warm), stage="exchange")
    t3 = time.perf_counter()
    return t1 - t0, t2 - t1, t3 - t2, r.iterations, r.objective


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("config", nargs="?", default="configs/modelA_road.yaml")
    ap.add_argument("--doublings", type=int, default=5)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    spec = load_studies([args.config], "chunked_quadrature")[0]
    base = study_nlp(StudyFunctions(spec), Grids(spec))
    if base.epigraph:
        raise SystemExit(f"{spec.name}: a min-max study; chunks are for a quadrature objective's band")
    warm = base.solve(np.full(base.n, 0.5)).warm
    print(f"{spec.name}: the study's band {len(base.band_hz)} points; one core, median of {args.repeat}")
    print(f"{'points':>7} {'arrangement':<9}{'NLP s':>8}{'IPOPT s':>9}{'solve s':>9}{'iter':>6}"
          f"{'objective':>16}{'total s':>9}")
    band = base.band_hz
    for _ in range(args.doublings):
        band = base.quadrature.doubled(band)
        runs: dict[bool, list] = {False: [], True: []}
        for k in range(args.repeat):
            for chunked in ((False, True) if k % 2 == 0 else (True, False)):
                runs[chunked].append(timed(base, band, chunked, warm))
        totals = {}
        for chunked, rs in runs.items():
            med = [float(np.median([r[i] for r in rs])) for i in range(3)]
            totals[chunked] = sum(med)
            print(f"{len(band):>7} {'chunked' if chunked else 'inline':<9}{med[0]:>8.2f}{med[1]:>9.2f}{med[2]:>9.2f}"
                  f"{rs[0][3]:>6}{rs[0][4]:>16.10g}{totals[chunked]:>9.2f}")
        print(f"{len(band):>7} inline / chunked total: {totals[False] / totals[True]:.2f}; objectives agree to "
              f"{abs(runs[False][0][4] - runs[True][0][4]) / abs(runs[False][0][4]):.1e} relative")


if __name__ == "__main__":
    main()
