"""A study as CasADi functions and as the min–max NLP that IPOPT solves.

The frequency responses are built once per study: as CasADi ``Function`` s of
(tuned parameter values, ω), mapped over dense grids for verification, and as
fractions in s (``rational``) whose coefficients give the NLP's rows. The NLP
is the epigraph form of the min–max objective

    min t  s.t.  |H(ωᵢ)|²/peak_baseline² ≤ t  (ωᵢ in the objective band),
                 |X_L/δ(ωⱼ)|² ≤ limit²       (ωⱼ in the travel range),
                 Ar ≤ k·Ap,  validity (Rh ≥ 0, …) ≥ 0,

in unit-scaled variables (log10 for parameters spanning decades), with exact
derivatives (IPOPT sees the CasADi Hessian of the Lagrangian).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import casadi as ca
import numpy as np

from . import kkt
from .cplx import jw
from .models import Baseline, Ports
from .quarter_car import responses
from .rational import Rational, abs2_on_axis
from .study import Study

#: relative step that counts as "the same optimum" across starts
SAME_OPTIMUM_RTOL = 1e-4


def road_weights(freqs_hz: np.ndarray, study: Study) -> np.ndarray:
    """Trapezoidal weights × the road PSD G(f): Σ w·|H|² ≈ ∫|H|²·G df."""
    f = np.asarray(freqs_hz, dtype=float)
    dw = np.zeros_like(f)
    dw[1:] += np.diff(f) / 2
    dw[:-1] += np.diff(f) / 2
    return dw * study.road.psd(f)


def band_grid(lo: float, hi: float, points: int, edges: tuple[tuple[float, float], ...]) -> np.ndarray:
    """Linear grid over [lo, hi] with the given band edges added exactly."""
    extra = [e for band in edges for e in band]
    return np.unique(np.concatenate([np.linspace(lo, hi, points), extra]))


class StudyFunctions:
    """Numeric and symbolic responses of a study's model and of the baseline."""

    def __init__(self, study: Study):
        self.study = study
        self.model = study.model
        self.names = [t.name for t in study.tuned]
        x = ca.SX.sym("x", len(self.names))
        w = ca.SX.sym("w")
        p = dict(study.values)
        p.update({name: x[i] for i, name in enumerate(self.names)})
        p = self.model.normalise(p)
        self.metrics = study.metrics()
        self.has_travel = bool(self.model.travel_outputs)
        ports = self.model.ports(p, jw(w))
        r = responses(study.vehicle, ports, p, jw(w), self.model.includes_spring, self.model.travel_reference)
        metric_abs2 = ca.vertcat(*[r[m].abs2() for m in self.metrics])
        Z = [z for row in ports.Z for z in row]
        out = [metric_abs2]
        travel2 = ca.vertcat(*[t.abs2() for t in r["travel"]]) if self.has_travel else None
        if self.has_travel:  # the worst decoupler at each frequency
            out.append(ca.mmax(travel2))
        out += [ca.vertcat(*[z.re for z in Z]), ca.vertcat(*[z.im for z in Z])]
        #: per frequency: |metric|² for each metric, [|travel|²], Re Z (4), Im Z (4)
        # (complex arithmetic per frequency: what verification evaluates on dense grids)
        self.pointwise = ca.Function("pointwise", [x, w], [ca.vertcat(*out)])
        # the NLP's rows (``abs2_rows``): on the grounded vehicle the same responses
        # as fractions in s. The free quarter car's determinant contains det A
        # as a factor that its numerators share and the fractions cannot cancel;
        # near a lightly damped decoupler the rows then lose digits (3e-8), and
        # IPOPT ended 18 of the road study's 128 starts in Error_In_Step_Computation
        # or Infeasible_Problem_Detected (0 with these rows by complex arithmetic)
        self._layout: dict[str, list[tuple[int, int]]] = {}
        self._complex_rows: dict[str, ca.Function] = {}
        if study.vehicle == "grounded":
            s_r = Rational.s()
            ports_r = self.model.ports(p, s_r)
            r_r = responses(study.vehicle, ports_r, p, s_r, self.model.includes_spring,
                            self.model.travel_reference)
            fractions = {"stiffness": [ports_r.Z[1][1].fraction()],
                         "travel": [t.fraction() for t in r_r.get("travel", ())]}
            fractions.update({m: [r_r[m].fraction()] for m in self.metrics})
            self._layout = {k: [(len(num), len(den)) for num, den in v] for k, v in fractions.items()}
            flat = [c for v in fractions.values() for num, den in v for c in num + den]
            self._coefficients = ca.Function("coefficients", [x], [ca.vertcat(*flat)])
        else:
            rows = {"stiffness": [ports.Z[1][1].abs2()], "travel": [t.abs2() for t in r.get("travel", ())]}
            rows.update({m: [r[m].abs2()] for m in self.metrics})
            self._complex_rows = {k: ca.Function(f"abs2_{k}", [x, w], [ca.vertcat(*v)]) for k, v in rows.items() if v}
        validity = self.model.validity(p)
        self.validity_names = list(validity)
        derived = {self.model.normalised.name: p[self.model.normalised.name]} if self.model.normalised else {}
        self.derived_names = list(derived)
        self.derived = ca.Function("derived", [x], [ca.vertcat(*derived.values(), *validity.values(),
                                                              self.model.quasi_static_damping(p))])

    def abs2_rows(self, x: ca.SX, response: str, omega: np.ndarray) -> ca.SX:
        """|response(jω)|² at every ω (rad/s) for symbolic tuned values x: a
        column, or a matrix with a column per output (``travel``). ``response``
        is a metric, ``travel`` or ``stiffness`` (Z22). Equal to the complex
        path (``pointwise``) to rounding; cheaper to differentiate, see ``rational``."""
        if self._complex_rows:
            return self._complex_rows[response].map(len(omega))(x, np.reshape(omega, (1, -1))).T
        flat = self._coefficients(x)
        at, cols = 0, {}
        for key, layout in self._layout.items():
            for n_num, n_den in layout:
                if key == response:
                    num, den = [flat[at + i] for i in range(n_num)], [flat[at + n_num + i] for i in range(n_den)]
                    cols.setdefault(key, []).append(abs2_on_axis(num, den, omega))
                at += n_num + n_den
        return ca.horzcat(*cols[response])

    def physical(self, z: ca.SX | np.ndarray):
        """Map unit-scaled variables to physical parameter values."""
        out = []
        for i, t in enumerate(self.study.tuned):
            if t.log:
                out.append(10 ** (math.log10(t.lower) + (math.log10(t.upper) - math.log10(t.lower)) * z[i]))
            else:
                out.append(t.lower + (t.upper - t.lower) * z[i])
        return ca.vertcat(*out) if isinstance(z, (ca.SX, ca.MX)) else np.array(out, dtype=float)

    def evaluate(self, x: np.ndarray, freqs_hz: np.ndarray) -> dict[str, np.ndarray]:
        """All pointwise responses at tuned values x over a frequency grid (Hz)."""
        omega = 2 * np.pi * np.asarray(freqs_hz, dtype=float)
        vals = np.array(self.pointwise.map(len(omega))(x, omega.reshape(1, -1)))
        return _unpack(vals, self.metrics, self.has_travel)

    def derived_values(self, x: np.ndarray) -> dict[str, float]:
        v = np.array(self.derived(x)).ravel()
        names = self.derived_names + [f"validity: {n}" for n in self.validity_names] + ["quasi_static_damping"]
        return dict(zip(names, map(float, v)))


