"""The strong rivals of issue 19 and the side-by-side benchmark its speed goals
are judged by.

    OPENBLAS_NUM_THREADS=1 python benchmarks/rivals.py [CONFIG ...] [--repeat 5] [--starts 64]

(the script pins BLAS to one thread itself, before NumPy is imported; the
default configs are configs/modelA.yaml and configs/modelB_relaxed.yaml).

The rivals, written as a careful user would write them: SciPy's SLSQP on the
same epigraph NLP dampopt solves (``NLP.functions``: the same objective band,
travel and harshness rows, rod-area and validity constraints, the same
unit-scaled variables, log10 where dampopt uses it),

* ``SLSQP-exact``: the constraint Jacobian exact, from one CasADi ``jacobian``
  Function built once per study (the epigraph objective t is linear: its
  gradient is the unit vector in both rivals);
* ``SLSQP-FD``: the constraints' Jacobian by SciPy's finite differences;

each start from a true Latin hypercube (``scipy.stats.qmc.LatinHypercube``,
an independent permutation per coordinate), seeded, in dampopt's unit box.
Each rival answer is checked on dampopt's own dense verification grid
(``optimise.verify.verify`` on the answer's parameters, as ``Study.evaluate``
runs it, without the passivity check, which no rival row constrains): it
counts as a best when every constraint holds to 0.2 % of its limit (travel,
harshness, Ar/Ap; validity rows ≥ −1e-6) and its verified improvement is
within 0.01 percentage points of the best verified improvement (dampopt's
verified optimum, whose constraints hold to 1e-6: a rival answer that gains
a little more by using the 0.2 % allowed still counts). The check is the judge's: it is
not charged to the rival.

Per repetition, interleaved: dampopt's ``Study.optimise(workers=1)``,
SLSQP-exact (STARTS starts in this process), the CLI ``dampopt run CONFIG
--workers 1 --quiet`` (a subprocess), the exact rival's own multistart process
(a subprocess: import, build, STARTS starts, its best answer), SLSQP-FD
(STARTS starts). Repetition r draws the rivals' hypercube with seed
study.multistart.seed + r (the same points for both rivals and the rival process);
dampopt runs its config as shipped (deterministic: the same records every
repetition). Times are medians over the repetitions; a rival's share of
starts at a best (p) is pooled over them.

Time to a best: for a rival, its median time per start ÷ p (the build of its
CasADi functions, once per study, is printed apart and not charged); for
dampopt, the run's wall time ÷ its independent cold random starts (origin
``unscreened``: not the screened, seeded or tunnelling ones) that end within
1e-6 (relative) of the run's best objective. n95 = ⌈ln 0.05 / ln(1 − p)⌉
starts give a best with 95 % probability; the rival's n95 time is n95 × its
time per start.

Apart, after the one-core table (``--no-multicore`` leaves it out): the
quick start, ``dampopt run configs/modelB_relaxed.yaml --workers 2``, median
of the repetitions (item 1's 2-core line; never the headline).

``python benchmarks/rivals.py --process CONFIG --seed S --starts N`` is the
rival's own multistart process (what the benchmark times as a subprocess);
it prints its best answer as JSON.
"""

from __future__ import annotations

import _pinned  # noqa: F401 — first: BLAS pinned to one thread before NumPy is imported
import os  # noqa: E402

import argparse  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import shutil  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from dataclasses import dataclass  # noqa: E402
from pathlib import Path  # noqa: E402

import casadi as ca  # noqa: E402
import numpy as np  # noqa: E402
from scipy.optimize import minimize  # noqa: E402
from scipy.stats import qmc  # noqa: E402

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent

from dampopt.optimise.problem import FEASIBLE_ATOL, StudyFunctions  # noqa: E402
from dampopt.optimise.runner import Grids, study_nlp  # noqa: E402
from dampopt.optimise.verify import verify  # noqa: E402

#: a rival answer counts when each constraint holds to this (relative to its limit) on the dense grid …
CONSTRAINT_RTOL = 2e-3
#: … its validity rows (O(1), ≥ 0) to this …
VALIDITY_ATOL = 1e-6
#: … and its verified improvement is within this many percentage points of the best
IMPROVEMENT_PP = 0.01
#: dampopt's starts count at the best within this of the run's best objective (relative)
SAME_BEST_RTOL = 1e-6
#: SLSQP's options: SciPy's default ftol, the shortest time to a best on both studies of 1e-6 ... 1e-12
#: (``--ftol-scan``; docs/benchmarks.md, "Rivals"); maxiter above SciPy's 100 so that no start is cut short
SLSQP_OPTIONS = {"maxiter": 500, "ftol": 1e-6}


