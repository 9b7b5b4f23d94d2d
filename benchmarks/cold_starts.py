"""Cold-start local solvers side by side: what a cold random start costs and
how often it ends at the best optimum, for IPOPT as dampopt runs it, IPOPT
with other options, CasADi's active-set SQP and the SLSQP rival (issue 19,
item 2: the lever a faster local solver would be).

    OPENBLAS_NUM_THREADS=1 python benchmarks/cold_starts.py [CONFIG ...] [--starts 128] [--seed 11] [--quick]

(the script pins BLAS to one thread itself; default configs
configs/modelA.yaml and configs/modelB_relaxed.yaml; ``--quick``: 4 starts,
no jit row). One core. The same STARTS points of a true Latin hypercube
(``rivals.latin_hypercube``) for every solver, interleaved start by start
(each solver from point 1, then each from point 2, …) so that the machine's
drift falls on all of them alike. The solvers, on the study's epigraph NLP
(``NLP``: the same rows, bounds and unit-scaled variables):

* ``IPOPT shipped``: ``NLP.solve`` from the point, the instance every cold
  start of a multistart runs (``NLP.solver("full")``, compiled functions);
* ``IPOPT + …``: the same with one IPOPT option changed (``IPOPT_VARIANTS``);
* ``SQP …``: CasADi's ``sqpmethod`` with qpOASES (an active-set QP solver),
  with an L-BFGS Hessian, or the exact one regularised to be convex; its
  functions in CasADi's virtual machine (``sqpmethod`` derives its own
  functions and cannot differentiate the compiled library), with ``jit``
  compiled (``-O1``, the build printed apart, not charged);
  each answer then polished by dampopt's warm IPOPT (``NLP.solver("full",
  warm=True)`` from SQP's primal-dual point), the polish timed apart;
* ``SLSQP-exact``: the rival of ``benchmarks/rivals.py`` (``rivals.Rival``).

A start is at the best when it converged, its constraint excess on the NLP's
grid is ≤ ``FEASIBLE_ATOL`` and its grid objective is within 1e-6 (relative)
of the best such objective of all rows (for the SQP rows: before and after
the polish). ms per best = the solver's time ÷ its starts at the best: a
lower bound of dampopt's time to a best in ``benchmarks/rivals.py`` (the
run's wall ÷ its cold starts at the best) were that solver its cold starts.
(rivals.py judges the rival's answers on the dense grid instead, 0.2 % of
constraint slack allowed: that counts more of SLSQP's answers than this
grid criterion does.)
"""

from __future__ import annotations

import _pinned  # noqa: F401 — first: BLAS pinned to one thread before NumPy is imported

import argparse  # noqa: E402
import time  # noqa: E402
from dataclasses import dataclass, field  # noqa: E402

import casadi as ca  # noqa: E402
import numpy as np  # noqa: E402

from _studies import load_studies  # noqa: E402
from rivals import Rival, SAME_BEST_RTOL, latin_hypercube  # noqa: E402

from dampopt.optimise import kkt  # noqa: E402
from dampopt.optimise.problem import FEASIBLE_ATOL, NLP, WarmState  # noqa: E402

#: IPOPT options tried against the shipped ones, one change each
IPOPT_VARIANTS = {
    "mu_init 1e-3": {"ipopt.mu_init": 1e-3},
    "bound_push 1e-4": {"ipopt.bound_push": 1e-4, "ipopt.bound_frac": 1e-4},
    "watchdog 3": {"ipopt.watchdog_shortened_iter_trigger": 3},
    "adaptive mu": {"ipopt.mu_strategy": "adaptive", "ipopt.mu_oracle": "probing"},
    "adaptive mu, quality function": {"ipopt.mu_strategy": "adaptive", "ipopt.mu_oracle": "quality-function"},
    "mu_init 1": {"ipopt.mu_init": 1.0},
    "mu decrease power 1.2": {"ipopt.mu_superlinear_decrease_power": 1.2},
    "mu decrease factor 0.5": {"ipopt.mu_linear_decrease_factor": 0.5},
    "barrier_tol_factor 100": {"ipopt.barrier_tol_factor": 100},
}
_QUIET = {"print_header": False, "print_iteration": False, "print_status": False, "print_time": False,
          "error_on_fail": False, "max_iter": 200}
#: CasADi sqpmethod variants (qpOASES, quiet)
SQP_VARIANTS = {
    "L-BFGS": {"hessian_approximation": "limited-memory"},
    "L-BFGS jit": {"hessian_approximation": "limited-memory", "jit": True, "compiler": "shell",
                   "jit_options": {"flags": ["-O1"], "verbose": False}},
    "exact, regularised": {"convexify_strategy": "regularize"},
}


@dataclass
class Row:
    """One solver's starts: (objective or inf when not feasible, iterations) per start, and seconds."""

    name: str
    ends: list = field(default_factory=list)
    seconds: float = 0.0
    polished: list = field(default_factory=list)
    polish_seconds: float = 0.0


def ended(nlp: NLP, x: np.ndarray, success: bool) -> float:
    """The grid objective where a start ended, inf when it did not end feasible."""
    merit, excess = (float(v) for v in nlp.merit(np.clip(x[:nlp.n], 0.0, 1.0)))
    return nlp.denormalise(merit) if success and excess <= FEASIBLE_ATOL else np.inf


