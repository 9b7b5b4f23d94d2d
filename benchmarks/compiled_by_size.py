"""Compiled C against CasADi's virtual machine, by the size of the Hessian of
the Lagrangian: where compiling stops paying (``compiled.MAX_HESSIAN_INSTRUCTIONS``).

    python benchmarks/compiled_by_size.py [CONFIG ...] [--calls 200] [--repeat 5] [--upgrade]

(the script pins BLAS to one thread itself; default: six shipped studies from
the smallest Hessian to the largest.) One core. For each study's NLP and its
coarse screening NLP: the instructions of the oracle (f and g) and of IPOPT's
``nlp_hess_l``; the library built as dampopt builds it (``compiled.FLAGS``,
or with ``--upgrade`` the background build's ``UPGRADE_FLAGS``, into a
temporary folder, not the cache; its build time and size); then the
Hessian evaluated CALLS times in the virtual machine and in the library,
alternating, median of REPEAT, in µs a call, and the ratio VM ÷ compiled
(above 1: compiled is faster). The two must agree to the bit. The largest
Hessians take minutes to build.
"""

from __future__ import annotations

import _pinned  # noqa: F401 — first: BLAS pinned to one thread before NumPy is imported

import argparse  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import casadi as ca  # noqa: E402
import numpy as np  # noqa: E402

from _studies import load_studies  # noqa: E402

from dampopt.optimise import compiled  # noqa: E402
from dampopt.optimise.problem import NLP, StudyFunctions  # noqa: E402
from dampopt.optimise.runner import Grids, study_nlp  # noqa: E402

DEFAULT = ["configs/modelA.yaml", "configs/modelB_relaxed.yaml", "configs/modelA_robust.yaml",
           "configs/modelA_road.yaml", "configs/modelA_working_space.yaml", "configs/modelA_robust_free.yaml"]


def per_call(f: ca.Function, args: list[ca.DM], calls: int) -> float:
    t0 = time.perf_counter()
    for _ in range(calls):
        f(*args)
    return (time.perf_counter() - t0) / calls * 1e6


def measure(name: str, nlp: NLP, calls: int, repeat: int, flags: tuple[str, ...]) -> None:
    oracle = nlp._oracle
    functions = compiled.ipopt_functions(oracle)
    vm = functions["nlp_hess_l"]
    x = ca.DM.ones(oracle.size1_in(0)) * 0.5
    p = ca.vertcat(ca.DM.ones(nlp.n_slot_params) * float(nlp.band_hz[0]), nlp._case)
    args = [x, p, ca.DM(1.0), ca.DM.ones(oracle.size1_out(1)) * 0.1]
    with tempfile.TemporaryDirectory() as tmp:
        target = Path(tmp) / f"nlp{compiled.SUFFIX}"
        t0 = time.perf_counter()
        compiled._build([(oracle, functions)], compiled.compiler()[0], Path(tmp), [target], [None], name, flags)
        build = time.perf_counter() - t0
        lib = ca.external("nlp_hess_l", str(target))
        size = target.stat().st_size / 1e6
        same = bool(np.array_equal(np.array(vm(*args)), np.array(lib(*args))))
        times: dict[str, list[float]] = {"vm": [], "c": []}
        for k in range(repeat):
            for which in (("vm", "c") if k % 2 == 0 else ("c", "vm")):
                times[which].append(per_call(vm if which == "vm" else lib, args, calls))
    t_vm, t_c = (float(np.median(times[w])) for w in ("vm", "c"))
    print(f"{name:<34}{oracle.n_instructions():>10}{vm.n_instructions():>11}{build:>9.1f}{size:>8.1f}"
          f"{t_vm:>10.0f}{t_c:>10.0f}{t_vm / t_c:>8.2f}  {'yes' if same else 'NO'}", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("configs", nargs="*", default=DEFAULT)
    ap.add_argument("--calls", type=int, default=200)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--upgrade", action="store_true", help="build at UPGRADE_FLAGS (-O1), not FLAGS (-O0)")
    args = ap.parse_args()
    flags = compiled.UPGRADE_FLAGS if args.upgrade else compiled.FLAGS
    specs = load_studies(args.configs, "compiled_by_size")
    if compiled.compiler() is None:
        raise SystemExit("compiled_by_size: no C compiler found")
    print(f"one core; {flags[0]}; Hessian µs a call, median of {args.repeat} × {args.calls} calls; "
          f"cap MAX_HESSIAN_INSTRUCTIONS = {compiled.MAX_HESSIAN_INSTRUCTIONS}")
    print(f"{'NLP':<34}{'oracle':>10}{'Hessian':>11}{'build s':>9}{'.so MB':>8}{'VM µs':>10}{'C µs':>10}"
          f"{'VM/C':>8}  bit-identical")
    for spec in specs:
        full = study_nlp(StudyFunctions(spec), Grids(spec))
        for label, nlp in ((spec.name, full), (f"{spec.name} (coarse)", full.coarse)):
            measure(label, nlp, args.calls, args.repeat, flags)


if __name__ == "__main__":
    main()