def latin_hypercube(n: int, dim: int, seed: int) -> np.ndarray:
    """A true Latin hypercube: an independent random permutation per coordinate."""
    return qmc.LatinHypercube(d=dim, seed=seed).random(n)


@dataclass
class Answer:
    """One rival start: where it ended (unit-scaled z, physical x), its grid
    objective and constraint excess, SLSQP's verdict, iterations and seconds."""

    z: np.ndarray
    x: np.ndarray
    objective: float
    excess: float
    success: bool
    iterations: int
    seconds: float

    @property
    def grid_feasible(self) -> bool:
        return self.success and self.excess <= FEASIBLE_ATOL


class Rival:
    """SciPy SLSQP on a study's epigraph NLP: min t s.t. g(z, t) within its
    bounds, 0 ≤ z ≤ 1; ``exact`` gives it the constraint Jacobian from CasADi."""

    def __init__(self, spec, exact: bool = True, options: dict | None = None):
        t0 = time.perf_counter()
        self.spec = spec
        self.fns = StudyFunctions(spec)
        self.grids = Grids(spec)
        self.nlp = nlp = study_nlp(self.fns, self.grids)
        if not nlp.epigraph:
            raise SystemExit(f"{spec.name}: the rivals are written for min-max (epigraph) studies")
        self.exact = exact
        self.options = dict(SLSQP_OPTIONS if options is None else options)
        n = nlp.n
        v = ca.SX.sym("v", n + 1)
        _, g = nlp.functions(v)
        up, lo = np.isfinite(nlp.ubg), np.isfinite(nlp.lbg)
        # g ≤ ubg and g ≥ lbg as one vector ≥ 0 (SciPy's 'ineq')
        c = ca.vertcat(ca.DM(nlp.ubg[up]) - g[np.flatnonzero(up).tolist()],
                       g[np.flatnonzero(lo).tolist()] - ca.DM(nlp.lbg[lo]))
        self._c = ca.Function("c", [v], [c])
        self._jac = ca.Function("jac_c", [v], [ca.densify(ca.jacobian(c, v))]) if exact else None
        self.rows = int(c.numel())
        self._grad = np.zeros(n + 1)
        self._grad[-1] = 1.0
        self.bounds = [(0.0, 1.0)] * n + [(None, None)]
        self.build_s = time.perf_counter() - t0

    @property
    def name(self) -> str:
        return "SLSQP-exact" if self.exact else "SLSQP-FD"

    def constraint(self) -> dict:
        con = {"type": "ineq", "fun": lambda v: np.asarray(self._c(v)).ravel()}
        if self.exact:
            con["jac"] = lambda v: np.asarray(self._jac(v))
        return con

    def solve(self, z0: np.ndarray) -> Answer:
        nlp = self.nlp
        t0 = time.perf_counter()
        v0 = np.append(z0, float(nlp.peak2(z0)))
        r = minimize(lambda v: v[-1], v0, jac=lambda v: self._grad, method="SLSQP", bounds=self.bounds,
                     constraints=[self.constraint()], options=self.options)
        seconds = time.perf_counter() - t0
        z = np.clip(r.x[:nlp.n], 0.0, 1.0)
        merit, excess = (float(m) for m in nlp.merit(z))
        return Answer(z, self.fns.physical(z), nlp.denormalise(merit), max(excess, 0.0), bool(r.success),
                      int(r.nit), seconds)

    def multistart(self, starts: int, seed: int) -> tuple[list[Answer], float]:
        """``starts`` starts from a seeded Latin hypercube: the answers and the loop's wall time."""
        t0 = time.perf_counter()
        answers = [self.solve(z) for z in latin_hypercube(starts, self.nlp.n, seed)]
        return answers, time.perf_counter() - t0


@dataclass
class Check:
    """An answer on dampopt's dense verification grid."""

    improvement: float   # % of the objective metric, verified
    ok: bool             # every constraint within CONSTRAINT_RTOL (validity VALIDITY_ATOL)
    worst: str           # the constraint nearest to (or furthest past) its limit


