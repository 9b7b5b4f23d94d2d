"""Verification with its long grids' responses compiled against the same in
CasADi's virtual machine.

    OPENBLAS_NUM_THREADS=1 python benchmarks/verify_compiled.py [CONFIG ...] [--repeat 20]

(default configs: configs/modelA.yaml, configs/modelB_relaxed.yaml). Each
study's committed optimum (results/thesis/<stem>/result.json) is verified
by two ``StudyFunctions`` of the study, one made with ``DAMPOPT_COMPILE=off``
(every map in the virtual machine), one in the default mode (maps of at
least ``response.COMPILED_POINTS`` frequencies from ``compiled.function``),
interleaved, one core: the median time of ``verify`` as the exchange calls
it (``physics=False``) and in full, and whether every verified number is
the same bit for bit. The libraries are built before the timing.
"""

from __future__ import annotations

import _pinned  # noqa: F401 — first: BLAS pinned to one thread before NumPy is imported
import argparse  # noqa: E402
import json  # noqa: E402
import os  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from _studies import load_studies  # noqa: E402
from dampopt.optimise.problem import StudyFunctions  # noqa: E402
from dampopt.optimise.runner import Grids  # noqa: E402
from dampopt.optimise.verify import verify  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("configs", nargs="*", default=["configs/modelA.yaml", "configs/modelB_relaxed.yaml"])
    ap.add_argument("--repeat", type=int, default=20)
    args = ap.parse_args()
    print(f"{'study':<16}{'responses':<20}{'exchange round ms':>18}{'full ms':>9}  same bit for bit")
    for study, path in zip(load_studies(args.configs, "verify_compiled.py"), args.configs):
        stored = json.loads((ROOT / "results/thesis" / Path(path).stem / "result.json").read_text())
        x = np.array([stored["parameters"][t.name] for t in study.tuned])
        points = Grids(study).points
        made = {}
        for label, switch in (("virtual machine", "off"), ("compiled", None)):
            if switch is None:
                os.environ.pop("DAMPOPT_COMPILE", None)
            else:
                os.environ["DAMPOPT_COMPILE"] = switch
            fns = StudyFunctions(study)
            made[label] = (fns, verify(fns, x, points))  # its maps made (and libraries built) here
        a, b = made["virtual machine"][1], made["compiled"][1]
        same = (a.objective_value == b.objective_value and a.improvement_pct == b.improvement_pct
                and all(a.measured[k].value == b.measured[k].value for k in a.measured)
                and a.passive == b.passive)
        times: dict[str, dict[bool, list[float]]] = {label: {False: [], True: []} for label in made}
        for _ in range(args.repeat):
            for label, (fns, _) in made.items():
                for physics in (False, True):
                    t0 = time.perf_counter()
                    verify(fns, x, points, physics=physics)
                    times[label][physics].append(time.perf_counter() - t0)
        for label in made:
            print(f"{study.name:<16}{label:<20}{1e3 * np.median(times[label][False]):>18.2f}"
                  f"{1e3 * np.median(times[label][True]):>9.2f}" + (f"  {same}" if label == "compiled" else ""))


if __name__ == "__main__":
    main()
