"""Per-iteration cost of IPOPT against the counted arithmetic (issue 19, item 5),
and the growth of the time per start over the Model H family.

    python benchmarks/iteration_cost.py [CONFIG ...] [--starts 16] [--repeat 5] [--quick]
    python benchmarks/iteration_cost.py --growth [--starts 16] [--repeat 5]

(the script pins BLAS to one thread itself, before NumPy is imported; the
default configs are configs/modelA.yaml and configs/modelB_relaxed.yaml;
``--quick``: 2 starts, 1 repetition, for the tests).

Per study: STARTS cold starts (``multistart.latin_hypercube``, the study's
seed) of the IPOPT instance every cold start of a multistart runs,
``NLP.solver("full")``, timed around the instance's call; REPEAT repetitions,
each time the median over them. Per IPOPT iteration it prints

* measured: the call's wall time; the function evaluations (IPOPT's stats
  ``t_wall_nlp_*``); the KKT factorisations and solves, from IPOPT's timing
  statistics (``LinearSystemFactorization`` + ``LinearSystemBackSolve``,
  wall) of a timing twin on the same starts (the same oracle and options plus
  ``TIMING``; every twin's iterations are checked equal to the instance's);
  IPOPT's own overhead, the rest;
* counted: the flops of the functions IPOPT evaluated (``flops``: every
  instruction of the instance's SX Functions but constants, inputs and
  outputs, one each; ``n_call_nlp_*`` calls of each), and of the KKT
  system's structure (``kkt_flops`` with no component delayed): the
  factorisations IPOPT asked for (a census twin, ``CENSUS``, prints each one;
  inertia corrections make ~2 an iteration) and one solve an iteration; at
  one flop per cycle of the clock in /proc/cpuinfo (the mean of its
  ``cpu MHz`` lines). Apart, the KKT count as the solver did it: components
  it delayed into a dense Schur complement S (``schur_orders``) cost S's
  order ns cubed;
* the check: model-dependent part (functions + KKT) measured ÷ counted ≤ 3.

``--growth``: the time per cold start (median over REPEAT repetitions of the
mean over STARTS starts) of each member of configs/scaling/modelH_5..11.yaml
(5 … 11 tuned parameters n), and the exponent b of the least-squares fit
log t = a + b log n, against n^1.5 (measured at 7591565).
"""

from __future__ import annotations

import _pinned  # noqa: F401 — first: BLAS pinned to one thread before NumPy is imported
import os  # noqa: E402

import argparse  # noqa: E402
import contextlib  # noqa: E402
import io  # noqa: E402
import math  # noqa: E402
import re  # noqa: E402
import time  # noqa: E402
from dataclasses import dataclass  # noqa: E402
from pathlib import Path  # noqa: E402

import casadi as ca  # noqa: E402
import numpy as np  # noqa: E402

from _studies import load_studies  # noqa: E402

from dampopt.optimise import kkt  # noqa: E402
from dampopt.optimise.multistart import latin_hypercube  # noqa: E402
from dampopt.optimise.problem import NLP, StudyFunctions  # noqa: E402
from dampopt.optimise.runner import Grids, study_nlp  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
DEFAULT_CONFIGS = ("configs/modelA.yaml", "configs/modelB_relaxed.yaml")
#: the growth family: Model H with 5 … 11 tuned parameters
FAMILY = tuple(f"configs/scaling/modelH_{n}.yaml" for n in range(5, 12))
#: the functions an IPOPT instance of nlpsol evaluates (its stats count calls of each)
FUNCTIONS = ("nlp_f", "nlp_g", "nlp_grad_f", "nlp_jac_g", "nlp_hess_l")
#: SX instructions that move data rather than compute
DATA_MOVES = frozenset({ca.OP_CONST, ca.OP_INPUT, ca.OP_OUTPUT})
#: the goal: the model-dependent part within this factor of its count
WITHIN = 3.0
#: the growth exponent of the time per start measured at 7591565 (issue 19)
REFERENCE_EXPONENT = 1.5
#: IPOPT's timing-statistics lines that are the KKT's factorisations and solves
KKT_TIMERS = ("LinearSystemFactorization", "LinearSystemBackSolve")


def flops(f: ca.Function) -> int:
    """The arithmetic operations of an SX Function's algorithm: every
    instruction but constants, inputs and outputs, one each (a pow or a
    transcendental function counts one, like an add)."""
    return sum(1 for k in range(f.n_instructions()) if f.instruction_id(k) not in DATA_MOVES)