def check(rival: Rival, x: np.ndarray) -> Check:
    """Verify tuned values x on the dense grid (``verify``, as ``Study.evaluate``
    runs it, passivity left out) and judge the constraints with the rivals' tolerance."""
    spec = rival.spec
    ver = verify(rival.fns, x, rival.grids.points, physics=False)
    ratios = {c.label: ver.measured[c.quantity.key].value / c.limit for c in spec.constraints}
    ok = all(np.isfinite(r) and r <= 1 + CONSTRAINT_RTOL for r in ratios.values())
    ok = ok and all(v >= -VALIDITY_ATOL for v in ver.validity.values())
    ok = ok and not any("finite" in str(v.constraint) for v in ver.violations)
    worst = max(ratios, key=ratios.get) if ratios else "-"
    impr = ver.improvement_pct[spec.objective.metric]
    return Check(float(impr) if np.isfinite(impr) else -math.inf, bool(ok),
                 f"{worst} {ratios[worst]:.5f}" if ratios else "-")


def n95(p: float) -> float:
    """Starts for a 95 %-likely best at a per-start share p."""
    if p <= 0:
        return math.inf
    if p >= 1:
        return 1
    return math.ceil(math.log(0.05) / math.log(1 - p))


# ---------------------------------------------------------------------- subprocesses

def child_env() -> dict:
    env = dict(os.environ)
    src = str(ROOT / "src")
    env["PYTHONPATH"] = src + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    return env


def timed(cmd: list[str]) -> tuple[float, str]:
    t0 = time.perf_counter()
    out = subprocess.run(cmd, cwd=ROOT, env=child_env(), capture_output=True, text=True)
    seconds = time.perf_counter() - t0
    if out.returncode:
        raise SystemExit(f"{' '.join(cmd)} failed ({out.returncode}):\n{out.stderr[-2000:]}")
    return seconds, out.stdout


def cli_run(config: str, workers: int = 1) -> float:
    """The whole CLI process: ``dampopt run CONFIG --workers W --out TMP --quiet``."""
    tmp = Path(tempfile.mkdtemp(prefix="rivals_cli_"))
    try:
        seconds, _ = timed([sys.executable, "-m", "dampopt", "run", config, "--workers", str(workers),
                            "--out", str(tmp / "out"), "--quiet"])
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return seconds


def rival_process(config: str, starts: int, seed: int) -> tuple[float, dict]:
    """The exact rival's own multistart as a user's script: a fresh process."""
    seconds, out = timed([sys.executable, str(Path(__file__).resolve()), "--process", config,
                          "--starts", str(starts), "--seed", str(seed)])
    return seconds, json.loads(out.strip().splitlines()[-1])


def process_main(config: str, starts: int, seed: int) -> None:
    """The rival's multistart process: build, ``starts`` starts, the best grid-feasible answer."""
    from dampopt import load_study

    rival = Rival(load_study(config), exact=True)
    answers, wall = rival.multistart(starts, seed)
    feasible = [a for a in answers if a.grid_feasible] or answers
    best = min(feasible, key=lambda a: a.objective)
    print(json.dumps({"objective": best.objective, "x": best.x.tolist(), "loop_s": wall,
                      "build_s": rival.build_s}))


# ---------------------------------------------------------------------- the benchmark

def dampopt_run(config: str) -> dict:
    """``Study.optimise(workers=1)`` in this process, and its starts by origin."""
    from dampopt import Study

    study = Study.from_yaml(config)
    t0 = time.perf_counter()
    res = study.optimise(workers=1)
    wall = time.perf_counter() - t0
    rows = list(res.starts)
    feasible = [r for r in rows if int(r["success"]) and float(r["violation"]) <= FEASIBLE_ATOL]
    best = min(float(r["objective"]) for r in feasible)
    at = [r for r in feasible if float(r["objective"]) <= best * (1 + SAME_BEST_RTOL)]
    origins = sorted({r["origin"] for r in rows})
    return {"wall": wall, "best": best, "verified": res.verified,
            "value": res.objective.value, "improvement": res.improvement_pct[res.objective.metric],
            "x": [res.parameters[n] for n in res.tuned],
            "cold": sum(1 for r in rows if r["origin"] == "unscreened"),
            "cold_at": sum(1 for r in at if r["origin"] == "unscreened"),
            "by_origin": {o: (sum(1 for r in at if r["origin"] == o), sum(1 for r in rows if r["origin"] == o))
                          for o in origins}}


def verdict(ok: bool) -> str:
    return "met" if ok else "NOT met"