@dataclass(frozen=True)
class BaselineResponse:
    """The baseline absorber (D = b12·s) on the same vehicle, evaluated numerically."""

    study: Study

    def evaluate(self, freqs_hz: np.ndarray) -> dict[str, np.ndarray]:
        """Baseline responses; its Z22 includes k12 when the study's model
        includes the spring, so that harshness compares like with like."""
        w = ca.SX.sym("w")
        base = Baseline()
        ports = base.ports(self.study.values, jw(w))
        r = responses(self.study.vehicle, ports, self.study.values, jw(w))
        if self.study.model.includes_spring:
            k = self.study.values["k12"]
            ports = Ports(tuple(tuple(z + k * sgn for z, sgn in zip(row, (-1.0, 1.0))) for row in ports.Z), ())
        metrics = self.study.metrics()
        Z = [z for row in ports.Z for z in row]
        f = ca.Function("baseline", [w], [ca.vertcat(*[r[m].abs2() for m in metrics],
                                                     *[z.re for z in Z], *[z.im for z in Z])])
        omega = 2 * np.pi * np.asarray(freqs_hz, dtype=float)
        vals = np.array(f.map(len(omega))(omega.reshape(1, -1)))
        return _unpack(vals, metrics, False)


def _unpack(vals: np.ndarray, metrics: tuple[str, ...] | list[str], has_travel: bool) -> dict[str, np.ndarray]:
    out: dict[str, np.ndarray] = {}
    row = 0
    for m in metrics:
        out[m] = np.sqrt(vals[row]); row += 1
    if has_travel:
        out["travel"] = np.sqrt(vals[row]); row += 1
    re, im = vals[row:row + 4], vals[row + 4:row + 8]
    out["Z"] = (re + 1j * im).reshape(2, 2, -1)
    return out