def kkt_flops(jac_g: ca.Sparsity, equality: np.ndarray, ns: int | None = None) -> tuple[float, float]:
    """(one factorisation, one solve) of IPOPT's augmented system by the
    arrowhead LDLᵀ of ``arrow_ldl.c``, in flops, with S of order ns (default
    nd: no component delayed). The system's nodes are the variables x (nx,
    with the epigraph t), a slack s and a multiplier y per inequality row, a
    multiplier per equality row; the variables are the dense set D (nd = nx:
    each couples to many rows, the Hessian couples them among themselves),
    each row's nodes a component c of k = 2 (inequality) or 1 (equality)
    nodes coupled only to D through the row's Jacobian. As ``ma27ad_`` counts
    it (its OPS, for ns = nd), a factorisation costs

        ns³/3 + Σ_c (k³/3 + k²·nd + k·nd²)

    (A_cc's LDLᵀ, F_c = A_cc⁻¹A_cD, the Schur update of S = A_DD − Σ A_Dc F_c,
    S's LDLᵀ; a delayed component's is paid before it is delayed), and a
    solve as ``ma27cd_`` does it

        2ns² − ns + Σ_c (4k·nd + 2k² − k)

    (b_D −= F_cᵀb_c, A_cc⁻¹b_c, S⁻¹b_D, b_c −= F_c b_D; 2k² − k for the
    forward, diagonal and backward passes of a k×k factor)."""
    nd = float(jac_g.size2())
    ns = nd if ns is None else float(ns)
    k = np.where(equality, 1.0, 2.0)
    factor = ns**3 / 3 + float(np.sum(k**3 / 3 + k**2 * nd + k * nd**2))
    solve = 2 * ns**2 - ns + float(np.sum(4 * k * nd + 2 * k**2 - k))
    return factor, solve


def schur_orders(printed: str, nd: int, nodes: int) -> list[int]:
    """The order ns of S in each factorisation of an IPOPT run printed at
    ``CENSUS``: IPOPT prints the doubles ``ma27bd_`` needed, INFO(9) = NZ +
    the components' blocks + ns² + 1, and the ones ``ma27ad_`` recommended,
    the same with ns at its estimate nd + min(nodes − nd, 2nd + 16)
    (``arrow_ldl.c``), so ns² = INFO(9) − recommended + estimate²."""
    recommended = int(re.search(r"Size of doublespace recommended by MA27 is (\d+)", printed).group(1))
    estimate = nd + min(nodes - nd, 2 * nd + 16)
    return [round(math.sqrt(int(v) - recommended + estimate**2))
            for v in re.findall(r"\(INFO\(9\)\) = (\d+)", printed)]


def clock_hz() -> float:
    """The CPU clock: the mean of /proc/cpuinfo's ``cpu MHz`` lines."""
    try:
        mhz = [float(v) for v in re.findall(r"^cpu MHz\s*:\s*([\d.]+)", Path("/proc/cpuinfo").read_text(), re.M)]
    except OSError:
        mhz = []
    if not mhz:
        raise SystemExit("iteration_cost: /proc/cpuinfo gives no 'cpu MHz' (the clock the count is converted with)")
    return float(np.mean(mhz)) * 1e6


@dataclass(frozen=True)
class Count:
    """The counted arithmetic of an NLP's IPOPT instance: flops of one call
    of each function IPOPT evaluates, SX instructions of each, and the
    structure of its KKT system (``kkt_flops``)."""

    flops: dict[str, int]
    instructions: dict[str, int]
    jac_g: ca.Sparsity
    equality: np.ndarray

    def kkt(self, ns: int | None = None) -> tuple[float, float]:
        return kkt_flops(self.jac_g, self.equality, ns)


#: twins' options: IPOPT's timing statistics; every MA27BD return (INFO(9)) printed
TIMING = {"ipopt.print_level": 3, "ipopt.print_timing_statistics": "yes"}
CENSUS = {"ipopt.print_level": 6}


def twin(nlp: NLP, options: dict) -> ca.Function:
    """The "full" instance's twin (the same oracle and options) that prints what ``options`` ask."""
    return ca.nlpsol("twin", "ipopt", nlp._oracle,
                     {**NLP._OPTIONS, **kkt.ipopt_options(nlp.linear_solver), "ipopt.max_iter": 1000, **options})