def bench(config: str, repeat: int, starts: int, with_fd: bool, log) -> dict:
    from dampopt import load_study

    spec = load_study(config)
    exact, fd = Rival(spec, exact=True), Rival(spec, exact=False)
    log(f"{spec.name}: rivals built (SLSQP-exact {exact.build_s:.2f} s, incl. the jacobian Function; "
        f"SLSQP-FD {fd.build_s:.2f} s); {exact.nlp.n} + 1 variables, {exact.rows} constraint rows")
    runs = {"dampopt": [], "cli": [], "process": [], "exact": [], "fd": []}
    answers = {"exact": [], "fd": []}
    process_best, inprocess_best = [], []
    for rep in range(repeat):
        seed = spec.multistart.seed + rep
        d = dampopt_run(config)
        runs["dampopt"].append(d)
        a, wall = exact.multistart(starts, seed)
        runs["exact"].append(wall)
        answers["exact"] += a
        inprocess_best.append(min((x for x in a if x.grid_feasible), key=lambda x: x.objective, default=None))
        runs["cli"].append(cli_run(config))
        secs, best = rival_process(config, starts, seed)
        runs["process"].append(secs)
        process_best.append(best)
        if with_fd:
            a, wall = fd.multistart(starts, seed)
            runs["fd"].append(wall)
            answers["fd"] += a
        log(f"  repetition {rep + 1}/{repeat} (seed {seed}): dampopt {d['wall']:.2f} s, CLI {runs['cli'][-1]:.2f} s, "
            f"exact {runs['exact'][-1]:.2f} s, process {secs:.2f} s"
            + (f", FD {runs['fd'][-1]:.2f} s" if with_fd else ""))
    # the judge: every rival answer on the dense grid (not timed)
    t0 = time.perf_counter()
    checks = {k: [check(exact, a.x) for a in v] for k, v in answers.items()}
    log(f"  dense-grid checks of {sum(len(v) for v in checks.values())} answers: {time.perf_counter() - t0:.1f} s")
    d0 = runs["dampopt"][0]
    rival_best = max((c.improvement for v in checks.values() for c in v if c.ok), default=-math.inf)
    # the reference: dampopt's verified optimum (its constraints hold to 1e-6); a rival answer may
    # gain a little more improvement by using the 0.2 % of travel it is allowed, and still counts
    best_impr = d0["improvement"] if d0["verified"] else rival_best
    return {"spec": spec, "exact": exact, "fd": fd, "runs": runs, "answers": answers, "checks": checks,
            "best_impr": best_impr, "rival_best": rival_best, "process_best": process_best,
            "inprocess_best": inprocess_best, "starts": starts,
            "repeat": repeat}


