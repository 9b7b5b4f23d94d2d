"""IPOPT with exact derivatives (dampopt) against SciPy SLSQP with finite
differences, on the same Model A problem, the same starts, in one run.

    python benchmarks/slsqp_vs_ipopt.py [configs/modelA.yaml] [--repeat N]

Both solve the same epigraph NLP (same objective band points, travel points,
rod-area and validity constraints, same unit-scaled variables); SLSQP calls
the same CasADi functions numerically, without their derivatives, as a user
wrapping the model in SciPy would. Both run single-process so per-start times
compare. SLSQP gets IPOPT's screened starts for free (screening time is
charged to IPOPT only). A start "reaches the best optimum" when it is feasible
(constraint excess ≤ 1e-6) and its peak is within 0.01 % of the best either
solver found.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from scipy.optimize import minimize

from dampopt import load_study
from dampopt.multistart import solve_starts
from dampopt.problem import NLP, SAME_OPTIMUM_RTOL, StudyFunctions
from dampopt.runner import Grids, _baseline_peak


def slsqp(nlp: NLP, z0: np.ndarray) -> tuple[float, float, float, int]:
    """One SLSQP start: (peak, excess, seconds, iterations)."""
    n = nlp.n
    finite_u, finite_l = np.isfinite(nlp.ubg), np.isfinite(nlp.lbg)

    def g(x):
        return np.array(nlp.functions(x)[1]).ravel()

    cons = [{"type": "ineq", "fun": lambda x: np.concatenate([nlp.ubg[finite_u] - g(x)[finite_u],
                                                              g(x)[finite_l] - nlp.lbg[finite_l]])}]
    x0 = np.append(z0, float(np.max(np.array(nlp.h2(z0)))))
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
    ap.add_argument("--repeat", type=int, default=1, help="multistarts with seeds seed, seed+1, ...")
    args = ap.parse_args()
    study = load_study(args.config)
    fns = StudyFunctions(study)
    grids = Grids(study)
    nlp = NLP(fns, grids.band, grids.travel, _baseline_peak(study, grids.band), study.screen_iterations)
    rows = {"IPOPT (exact derivatives)": [], "SLSQP (finite differences)": []}
    walls = {k: 0.0 for k in rows}
    for rep in range(args.repeat):
        t0 = time.perf_counter()
        recs, _ = solve_starts(nlp, study.starts, study.seed + rep, study.screen_factor, workers=1)
        walls["IPOPT (exact derivatives)"] += time.perf_counter() - t0
        rows["IPOPT (exact derivatives)"] += [(r.objective, r.violation, r.time_s, r.iterations) for r in recs]
        starts = [np.array([t.to_unit(v) for t, v in zip(study.tuned, r.x0)]) for r in recs]
        t0 = time.perf_counter()
        rows["SLSQP (finite differences)"] += [slsqp(nlp, z) for z in starts]
        walls["SLSQP (finite differences)"] += time.perf_counter() - t0
    best = min(o for k in rows for o, v, _, _ in rows[k] if v <= 1e-6)
    print(f"{study.name}: {args.repeat}×{study.starts} starts, best peak {best:.6f} "
          f"({100 * (1 - best / nlp.baseline_peak):.2f} % relative-position improvement on the optimiser grid)")
    print(f"{'solver':<28}{'median s/start':>15}{'mean s/start':>13}{'iterations':>11}{'at best':>10}"
          f"{'wall s':>9}{'s per best':>12}{'own best':>11}")
    per_best = {}
    for k, rs in rows.items():
        at = sum(1 for o, v, _, _ in rs if v <= 1e-6 and o <= best * (1 + SAME_OPTIMUM_RTOL))
        per_best[k] = walls[k] / at if at else float("inf")
        print(f"{k:<28}{np.median([r[2] for r in rs]):>15.4f}{np.mean([r[2] for r in rs]):>13.4f}"
              f"{np.mean([r[3] for r in rs]):>11.1f}{f'{at}/{len(rs)}':>10}{walls[k]:>9.2f}{per_best[k]:>12.4f}"
              f"{min(o for o, v, _, _ in rs if v <= 1e-6):>11.5f}")
    for k, rs in rows.items():  # the same under a looser notion of "the same optimum"
        at = sum(1 for o, v, _, _ in rs if v <= 1e-6 and o <= best * 1.001)
        print(f"  within 0.1 % of the best: {k:<28} {at}/{len(rs)}, "
              f"{walls[k] / at if at else float('inf'):.4f} s per best")
    ip, sl = per_best["IPOPT (exact derivatives)"], per_best["SLSQP (finite differences)"]
    t_ip = np.mean([r[2] for r in rows["IPOPT (exact derivatives)"]])
    t_sl = np.mean([r[2] for r in rows["SLSQP (finite differences)"]])
    print(f"per-start time ratio SLSQP/IPOPT: {t_sl / t_ip:.2f}; "
          f"time-to-best ratio SLSQP/IPOPT: {sl / ip:.2f}")


if __name__ == "__main__":
    main()