def bench(config: str, starts: int, seed: int, jit: bool = True) -> tuple[dict[str, Row], float]:
    """Every solver from the same ``starts`` points; the rows and the best
    grid objective of all of them (``jit``: the compiled SQP row too)."""
    spec = load_studies([config], "cold_starts")[0]
    rival = Rival(spec, exact=True)
    nlp = rival.nlp
    nlp.solver("full"), nlp.solver("full", warm=True)
    derived, inputs = nlp.shared["derived"], nlp.inputs()
    ipopt = {name: ca.nlpsol("variant", "ipopt", nlp.source(),
                             {**nlp._OPTIONS, **kkt.ipopt_options(nlp.linear_solver), "ipopt.max_iter": 1000,
                              **options, "cache": derived})
             for name, options in IPOPT_VARIANTS.items()}
    t0 = time.perf_counter()
    sqp = {name: ca.nlpsol("sqp", "sqpmethod", nlp._oracle,
                           {**_QUIET, "qpsol": "qpoases", "qpsol_options": {"printLevel": "none", "error_on_fail": False},
                            **options})
           for name, options in SQP_VARIANTS.items() if jit or "jit" not in options}
    print(f"\n== {spec.name} ({config}): {starts} cold starts, seed {seed}, one core; {nlp.n} + 1 variables, "
          f"{len(nlp.lbg)} rows; SQP instances built in {time.perf_counter() - t0:.1f} s (jit included)")
    rows = {name: Row(name) for name in ["IPOPT shipped", *(f"IPOPT + {k}" for k in ipopt),
                                         *(f"SQP {k}" for k in sqp), "SLSQP-exact"]}
    for z in latin_hypercube(starts, nlp.n, seed):
        x0 = np.append(z, nlp.tight(z))
        t0 = time.perf_counter()
        s = nlp.solve(z)
        row = rows["IPOPT shipped"]
        row.seconds += time.perf_counter() - t0
        row.ends.append((s.objective if s.success and s.violation <= FEASIBLE_ATOL else np.inf, s.iterations))
        for name, solver in ipopt.items():
            t0 = time.perf_counter()
            sol = solver(x0=x0, **inputs)
            row = rows[f"IPOPT + {name}"]
            row.seconds += time.perf_counter() - t0
            st = solver.stats()
            row.ends.append((ended(nlp, np.array(sol["x"]).ravel(), st["success"]), st["iter_count"]))
        for name, solver in sqp.items():
            t0 = time.perf_counter()
            sol = solver(x0=x0, **inputs)
            row = rows[f"SQP {name}"]
            row.seconds += time.perf_counter() - t0
            st, x = solver.stats(), np.array(sol["x"]).ravel()
            row.ends.append((ended(nlp, x, st["success"]), st["iter_count"]))
            t0 = time.perf_counter()
            p = nlp.solve(np.clip(x[:nlp.n], 0, 1),
                          warm=WarmState(x, *(np.array(sol[k]).ravel() for k in ("lam_x", "lam_g"))))
            row.polish_seconds += time.perf_counter() - t0
            row.polished.append((p.objective if p.success and p.violation <= FEASIBLE_ATOL else np.inf, p.iterations))
        a = rival.solve(z)
        row = rows["SLSQP-exact"]
        row.seconds += a.seconds
        row.ends.append((a.objective if a.grid_feasible else np.inf, a.iterations))
    return rows, min(o for r in rows.values() for o, _ in r.ends + r.polished)


def report(rows: dict[str, Row], best: float) -> None:
    at = lambda ends: sum(1 for o, _ in ends if o <= best * (1 + SAME_BEST_RTOL))  # noqa: E731
    print(f"best grid objective of all rows {best:.9g}; at best: within {SAME_BEST_RTOL:g} of it, "
          f"feasible to {FEASIBLE_ATOL:g}")
    print(f"{'solver':<30}{'ms/start':>9}{'iter':>7}{'feasible':>10}{'at best':>9}{'ms/best':>9}"
          f"   {'polished: +ms/start':>19}{'iter':>6}{'at best':>9}{'ms/best':>9}")
    per_best = {}
    for r in rows.values():
        n = len(r.ends)
        feasible = sum(1 for o, _ in r.ends if np.isfinite(o))
        hits = at(r.ends)
        per_best[r.name] = 1e3 * r.seconds / hits if hits else np.inf
        line = (f"{r.name:<30}{1e3 * r.seconds / n:>9.2f}{np.mean([i for _, i in r.ends]):>7.1f}"
                f"{f'{feasible}/{n}':>10}{f'{hits}/{n}':>9}{per_best[r.name]:>9.2f}")
        if r.polished:
            hp = at(r.polished)
            total = 1e3 * (r.seconds + r.polish_seconds)
            line += (f"   {1e3 * r.polish_seconds / n:>19.2f}{np.mean([i for _, i in r.polished]):>6.1f}"
                     f"{f'{hp}/{n}':>9}{total / hp if hp else np.inf:>9.2f}")
        print(line)
    bar = per_best["SLSQP-exact"] / 2
    fastest = min((k for k in per_best if k != "SLSQP-exact"), key=per_best.get)
    print(f"item 2 needs dampopt's time to a best <= half SLSQP-exact's here: {bar:.2f} ms; the cheapest "
          f"cold start per best above is {fastest} at {per_best[fastest]:.2f} ms, before any of the run's "
          f"other stages (screening, tunnelling, exchange, verification)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("configs", nargs="*", default=["configs/modelA.yaml", "configs/modelB_relaxed.yaml"])
    ap.add_argument("--starts", type=int, default=128)
    ap.add_argument("--seed", type=int, default=11)
    ap.add_argument("--quick", action="store_true", help="4 starts (the tests)")
    args = ap.parse_args()
    for config in args.configs:
        report(*bench(config, 4 if args.quick else args.starts, args.seed, jit=not args.quick))


if __name__ == "__main__":
    main()