def count(nlp: NLP, fallback: ca.Function) -> Count:
    """The counts of ``NLP.solver("full")``'s own functions; of a twin's
    (built from the same oracle: the same SX algorithms) where the
    instance's are compiled (External Functions have no instructions)."""
    solver = nlp.solver("full")
    fns = {}
    for name in FUNCTIONS:
        f = solver.get_function(name)
        fns[name] = f if f.is_a("SXFunction") else fallback.get_function(name)
    return Count({k: flops(f) for k, f in fns.items()}, {k: f.n_instructions() for k, f in fns.items()},
                 fns["nlp_jac_g"].sparsity_out(1), nlp.lbg == nlp.ubg)


def kkt_size(nlp: NLP) -> tuple[int, int]:
    """(nd, nodes) of the NLP's KKT system: its variables; all its nodes
    (``kkt_flops``: the variables, two per inequality row, one per equality row)."""
    nd = nlp.n + int(nlp.epigraph)
    return nd, nd + int(np.sum(np.where(nlp.lbg == nlp.ubg, 1, 2)))


def _x0(nlp: NLP, z0: np.ndarray) -> np.ndarray:
    """A cold start's initial point, as ``NLP.solve`` makes it (t at the start's peak)."""
    return np.append(z0, float(nlp.peak2(z0))) if nlp.epigraph else z0


def printed(solver: ca.Function, nlp: NLP, x0: np.ndarray, iterations: int) -> str:
    """What a twin prints from x0 (CasADi prints IPOPT's output to
    sys.stdout); it must take the instance's iterations."""
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        solver(x0=x0, **nlp.inputs())
    if solver.stats()["iter_count"] != iterations:
        raise RuntimeError("a twin took other iterations than NLP.solver('full')")
    return out.getvalue()


def _kkt_seconds(printed: str) -> float:
    """The wall seconds of ``KKT_TIMERS`` in IPOPT's printed timing statistics."""
    total = 0.0
    for timer in KKT_TIMERS:
        m = re.search(rf"^ *{timer}\.*: .*wall: *([\d.]+)\)", printed, re.M)
        if m is None:
            raise RuntimeError(f"IPOPT printed no {timer} timing")
        total += float(m.group(1))
    return total


@dataclass(frozen=True)
class Sample:
    """One repetition over the starts: iterations, wall seconds of the
    instance's calls, of its function evaluations and of the timing twin's
    KKT work, the calls of each function, the starts IPOPT reported solved,
    and the order of S in each factorisation (the census twin's)."""

    iterations: int
    wall: float
    seconds: dict[str, float]  # of each function's evaluations
    kkt: float
    calls: dict[str, int]
    succeeded: int
    schur: list[int]

    @property
    def functions(self) -> float:
        return sum(self.seconds.values())


def sample(nlp: NLP, starts: np.ndarray, timing: ca.Function | None = None,
           census: ca.Function | None = None) -> Sample:
    """The starts solved cold by ``NLP.solver("full")`` (and by the twins given)."""
    solver = nlp.solver("full")
    iterations, succeeded, wall, kkt_s = 0, 0, 0.0, 0.0
    calls, seconds = dict.fromkeys(FUNCTIONS, 0), dict.fromkeys(FUNCTIONS, 0.0)
    schur: list[int] = []
    for z0 in starts:
        x0 = _x0(nlp, z0)
        t0 = time.perf_counter()
        solver(x0=x0, **nlp.inputs())
        wall += time.perf_counter() - t0
        stats = solver.stats()
        iterations += stats["iter_count"]
        succeeded += bool(stats["success"])
        for name in FUNCTIONS:
            calls[name] += stats[f"n_call_{name}"]
            seconds[name] += stats[f"t_wall_{name}"]
        if timing is not None:
            kkt_s += _kkt_seconds(printed(timing, nlp, x0, stats["iter_count"]))
        if census is not None:
            schur += schur_orders(printed(census, nlp, x0, stats["iter_count"]), *kkt_size(nlp))
    return Sample(iterations, wall, seconds, kkt_s, calls, succeeded, schur)