class NLP:
    """The epigraph NLP of a study over given objective, travel and harshness grids.

    Built once; ``solve`` is called for every start (in worker processes too).
    ``coarse`` is the same NLP on every other constraint-grid point, for
    screening; ``warm_from`` carries its primal–dual points over to this NLP.
    """

    def __init__(self, fns: StudyFunctions, band_hz: np.ndarray, travel_hz: np.ndarray | None,
                 baseline_peak: float, screen_iterations: int = 20, harshness_hz: np.ndarray | None = None,
                 linear_solver: str = "auto"):
        study = fns.study
        self.fns = fns
        #: IPOPT's KKT solver (``kkt.LINEAR_SOLVERS``), resolved to ``arrow`` or ``mumps``
        self.linear_solver = kkt.resolve(linear_solver)
        self.band_hz = np.asarray(band_hz)
        self.travel_hz = None if travel_hz is None else np.asarray(travel_hz)
        self.harshness_hz = None if harshness_hz is None else np.asarray(harshness_hz)
        self.screen_iterations = screen_iterations
        #: constraint blocks: label → (first row, rows, the block's frequencies or None)
        self.blocks: dict[str, tuple[int, int, np.ndarray | None]] = {}
        n = len(fns.names)
        z = ca.SX.sym("z", n)
        t = ca.SX.sym("t")
        x = fns.physical(z)
        obj = study.objective
        wb = 2 * np.pi * self.band_hz.reshape(1, -1)
        h2 = fns.abs2_rows(x, obj.metric, wb.ravel()) / baseline_peak**2
        g, lbg, ubg = [], [], []
        excess = [ca.SX(0)]  # how far z is from satisfying the design constraints

        def add(expr, lo, hi, label, freqs=None):
            expr = ca.SX(expr)  # a constraint on fixed values only is a constant
            self.blocks[label] = (len(lbg), expr.numel(), freqs)
            g.append(expr)
            lbg.extend([lo] * expr.numel()); ubg.extend([hi] * expr.numel())
            if label != "objective band":
                excess.append(ca.mmax(expr - hi) if hi != ca.inf else ca.mmax(lo - expr))

        self.road_scale = None
        if obj.aggregate == "max":
            self.epigraph = True
            add(h2 - t, -ca.inf, 0.0, "objective band", self.band_hz)
            f = t
        elif obj.aggregate == "road_rms":  # ∫|H|²·G df on the study's ISO 8608 road, / the baseline's
            self.epigraph = False
            wts = road_weights(self.band_hz, study)
            hb = BaselineResponse(study).evaluate(self.band_hz)[obj.metric]
            self.road_scale = float(np.sum(wts * hb**2))
            f = baseline_peak**2 * ca.dot(ca.DM(wts), h2) / self.road_scale
        else:  # normalised sum: the mean of |H|^power over the band points
            self.epigraph = False
            f = ca.sum1(h2 ** (obj.power / 2)) / h2.numel()
        if self.travel_hz is not None and study.travel_limit is not None:
            wt = 2 * np.pi * self.travel_hz.reshape(1, -1)
            tr2 = ca.vec(fns.abs2_rows(x, "travel", wt.ravel()).T)  # each frequency's decouplers together
            add(tr2 / study.travel_limit**2, -ca.inf, 1.0, "travel ratio", self.travel_hz)
        if self.harshness_hz is not None and study.harshness_epsilon is not None:
            wh = 2 * np.pi * self.harshness_hz.reshape(1, -1)
            base2 = np.abs(BaselineResponse(study).evaluate(self.harshness_hz)["Z"][1, 1]) ** 2
            d2 = fns.abs2_rows(x, "stiffness", wh.ravel())
            add(d2 / ((1 + study.harshness_epsilon) ** 2 * base2), -ca.inf, 1.0, "harshness", self.harshness_hz)
        if study.rod_area_k is not None:
            p = dict(study.values); p.update({nm: x[i] for i, nm in enumerate(fns.names)})
            add((p["Ar"] - study.rod_area_k * p["Ap"]) / p["Ap"], -ca.inf, 0.0, "rod area")
        validity = fns.derived(x)[len(fns.derived_names):len(fns.derived_names) + len(fns.validity_names)]
        if validity.numel():
            add(validity, 0.0, ca.inf, "validity")
        self.baseline_peak = baseline_peak
        self.n = n
        #: the peak of the normalised |H|² over the band (the epigraph's t where it is tight)
        self.peak2 = ca.Function("peak2", [z], [ca.mmax(h2)])
        self.lbg, self.ubg = np.array(lbg), np.array(ubg)
        lbx, ubx = np.zeros(n), np.ones(n)
        if self.epigraph:
            lbx, ubx = np.append(lbx, -np.inf), np.append(ubx, np.inf)
        # as DM once, not converted from NumPy on every solve (~0.04 ms of a ~4.5 ms screening run)
        self._bounds = {"lbx": ca.DM(lbx), "ubx": ca.DM(ubx), "lbg": ca.DM(self.lbg), "ubg": ca.DM(self.ubg)}
        variables = ca.vertcat(z, t) if self.epigraph else z
        # each block of rows (band, travel, harshness) inlines the coefficient
        # expressions afresh; merging them (CSE) cuts the exact Hessian by
        # 12 % (Model A) to 17 % (Model B, with harshness rows)
        f, g_all = ca.cse(ca.SX(f)), ca.cse(ca.vertcat(*g))
        self._nlp = {"x": variables, "f": f, "g": g_all}
        self._solvers: dict[tuple[str, bool], ca.Function] = {}
        #: the NLP's functions, for solvers other than IPOPT (benchmarks)
        self.functions = ca.Function("nlp", [variables], [f, g_all])
        peak_or_mean = ca.mmax(h2) if self.epigraph else f
        #: (objective normalised by the baseline, constraint excess) at z
        self.merit = ca.Function("merit", [z], [peak_or_mean, ca.mmax(ca.vertcat(*excess))])

    # tol 1e-6: tighter tolerances make IPOPT stall in the degenerate optimum
    # (several band peaks and bounds active) and report failure. The linear
    # solver's options are ``kkt.ipopt_options``. No iterative refinement of a step unless its residual asks for it (IPOPT
    # refines at least once by default): −9 % per iteration, +5 % iterations,
    # as many failed starts (Model B relaxed 3 against 1, external 1 and 1,
    # of 128 each).
    _OPTIONS = {"ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": False, "ipopt.tol": 1e-6,
                "error_on_fail": False, "ipopt.min_refinement_steps": 0}

    #: multistart stages: screening (a short cold run), its resumption (a
    #: short warm one), and the solve to the end (cold, or warm from screening)
    STAGES = ("screen", "resume", "full")

    @property
    def screen_split(self) -> tuple[int, int]:
        """Screening iterations before and after the halving of candidates."""
        first = -(-self.screen_iterations // 2)
        return first, self.screen_iterations - first

    def solver(self, stage: str = "full", warm: bool = False) -> ca.Function:
        """The IPOPT instance of a stage, built on first use (build the ones a
        multistart needs before forking workers, so that each is built once).

        A warm start restarts the barrier parameter μ near where the run it
        continues left it (~1e-4 after half the screening, ~1e-6 after all of
        it) rather than at 0.1, which would walk back to the centre."""
        key = (stage, warm)
        if key not in self._solvers:
            if stage not in self.STAGES:
                raise ValueError(f"unknown stage {stage!r}")
            first, second = self.screen_split
            options = {"ipopt.max_iter": {"screen": first, "resume": second, "full": 1000}[stage]}
            if warm:
                push = 1e-3
                options.update({"ipopt.warm_start_init_point": "yes",
                                "ipopt.mu_init": 1e-5 if stage == "full" else 1e-4,
                                "ipopt.warm_start_bound_push": push, "ipopt.warm_start_mult_bound_push": push,
                                "ipopt.warm_start_slack_bound_push": push})
            self._solvers[key] = ca.nlpsol(f"{stage}_{'warm' if warm else 'cold'}", "ipopt", self._nlp,
                                           {**self._OPTIONS, **kkt.ipopt_options(self.linear_solver),
                                            **options})
        return self._solvers[key]

    @cached_property
    def coarse(self) -> "NLP":
        """The same NLP on every other point of the constraint grids (travel,
        harshness; ends kept), for ranking candidates cheaply. The objective
        band keeps every point: where a design can gain only ~1 % (Model C),
        a coarser band misjudges peaks by as much and ranks "decoupler off"
        starts first (23 of 64 starts at the best optimum against 64 of 64)."""
        def half(f: np.ndarray | None) -> np.ndarray | None:
            return None if f is None else np.unique(np.append(f[::2], f[-1]))
        return NLP(self.fns, self.band_hz, half(self.travel_hz), self.baseline_peak,
                   self.screen_iterations, half(self.harshness_hz), self.linear_solver)

    def shared_rows(self, other: "NLP") -> np.ndarray:
        """For each constraint row of ``other`` (an NLP on a subset of this
        one's grid points), the row of this NLP that states the same constraint."""
        rows = np.empty(len(other.lbg), dtype=int)
        for label, (start, n_rows, freqs) in other.blocks.items():
            mine, _, my_freqs = self.blocks[label]
            if freqs is None:
                rows[start:start + n_rows] = mine + np.arange(n_rows)
                continue
            per = n_rows // len(freqs)  # rows per frequency (several decouplers)
            at = np.minimum(np.searchsorted(my_freqs, freqs), len(my_freqs) - 1)
            if not np.allclose(my_freqs[at], freqs, rtol=1e-12, atol=0):
                raise ValueError(f"{label}: the other NLP's grid is not a subset of this one's")
            rows[start:start + n_rows] = (mine + per * at[:, None] + np.arange(per)).ravel()
        return rows

    def warm_from(self, other: "NLP", warm: dict) -> dict:
        """``other``'s primal–dual point as a start for this NLP: the same
        variables and bound multipliers, the constraint multipliers of the
        grid points they share (zero at the others), and for the epigraph t
        raised to this grid's peak so that every band constraint holds."""
        lam = np.zeros(len(self.lbg))
        lam[self.shared_rows(other)] = warm["lam_g"]
        x = warm["x"].copy()
        if self.epigraph:
            x[-1] = max(x[-1], float(self.peak2(np.clip(x[:self.n], 0.0, 1.0))))
        return {"x": x, "lam_x": warm["lam_x"], "lam_g": lam}

    def solve(self, z0: np.ndarray | None = None, warm: dict | None = None, stage: str = "full") -> dict:
        """One IPOPT run of a stage (``STAGES``) from unit-scaled start z0, or
        from a previous run's ``warm`` state (from z0 if that state is not
        finite). The result's ``warm`` is the primal–dual point reached."""
        if warm is not None and all(np.all(np.isfinite(v)) for v in warm.values()):
            solver = self.solver(stage, warm=True)
            sol = solver(x0=warm["x"], lam_x0=warm["lam_x"], lam_g0=warm["lam_g"], **self._bounds)
        else:
            solver = self.solver(stage)
            z0 = np.clip(np.asarray(z0, dtype=float), 0.0, 1.0)
            x0 = np.append(z0, float(self.peak2(z0))) if self.epigraph else z0
            sol = solver(x0=x0, **self._bounds)
        stats = solver.stats()
        state = {k: np.array(sol[k]).ravel() for k in ("x", "lam_x", "lam_g")}
        zopt = np.clip(state["x"][: self.n], 0.0, 1.0)
        merit, excess = (float(v) for v in self.merit(zopt))
        return {"z": zopt, "x": self.fns.physical(zopt), "status": stats["return_status"],
                "success": bool(stats["success"]), "iterations": int(stats["iter_count"]),
                "objective": self.denormalise(merit), "violation": max(excess, 0.0), "warm": state}

    def denormalise(self, merit: float) -> float:
        """Peak |H| (max) or mean |H|^power (sum) from the normalised merit."""
        if self.epigraph:
            return math.sqrt(max(merit, 0.0)) * self.baseline_peak
        if self.road_scale is not None:  # back to the RMS response on the road
            return math.sqrt(max(merit, 0.0) * self.road_scale)
        return merit * self.baseline_peak ** self.fns.study.objective.power