def report(r: dict, out) -> None:
    spec, runs = r["spec"], r["runs"]
    med = lambda xs: float(np.median(xs)) if xs else math.nan  # noqa: E731
    d = runs["dampopt"]
    d0 = d[0]
    wall = med([x["wall"] for x in d])
    cli = med(runs["cli"])
    proc = med(runs["process"])
    same = all(x["by_origin"] == d0["by_origin"] and x["value"] == d0["value"] for x in d)
    out(f"\n== {spec.name} ({spec.path}): {r['repeat']} repetitions, interleaved, one core each "
        f"(BLAS 1 thread, workers=1)")
    out(f"dampopt verified optimum: objective {d0['value']:.7g}, improvement {d0['improvement']:.4f} %, "
        f"verified {d0['verified']}; every repetition the same records: {same}")
    out(f"best verified improvement (the judge's reference): {r['best_impr']:.4f} % "
        f"(best passing rival answer {r['rival_best']:.4f} %)")
    origin = ", ".join(f"{o} {a}/{n}" for o, (a, n) in d0["by_origin"].items())
    out(f"dampopt starts within {SAME_BEST_RTOL:g} of its best {d0['best']:.9g}: {origin}")
    t_best_d = wall / d0["cold_at"] if d0["cold_at"] else math.inf
    out(f"{'solver':<26}{'wall s':>9}{'s/start':>9}{'at best':>11}{'p':>8}{'s to best':>11}{'n95':>6}"
        f"{'n95 s':>8}{'grid 1e-6':>11}")
    cold = f"{d0['cold_at']}/{d0['cold']}"
    share = d0["cold_at"] / d0["cold"] if d0["cold"] else math.nan
    per = wall / sum(n for _, n in d0["by_origin"].values())
    out(f"{'dampopt optimise(1 core)':<26}{wall:>9.2f}{per:>9.4f}{cold:>11}{share:>8.3f}{t_best_d:>11.3f}")
    rival = {}
    for key in ("exact", "fd"):
        if not runs[key]:
            continue
        a, c = r["answers"][key], r["checks"][key]
        hits = sum(1 for x in c if x.ok and x.improvement >= r["best_impr"] - IMPROVEMENT_PP)
        p = hits / len(a)
        tps = med([w / r["starts"] for w in runs[key]])
        best_grid = min((x.objective for x in a if x.grid_feasible), default=math.inf)
        grid_hits = sum(1 for x in a if x.grid_feasible and x.objective <= min(best_grid, d0["best"]) * (1 + SAME_BEST_RTOL))
        n = n95(p)
        rival[key] = {"p": p, "tps": tps, "t_best": tps / p if p else math.inf, "n95": n, "n95_s": n * tps,
                      "wall": med(runs[key])}
        name = r[key].name
        out(f"{name:<26}{med(runs[key]):>9.2f}{tps:>9.4f}{f'{hits}/{len(a)}':>11}{p:>8.3f}"
            f"{rival[key]['t_best']:>11.3f}{n:>6}{n * tps:>8.2f}{f'{grid_hits}/{len(a)}':>11}")
    out("  at best: dampopt's cold random (unscreened) starts within 1e-6 of its best; a rival's answers passing "
        "the dense-grid check. s/start: dampopt's wall ÷ all its starts. grid 1e-6: rival answers within 1e-6 of "
        "the best grid objective (information)")
    out(f"{'dampopt run (CLI process)':<26}{cli:>9.2f}")
    pb = r["process_best"]
    loop, build = (float(np.median([b[k] for b in pb])) for k in ("loop_s", "build_s"))
    out(f"{'SLSQP-exact process':<26}{proc:>9.2f}   ({r['starts']} starts {loop:.2f} s, build {build:.2f} s, "
        f"the rest interpreter start and imports)")
    rng = lambda xs: f"{min(xs):.2f}-{max(xs):.2f}"  # noqa: E731
    out(f"  ranges over the repetitions (s): dampopt {rng([x['wall'] for x in d])}, CLI {rng(runs['cli'])}, "
        f"rival process {rng(runs['process'])}, SLSQP-exact {rng(runs['exact'])}"
        + (f", SLSQP-FD {rng(runs['fd'])}" if runs["fd"] else ""))
    pchecks = [check(r["exact"], np.array(b["x"])) for b in pb]
    passing = sum(1 for c in pchecks if c.ok and c.improvement >= r["best_impr"] - IMPROVEMENT_PP)
    same_answer = all(i is not None and abs(b["objective"] - i.objective) <= 1e-12 * abs(i.objective)
                      for b, i in zip(pb, r["inprocess_best"]))
    out(f"  the process's best answer passes the dense-grid check in {passing}/{len(pb)} repetitions "
        f"(the same answer as the in-process SLSQP-exact run of that seed: {same_answer})")
    iters = {k: np.mean([x.iterations for x in r["answers"][k]]) for k in ("exact", "fd") if r["answers"][k]}
    out("  SLSQP iterations per start (mean): " + ", ".join(f"{r[k].name} {v:.1f}" for k, v in iters.items()))
    # goals (issue 19 items 1-2)
    out("goals (issue 19):")
    if spec.name == "modelA":
        out(f"  1. verified optimum <= 2 s in-process (Model A): {wall:.2f} s, ratio {wall / 2:.2f} -> {verdict(wall <= 2)}")
        out(f"  1. CLI run <= the exact rival's {r['starts']}-start process: {cli:.2f} s / {proc:.2f} s = "
            f"{cli / proc:.2f} -> {verdict(cli <= proc)}")
    else:
        out(f"  (item 1 is judged on Model A; here: in-process {wall:.2f} s, CLI/rival process "
            f"{cli / proc:.2f})")
    for key, bar in (("exact", 2), ("fd", 10)):
        if key in rival:
            ratio = rival[key]["t_best"] / t_best_d
            out(f"  2. time to a best >= {bar}x shorter than {r[key].name}: {rival[key]['t_best']:.3f} s / "
                f"{t_best_d:.3f} s = {ratio:.2f}x -> {verdict(ratio >= bar)}"
                + (f" (dampopt {1 / ratio:.1f}x longer)" if 0 < ratio < 1 else ""))
    for key in ("exact", "fd"):
        if key in rival:
            ratio = wall / rival[key]["n95_s"]
            out(f"  2. whole verified run <= 2x {r[key].name}'s n95 time: {wall:.2f} s / "
                f"{rival[key]['n95_s']:.2f} s = {ratio:.2f}x -> {verdict(ratio <= 2)}"
                + ("" if key == "exact" else " (information: the goal names the exact rival)"))