@dataclass(frozen=True)
class Cost:
    """A study's cost per IPOPT iteration (µs): measured (the medians) and counted."""

    study: str
    wall: float
    functions: float
    kkt: float
    functions_counted: float
    kkt_counted: float

    @property
    def overhead(self) -> float:
        """IPOPT's own work: the iteration's wall time but the functions and the KKT."""
        return self.wall - self.functions - self.kkt

    @property
    def ratio(self) -> float:
        """The model-dependent part (functions + KKT), measured ÷ counted."""
        return (self.functions + self.kkt) / (self.functions_counted + self.kkt_counted)


def iteration_cost(configs: list[str], n_starts: int, repeat: int) -> list[Cost]:
    """Measured against counted per IPOPT iteration, per study; prints the tables and the checks."""
    studies = load_studies(configs, "iteration_cost")
    hz = clock_hz()
    us = 1e6 / hz  # µs per flop at one flop per cycle
    print(f"clock {hz / 1e6:.0f} MHz (/proc/cpuinfo), one flop per cycle; {n_starts} cold starts of "
          f"NLP.solver('full') per repetition, median of {repeat}")
    costs = []
    for study in studies:
        nlp = study_nlp(StudyFunctions(study), Grids(study))
        if nlp.linear_solver != "arrow":
            raise SystemExit(f"iteration_cost: {study.name}: IPOPT factorizes with {nlp.linear_solver}; the "
                             "count is the arrowhead solver's (dampopt.optimise.kkt)")
        starts = latin_hypercube(n_starts, nlp.n, study.multistart.seed)
        timing = twin(nlp, TIMING)
        counted = count(nlp, timing)
        # the counts are the same every repetition (deterministic): the census twin runs once
        first = sample(nlp, starts, timing, twin(nlp, CENSUS))
        samples = [first] + [sample(nlp, starts, timing) for _ in range(repeat - 1)]
        its = first.iterations
        calls = {k: v / its for k, v in first.calls.items()}
        nd, _ = kkt_size(nlp)
        done = [counted.kkt(ns) for ns in first.schur]
        floor_factor, floor_solve = counted.kkt()
        med = {k: float(np.median([getattr(s, k) for s in samples])) / its * 1e6 for k in ("wall", "functions", "kkt")}
        # the count of the structure (no component delayed): the factorisations IPOPT asked for, one
        # solve per iteration (the fewest it does); the delays are the solver's choice, printed apart
        factorisations = len(first.schur) / its
        cost = Cost(study.name, med["wall"], med["functions"], med["kkt"],
                    sum(counted.flops[k] * calls[k] for k in FUNCTIONS) * us,
                    (factorisations * floor_factor + floor_solve) * us)
        as_done = (sum(f for f, _ in done) / its + float(np.mean([s for _, s in done]))) * us
        delayed = [ns for ns in first.schur if ns > nd]
        print(f"\n== {study.name}: {nlp.n} tuned parameters{' + t' if nlp.epigraph else ''}, "
              f"{len(nlp.lbg)} rows, KKT solver {nlp.linear_solver}; {its / n_starts:.1f} iterations and "
              f"{cost.wall * its / n_starts / 1e3:.1f} ms per start, {first.succeeded}/{n_starts} solved")
        print(f"{'function':<12}{'instructions':>13}{'flops':>9}{'calls/it':>9}{'µs/it':>8}{'counted':>9}{'ratio':>7}")
        for k in FUNCTIONS:
            m = float(np.median([s.seconds[k] for s in samples])) / its * 1e6
            c = counted.flops[k] * calls[k] * us
            print(f"{k:<12}{counted.instructions[k]:>13}{counted.flops[k]:>9}{calls[k]:>9.2f}{m:>8.1f}{c:>9.1f}"
                  + (f"{m / c:>7.2f}" if c else f"{'-':>7}"))
        print(f"KKT (arrowhead LDLᵀ, nd = {nd}, {len(nlp.lbg)} components): {floor_factor:.0f} flops a "
              f"factorisation, {floor_solve:.0f} a solve; {factorisations:.2f} factorisations and one solve per "
              f"iteration. Delayed components (S of order ns > nd): {len(delayed)} of {len(first.schur)} "
              f"factorisations, ns up to {max(first.schur, default=nd)}, "
              f"{sum(f for f, _ in done) / len(done):.0f} flops a factorisation on average")
        print(f"{'per iteration, µs':<32}{'measured':>10}{'counted':>10}{'ratio':>8}")
        for label, m, c in (("function evaluations", cost.functions, cost.functions_counted),
                            ("KKT factorise + solve", cost.kkt, cost.kkt_counted),
                            ("  … as done, with the delays", cost.kkt, as_done),
                            ("model-dependent part", cost.functions + cost.kkt,
                             cost.functions_counted + cost.kkt_counted)):
            print(f"{label:<32}{m:>10.1f}{c:>10.1f}{m / c:>8.2f}")
        print(f"{'IPOPT overhead (the rest)':<32}{cost.overhead:>10.1f}")
        print(f"{'whole iteration':<32}{cost.wall:>10.1f}")
        print(f"{study.name}: model-dependent part within {WITHIN:g}× of its count: "
              f"{'met' if cost.ratio <= WITHIN else 'NOT met'} (ratio {cost.ratio:.2f})", flush=True)
        costs.append(cost)
    return costs


