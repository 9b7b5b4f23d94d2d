"""IPOPT with exact derivatives (dampopt) against SciPy SLSQP with finite
differences, on the same Model A problem, the same starts, in one run.

    python benchmarks/slsqp_vs_ipopt.py [configs/modelA.yaml] [--repeat N (default 10)]

Both solve the same epigraph NLP (same objective band points, travel points,
rod-area and validity constraints, same unit-scaled variables); SLSQP calls
the same CasADi functions numerically, without their derivatives, as a user
wrapping the model in SciPy would. Rows:

* dampopt's multistart (screened starts, IPOPT), single-process, so that its
  per-start time compares; screening time is charged to its starts;
* the same, on all cores, as ``dampopt run`` does (wall time only);
* SLSQP from dampopt's screened starts (screening not charged to SLSQP);
* SLSQP from the raw Latin-hypercube starts of the same seed: the loop a user
  would write.

A start "reaches the best optimum" when it is feasible (constraint excess
≤ 1e-6) and its peak is within 0.01 % of the best any row found.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from scipy.optimize import minimize

from _studies import load_studies

from dampopt.optimise.multistart import default_workers, latin_hypercube, solve_starts
from dampopt.optimise.problem import NLP, SAME_OPTIMUM_RTOL, StudyFunctions
from dampopt.optimise.runner import Grids, study_nlp


def slsqp(nlp: NLP, z0: np.ndarray) -> tuple[float, float, float, int]:
    """One SLSQP start: (peak, excess, seconds, iterations)."""
    n = nlp.n
    finite_u, finite_l = np.isfinite(nlp.ubg), np.isfinite(nlp.lbg)

    def ineq(x):  # one evaluation of the constraints per call, as g(x) ≤ ubg and g(x) ≥ lbg
        g = np.array(nlp.functions(x)[1]).ravel()
        return np.concatenate([nlp.ubg[finite_u] - g[finite_u], g[finite_l] - nlp.lbg[finite_l]])

    cons = [{"type": "ineq", "fun": ineq}]
    x0 = np.append(z0, float(nlp.peak2(z0)))
    bounds = [(0.0, 1.0)] * n + [(None, None)]
    t0 = time.perf_counter()
    r = minimize(lambda x: x[-1], x0, jac=lambda x: np.eye(n + 1)[-1], method="SLSQP",
                 bounds=bounds, constraints=cons, options={"maxiter": 500, "ftol": 1e-9})
    seconds = time.perf_counter() - t0
    merit, excess = (float(v) for v in nlp.merit(np.clip(r.x[:n], 0, 1)))
    return nlp.denormalise(merit), max(excess, 0.0), seconds, int(r.nit)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("config", nargs="?", default="configs/modelA.yaml")
    # 10 seeds: about one SLSQP start in five reaches the best, and with fewer
    # seeds that count is too small a sample for a ratio near the target
    ap.add_argument("--repeat", type=int, default=10, help="multistarts with seeds seed, seed+1, ...")
    args = ap.parse_args()
    study = load_studies([args.config], "slsqp_vs_ipopt")[0]
    nlp = study_nlp(StudyFunctions(study), Grids(study))
    t0 = time.perf_counter()  # built once per study, as the NLP above: not charged to either row
    nlp.coarse.solver("screen"), nlp.coarse.solver("resume", warm=True), nlp.solver("full", warm=True)
    print(f"IPOPT instances (screening on the coarse grid, continuation on the full one) built in "
          f"{time.perf_counter() - t0:.2f} s")
    ipopt, ipopt_par = "IPOPT, dampopt starts, 1 core", f"IPOPT, dampopt starts, {default_workers()} cores"
    sl_same, sl_raw = "SLSQP-FD, dampopt starts", "SLSQP-FD, raw LHS starts"
    rows = {ipopt: [], ipopt_par: [], sl_same: [], sl_raw: []}
    walls = {k: 0.0 for k in rows}
    for rep in range(args.repeat):
        seed = study.multistart.seed + rep
        t0 = time.perf_counter()
        recs, _ = solve_starts(nlp, study.multistart.starts, seed, study.multistart.screen_factor, workers=1)
        walls[ipopt] += time.perf_counter() - t0
        rows[ipopt] += [(r.objective, r.violation, r.time_s, r.iterations) for r in recs]
        t0 = time.perf_counter()
        par, _ = solve_starts(nlp, study.multistart.starts, seed, study.multistart.screen_factor, workers=default_workers())
        walls[ipopt_par] += time.perf_counter() - t0
        rows[ipopt_par] += [(r.objective, r.violation, r.time_s, r.iterations) for r in par]
        starts = [np.array([t.to_unit(v) for t, v in zip(study.tuned, r.x0)]) for r in recs]
        for key, zs in ((sl_same, starts), (sl_raw, latin_hypercube(study.multistart.starts, nlp.n, seed))):
            t0 = time.perf_counter()
            rows[key] += [slsqp(nlp, z) for z in zs]
            walls[key] += time.perf_counter() - t0
    best = min(o for k in rows for o, v, _, _ in rows[k] if v <= 1e-6)
    print(f"{study.name}: {args.repeat}×{study.multistart.starts} starts, best peak {best:.6f} "
          f"({100 * (1 - best / nlp.baseline_peak):.2f} % relative-position improvement on the optimiser grid)")
    print(f"{'solver':<34}{'median s/start':>15}{'mean s/start':>13}{'iterations':>11}{'at best':>10}"
          f"{'wall s':>9}{'s per best':>12}{'own best':>11}")
    per_best, at_best = {}, {}
    for k, rs in rows.items():
        at = at_best[k] = sum(1 for o, v, _, _ in rs if v <= 1e-6 and o <= best * (1 + SAME_OPTIMUM_RTOL))
        per_best[k] = walls[k] / at if at else float("inf")
        print(f"{k:<34}{np.median([r[2] for r in rs]):>15.4f}{np.mean([r[2] for r in rs]):>13.4f}"
              f"{np.mean([r[3] for r in rs]):>11.1f}{f'{at}/{len(rs)}':>10}{walls[k]:>9.2f}{per_best[k]:>12.4f}"
              f"{min(o for o, v, _, _ in rs if v <= 1e-6):>11.5f}")
    for k, rs in rows.items():  # the same under a looser notion of "the same optimum"
        at = sum(1 for o, v, _, _ in rs if v <= 1e-6 and o <= best * 1.001)
        print(f"  within 0.1 % of the best: {k:<34} {at}/{len(rs)}, "
              f"{walls[k] / at if at else float('inf'):.4f} s per best")
    t_ip = np.mean([r[2] for r in rows[ipopt]])
    for key in (sl_same, sl_raw):
        t_sl = np.mean([r[2] for r in rows[key]])
        print(f"{key}: per-start time ratio SLSQP/IPOPT {t_sl / t_ip:.2f}; time-to-best ratio SLSQP/IPOPT "
              f"{per_best[key] / per_best[ipopt]:.2f} (1 core), {per_best[key] / per_best[ipopt_par]:.2f} "
              f"(IPOPT on {default_workers()} cores)")
    share, ratio = at_best[ipopt] / len(rows[ipopt]), per_best[sl_raw] / per_best[ipopt_par]
    print(f"issue-2 targets: IPOPT starts at the best {100 * share:.1f} % (>= 90 %: "
          f"{'met' if share >= 0.9 else 'NOT met'}); time to a best optimum, dampopt as it runs "
          f"({default_workers()} cores) vs the raw SLSQP loop, {ratio:.2f}x "
          f"(>= 5x: {'met' if ratio >= 5 else 'NOT met'})")


if __name__ == "__main__":
    main()