FTOL_SCAN = (1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-12)


def ftol_scan(config: str, starts: int, out) -> None:
    """The choice of SLSQP's ftol: each rival at each ftol from the same
    hypercube, judged as in the benchmark against dampopt's verified optimum."""
    from dampopt import Study, load_study

    spec = load_study(config)
    res = Study.from_yaml(config).optimise(workers=1)
    best = res.improvement_pct[res.objective.metric]
    out(f"\n== ftol scan, {spec.name}: {starts} starts (seed {spec.multistart.seed}), against {best:.4f} %")
    out(f"{'rival':<13}{'ftol':>8}{'s/start':>9}{'iter':>7}{'at best':>10}{'s to best':>11}{'n95 s':>8}")
    for exact in (True, False):
        for ftol in FTOL_SCAN:
            rival = Rival(spec, exact=exact, options={**SLSQP_OPTIONS, "ftol": ftol})
            answers, wall = rival.multistart(starts, spec.multistart.seed)
            hits = sum(1 for a in answers if (c := check(rival, a.x)).ok and c.improvement >= best - IMPROVEMENT_PP)
            tps, p = wall / starts, hits / starts
            out(f"{rival.name:<13}{ftol:>8.0e}{tps:>9.4f}{np.mean([a.iterations for a in answers]):>7.1f}"
                f"{f'{hits}/{starts}':>10}{tps / p if p else math.inf:>11.3f}{n95(p) * tps:>8.2f}")


QUICKSTART = "configs/modelB_relaxed.yaml"


def quickstart(repeat: int, out, log) -> None:
    """Item 1's multi-core line, apart from the one-core table: the quick start on 2 cores."""
    secs = []
    for rep in range(repeat):
        secs.append(cli_run(QUICKSTART, workers=2))
        log(f"  quick start {rep + 1}/{repeat}: {secs[-1]:.2f} s")
    wall = float(np.median(secs))
    out(f"\n== multi-core (not the headline): dampopt run {QUICKSTART} --workers 2 --quiet, "
        f"{repeat} repetitions: median {wall:.2f} s (range {min(secs):.2f}-{max(secs):.2f})")
    out(f"  1. quick start <= 4 s on 2 cores with a warm cache: "
        f"{wall:.2f} s, ratio {wall / 4:.2f} -> {verdict(wall <= 4)}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("configs", nargs="*", default=["configs/modelA.yaml", "configs/modelB_relaxed.yaml"])
    ap.add_argument("--repeat", type=int, default=5, help="interleaved repetitions (median; default 5)")
    ap.add_argument("--starts", type=int, default=64, help="rival starts per repetition (default 64)")
    ap.add_argument("--no-fd", action="store_true", help="leave out SLSQP-FD")
    ap.add_argument("--no-multicore", action="store_true",
                    help="leave out the multi-core quick start (dampopt run QUICKSTART --workers 2)")
    ap.add_argument("--ftol-scan", action="store_true",
                    help="instead of the benchmark: each rival at several SLSQP ftol values (how ftol was chosen)")
    ap.add_argument("--process", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--seed", type=int, default=1, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.process:
        process_main(args.configs[0], args.starts, args.seed)
        return
    if args.ftol_scan:
        for c in args.configs:
            ftol_scan(c, args.starts, print)
        return
    log = lambda s: print(s, file=sys.stderr, flush=True)  # noqa: E731
    load = os.getloadavg()
    print(f"load average at start {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}; {os.cpu_count()} cores; "
          f"python {sys.version.split()[0]}, casadi {ca.__version__}")
    results = [bench(c, args.repeat, args.starts, not args.no_fd, log) for c in args.configs]
    for r in results:
        report(r, print)
    if not args.no_multicore:
        quickstart(args.repeat, print, log)
    load = os.getloadavg()
    print(f"\nload average at end {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")


if __name__ == "__main__":
    main()