def growth(configs: list[str], n_starts: int, repeat: int) -> float:
    """The exponent b of time per cold start ∝ n^b over a family of studies
    (tuned parameters n; the Model H family, ``FAMILY``); prints the table and the check."""
    studies = load_studies(configs, "iteration_cost")
    nlps = [study_nlp(StudyFunctions(s), Grids(s)) for s in studies]
    starts = [latin_hypercube(n_starts, nlp.n, s.multistart.seed) for s, nlp in zip(studies, nlps)]
    times: list[list[float]] = [[] for _ in nlps]
    last: list[Sample] = []  # the counts are the same every repetition (deterministic)
    for _ in range(repeat):  # members interleaved, so that drift in the machine's speed hits all alike
        last = [sample(nlp, z) for nlp, z in zip(nlps, starts)]
        for ts, s in zip(times, last):
            ts.append(s.wall / n_starts)
    n = np.array([nlp.n for nlp in nlps], dtype=float)
    t = np.array([np.median(ts) for ts in times])
    per_iteration = t * n_starts / np.array([s.iterations for s in last])
    b = float(np.polyfit(np.log(n), np.log(t), 1)[0])
    b_iteration = float(np.polyfit(np.log(n), np.log(per_iteration), 1)[0])
    print(f"{len(studies)} studies: {n_starts} cold starts of NLP.solver('full') each, median of {repeat}")
    print(f"{'study':<14}{'n':>3}{'rows':>6}{'ms/start':>10}{'its/start':>10}{'µs/it':>8}{'solved':>8}")
    for study, nlp, ti, ti_it, s in zip(studies, nlps, t, per_iteration, last):
        print(f"{study.name:<14}{nlp.n:>3}{len(nlp.lbg):>6}{ti * 1e3:>10.2f}{s.iterations / n_starts:>10.1f}"
              f"{ti_it * 1e6:>8.0f}{f'{s.succeeded}/{n_starts}':>8}")
    print(f"time per iteration grows as n^{b_iteration:.2f} (least squares on log-log)")
    print(f"growth exponent of the time per start: n^{b:.2f}; no worse than n^{REFERENCE_EXPONENT:g}: "
          f"{'met' if b <= REFERENCE_EXPONENT else 'NOT met'}", flush=True)
    return b


def _positive(text: str) -> int:
    if not text.isdigit() or int(text) < 1:
        raise argparse.ArgumentTypeError(f"{text!r}: expected a whole number >= 1")
    return int(text)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("configs", nargs="*", help=f"default {' '.join(DEFAULT_CONFIGS)}; with --growth the Model H "
                    "family configs/scaling/modelH_5..11.yaml")
    ap.add_argument("--starts", type=_positive, default=16, help="cold starts per repetition")
    ap.add_argument("--repeat", type=_positive, default=5, help="repetitions (the median is printed)")
    ap.add_argument("--quick", action="store_true", help="2 starts, 1 repetition (tests)")
    ap.add_argument("--growth", action="store_true", help="the growth exponent over the Model H family")
    args = ap.parse_args(argv)
    n_starts, repeat = (2, 1) if args.quick else (args.starts, args.repeat)
    if args.growth and len(args.configs) == 1:
        ap.error("--growth fits an exponent: give two configs or more (default: the Model H family)")
    if args.growth:
        growth(args.configs or [str(ROOT / p) for p in FAMILY], n_starts, repeat)
    else:
        iteration_cost(args.configs or [str(ROOT / p) for p in DEFAULT_CONFIGS], n_starts, repeat)


if __name__ == "__main__":
    main()
