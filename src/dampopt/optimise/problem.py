"""A study as CasADi functions and as the min–max NLP that IPOPT solves.

The frequency responses are built once per study: as CasADi ``Function`` s of
(tuned parameter values, ω), mapped over dense grids for verification, and as
fractions in s (``rational``) whose coefficients give the NLP's rows. The NLP
is the epigraph form of the min–max objective

    min t  s.t.  |H(ωᵢ)|²/peak_baseline² ≤ t  (ωᵢ in the objective band),
                 |X_L/δ(ωⱼ)|² ≤ limit²       (ωⱼ in the travel range),
                 Ar ≤ k·Ap,  validity (Rh ≥ 0, …) ≥ 0,

in unit-scaled variables (log10 for parameters spanning decades), with exact
derivatives (IPOPT sees the CasADi Hessian of the Lagrangian). Over vehicle
cases each case's band rows are normalised by its own baseline's peak, under
one t (the worst case) or, under ``cases.aggregate: mean``, each at a level
t_c of its own with (Σ w_c·√t_c)² ≤ t (the weighted mean of the ratios).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import cast

import casadi as ca
import numpy as np

from . import compiled, kkt
from ..models.rational import Rational, abs2_on_axis
from ..objectives import Quadrature
from ..physics.response import Response, ResponseFunction
from ..study import CaseAggregate, StudySpec

#: relative step that counts as "the same optimum" across starts
SAME_OPTIMUM_RTOL = 1e-4
#: a start is feasible on the NLP's grid when its largest design-constraint
#: excess (rows are O(1)) is at most this
FEASIBLE_ATOL = 1e-6
#: a constraint row within this of its bound is active (rows are O(1))
ACTIVE_ATOL = 1e-5
#: a variable bound is active when its multiplier exceeds this
ACTIVE_MULTIPLIER = 1e-6
#: iterations of a tunnelling feasibility solve (``multistart.tunnel``): a
#: feasible design is found in < 60 or not at all (Model B relaxed without harshness:
#: 3 of 64 starts at 60, 100 or 200 iterations)
TUNNEL_ITERATIONS = 60
#: successive restoration-phase iterations a tunnelling solve may take (IPOPT's
#: ``max_resto_iter``): one that long is minimising its infeasibility, with no
#: design below the level in reach. The successful solves of the shipped studies
#: (embodiment G's, Model B relaxed without harshness's) end the same, in the same
#: iterations; 5 loses one of G's (benchmarks/tunnelling.py, docs/benchmarks.md)
TUNNEL_RESTORATION_ITERATIONS = 10
#: IPOPT's constr_viol_tol in the exchange's solves (default 1e-4)
EXCHANGE_CONSTR_VIOL_TOL = 1e-9
#: a chunked quadrature NLP's (``NLP``, ``chunked``) points per chunk: the study bands' order
#: (docs/benchmarks.md, "Chunked quadrature")
QUADRATURE_CHUNK = 128


def _view(obj):
    """A shallow copy of ``obj`` sharing every attribute. Not ``copy.copy``: it
    goes through the pickling hooks, which serve a worker started by spawn
    (``StudyFunctions.__reduce__`` rebuilds every graph from the study,
    ``NLP.__getstate__`` leaves the IPOPT instances out), not a view."""
    other = object.__new__(type(obj))
    other.__dict__.update(obj.__dict__)
    return other


class StudyFunctions:
    """A study's responses (``physics.response``) at tuned values, the
    baseline's on the same vehicle, the NLP's rows and the design quantities."""

    def __init__(self, study: StudySpec):
        self.study = study
        self.model = study.model
        #: the vehicle these functions are of (the nominal for a study of several)
        self.case = study.cases[0]
        self.names = [t.name for t in study.tuned]
        #: the study's responses: what verification evaluates on dense grids
        self.response = ResponseFunction(study.model, study.values, study.vehicle, self.names, study.resolved)
        #: the baseline absorber (D = b12·s) on the same vehicle; its Z22 includes
        #: k12 when the model's ports include the spring, so harshness compares like with like
        self.baseline = ResponseFunction.of_baseline(study.values, study.vehicle, study.model.includes_spring)
        x, w, p = self.response.x, self.response.w, self.response.parameters
        self.metrics = study.metrics()
        self.has_travel = bool(self.model.travel_outputs)
        # the NLP's rows (``abs2_rows``): on the grounded vehicle the same responses
        # as fractions in s. The free quarter car's determinant contains det A
        # as a factor that its numerators share and the fractions cannot cancel;
        # near a lightly damped decoupler the rows then lose digits (3e-8), and
        # IPOPT ended 18 of the road study's 128 starts in Error_In_Step_Computation
        # or Infeasible_Problem_Detected (0 with these rows by complex arithmetic)
        self._layout: dict[str, list[tuple[int, int]]] = {}
        self._complex_rows: dict[str, ca.Function] = {}
        if study.vehicle == "grounded":
            ports_r, r_r = self.response.expressions(Rational.s())
            # Ports is typed for s = jω (cplx.C): built at s = Rational.s(), its entries are Rationals
            z22 = cast(Rational, ports_r.Z[1][1])
            fractions = {"stiffness": [z22.fraction()], "travel": [t.fraction() for t in r_r.travel]}
            fractions.update({m: [r_r.metrics[m].fraction()] for m in self.metrics})
            for q in study.quantities:
                fractions.update({k: [t.fraction() for t in v] for k, v in q.transfers(ports_r, r_r).items()})
            self._layout = {k: [(len(num), len(den)) for num, den in v] for k, v in fractions.items()}
            flat = [c for v in fractions.values() for num, den in v for c in num + den]
            self._coefficients = ca.Function("coefficients", [x], [ca.vertcat(*flat)])
        else:
            ports, r = self.response.ports, self.response.vehicle_response
            rows = {"stiffness": [ports.Z[1][1].abs2()], "travel": [t.abs2() for t in r.travel]}
            rows.update({m: [r.metrics[m].abs2()] for m in self.metrics})
            for q in study.quantities:
                rows.update({k: [t.abs2() for t in v] for k, v in q.transfers(ports, r).items()})
            self._complex_rows = {k: ca.Function(f"abs2_{k}", [x, w], [ca.vertcat(*v)]) for k, v in rows.items() if v}
        w_b = self.baseline.w
        self._baseline_stiffness2 = ca.Function("baseline_stiffness2", [w_b],
                                                [self.baseline.ports.Z[1][1].abs2()])
        validity = self.model.validity(p)
        if study.static_stiffness == "hold":  # the re-specified coil spring must remain a spring
            validity["coil spring k12 > 0"] = p["k12"] / study.values["k12"]
        self.validity_names = list(validity)
        #: design quantities the fairness rules and reports use (SI units)
        derived = {"quasi_static_damping": self.model.quasi_static_damping(p),
                   "static_stiffness": self.model.static_stiffness(p), "coil_spring": p["k12"],
                   "b12": p["b12"]}  # the damping rule's target: the study's b12, or the design's where tuned
        if self.model.normalised:
            derived[self.model.normalised.name] = p[self.model.normalised.name]
        self.derived_names = list(derived)
        self.derived = ca.Function("derived", [x], [ca.vertcat(*derived.values(), *validity.values())])
        self._baseline_grids: dict[bytes, Response] = {}
        #: the baseline's refined band peak by (grid, metric, band) (``verify.baseline_peak``)
        self.baseline_peaks: dict[tuple[bytes, str, float, float], float] = {}
        #: the functions of every case of the study, these first (one absorber on several vehicles)
        self.cases: tuple[StudyFunctions, ...] = (self,) + tuple(
            StudyFunctions(study.for_case(c)) for c in study.cases[1:])

    def __reduce__(self):
        """Pickled as its study (the CasADi expressions are rebuilt from it):
        an NLP sent to a spawned worker uses these functions for its
        numbers only (``physical``, the names), never its expressions."""
        return StudyFunctions, (self.study,)

    def abs2_rows(self, x: ca.SX, response: str, omega: np.ndarray | ca.SX) -> ca.SX:
        """|response(jω)|² at every ω (rad/s) for symbolic tuned values x: a
        column, or a matrix with a column per output (``travel``). ``response``
        is a metric, ``travel``, ``stiffness`` (Z22) or a response a quantity of
        the study adds (``Quantity.transfers``). Equal to the complex
        path (``evaluate``) to rounding; cheaper to differentiate, see ``rational``."""
        if self._complex_rows:
            n = omega.numel() if isinstance(omega, ca.SX) else len(omega)
            return self._complex_rows[response].map(n)(x, ca.reshape(omega, 1, n)).T
        flat = self._coefficients(x)
        at = 0
        cols: dict[str, list[ca.SX]] = {}
        for key, layout in self._layout.items():
            for n_num, n_den in layout:
                if key == response:
                    num, den = [flat[at + i] for i in range(n_num)], [flat[at + n_num + i] for i in range(n_den)]
                    cols.setdefault(key, []).append(abs2_on_axis(num, den, omega))
                at += n_num + n_den
        return ca.horzcat(*cols[response])

    def baseline_stiffness_abs2(self, freqs_hz: np.ndarray | ca.SX) -> np.ndarray | ca.SX:
        """|Z22(jω)|² of the baseline at numeric or symbolic frequencies (Hz), a column."""
        n = freqs_hz.numel() if isinstance(freqs_hz, ca.SX) else len(freqs_hz)
        f = freqs_hz if isinstance(freqs_hz, ca.SX) else ca.DM(np.asarray(freqs_hz, dtype=float))
        z2 = self._baseline_stiffness2.map(n)(2 * np.pi * ca.reshape(f, 1, n)).T
        return z2 if isinstance(freqs_hz, ca.SX) else np.array(z2).ravel()

    def unit_bounds(self) -> tuple[list[float], list[float]]:
        """Per tuned parameter, the start and length of its unit-scaled range:
        (lower, upper − lower), in decades (log10) for one scaled by decades."""
        lo, span = [], []
        for t in self.study.tuned:
            a, b = (math.log10(t.lower), math.log10(t.upper)) if t.log else (t.lower, t.upper)
            lo.append(a)
            span.append(b - a)
        return lo, span

    def physical(self, z: ca.SX | np.ndarray, bounds: tuple | None = None):
        """Map unit-scaled variables to physical parameter values, on the
        study's bounds or on ``bounds`` (``unit_bounds``' form; symbols in the NLP)."""
        lo, span = self.unit_bounds() if bounds is None else bounds
        out = []
        for i, t in enumerate(self.study.tuned):
            u = lo[i] + span[i] * z[i]
            out.append(10 ** u if t.log else u)
        return ca.vertcat(*out) if isinstance(z, (ca.SX, ca.MX)) else np.array(out, dtype=float)

    def for_study(self, study: StudySpec) -> "StudyFunctions":
        """These functions for a study of the same structure (``structure``):
        the same CasADi graphs, the study's bounds and limits."""
        other = _view(self)
        other.study = study
        other.cases = (other,) + tuple(f.for_study(study.for_case(f.case)) for f in self.cases[1:])
        return other

    def evaluate(self, x: np.ndarray, freqs_hz: np.ndarray) -> Response:
        """The study's responses at tuned values x over a frequency grid (Hz)."""
        return self.response(x, freqs_hz)

    def baseline_on(self, freqs_hz: np.ndarray) -> Response:
        """The baseline's responses on a grid, computed once per grid (every
        verification of a study uses the same dense grids)."""
        f = np.asarray(freqs_hz, dtype=float)
        key = f.tobytes()
        if key not in self._baseline_grids:
            self._baseline_grids[key] = self.baseline([], f)
        return self._baseline_grids[key]

    def derived_values(self, x: np.ndarray) -> tuple[dict[str, float], dict[str, float]]:
        """(derived quantities by name, validity expressions by name) at x."""
        v = [float(a) for a in np.array(self.derived(x)).ravel()]
        k = len(self.derived_names)
        return dict(zip(self.derived_names, v[:k])), dict(zip(self.validity_names, v[k:]))


class Rows(enum.StrEnum):
    """The NLP's own kinds of rows (the value names them in reports); each
    constraint's rows are named by its label (``Quantity.label``)."""

    BAND = "objective band"      # |H(ω)|²/peak² ≤ t over the objective band (epigraph)
    MEAN = "weighted mean"       # (Σ w_c·√t_c)² ≤ t: the cases' mean ratio (``cases.aggregate: mean``)
    VALIDITY = "validity"        # the model's validity expressions ≥ 0
    DAMPING = "quasi-static damping"  # = b12, where the rule is not affine in Rh (``StudySpec.damping_in_nlp``)


@dataclass(kw_only=True, frozen=True)
class Block:
    """A block of constraint rows: its kind (``Rows.BAND``, ``Rows.VALIDITY``
    or a constraint's label), first row and row count, its frequencies (Hz;
    None for rows that are not on a grid), and whether it holds the exchange's
    parametric slots rather than grid points."""

    kind: str
    start: int
    rows: int
    freqs_hz: np.ndarray | None = None
    slot: bool = False

    @property
    def span(self) -> slice:
        return slice(self.start, self.start + self.rows)

    @property
    def grid(self) -> np.ndarray:
        """Its frequencies (Hz); ValueError for rows that are not on a grid."""
        if self.freqs_hz is None:
            raise ValueError(f"{self.kind}: rows not on a frequency grid")
        return self.freqs_hz


@dataclass(frozen=True)
class WarmState:
    """A primal–dual point of an NLP: its variables (unit-scaled z, then the
    epigraph variables, ``NLP.lifted``), the bound multipliers and the constraint multipliers."""

    x: np.ndarray
    lam_x: np.ndarray
    lam_g: np.ndarray

    @property
    def finite(self) -> bool:
        return all(bool(np.all(np.isfinite(v))) for v in (self.x, self.lam_x, self.lam_g))


@dataclass(kw_only=True, frozen=True)
class Solve:
    """One IPOPT run (``NLP.solve``): the design reached, unit-scaled (z) and
    physical (x), IPOPT's status and iterations, the objective (physical, see
    ``NLP.denormalise``), the largest design-constraint excess on the NLP's
    grid, the primal–dual point reached and the constraints active there
    (``NLP.active_set``, filled in by the multistart)."""

    z: np.ndarray
    x: np.ndarray
    status: str
    success: bool
    iterations: int
    objective: float
    violation: float
    warm: WarmState
    active: tuple[str, ...] = ()


class NLP:
    """The epigraph NLP of a study over its objective band and the grids of
    its gridded constraints (``grids``, Hz, by label; its other constraints
    are rows of the design alone).

    Built once; ``solve`` is called for every start (in worker processes too).
    ``coarse`` is the same NLP on every other constraint-grid point, for
    screening; ``warm_from`` carries its primal–dual points over to this NLP.

    ``slots`` adds that many rows per grid whose frequencies are parameters of
    the NLP (``Slots``): the exchange (``exchange.py``) puts the worst
    frequencies of the continuous problem there without rebuilding the NLP.
    Unused slots have no bounds, so they constrain nothing.

    ``compile``: IPOPT evaluates the NLP's functions from a compiled library
    (``compiled``: built on first use, cached by the graph) rather than in
    CasADi's virtual machine, with the same results; for the NLPs that solve
    hundreds of starts (the study's and its ``coarse`` screening NLP), not the
    exchange's few solves, which would not repay a build unless many studies
    share it (``compile_slots``: a sweep's, ``runner.Structures``).

    ``chunked``: a quadrature objective's band is evaluated by one Function
    of ``QUADRATURE_CHUNK`` points mapped over it (MX) rather than inline
    (SX), so that the graph and the derivatives IPOPT needs are built in a
    time that does not grow with the band: for the bands an exchange refines
    to thousands of points and solves a few times (inline the evaluation is
    faster, for the study's band that hundreds of starts solve).
    """

    def __init__(self, fns: StudyFunctions, band_hz: np.ndarray, grids: dict[str, np.ndarray],
                 baseline_peak: float, screen_iterations: int = 20, linear_solver: str = "auto", slots: int = 0,
                 compile: bool = False, compile_slots: bool = False, case_peaks: tuple[float, ...] | None = None,
                 chunked: bool = False):
        study = fns.study
        #: each vehicle case's normaliser of its band rows (the baseline's peak there); the objective
        #: (``baseline_peak`` times the epigraph's root) is then the worst case's ratio, or their weighted mean
        self.case_peaks = case_peaks or (baseline_peak,)
        self.baseline_peak = baseline_peak
        #: the band rows' kind of each case (``Rows.BAND`` for the nominal)
        self.band_kinds = [cf.case.label(Rows.BAND) for cf in fns.cases]
        #: under ``cases.aggregate: mean`` each case's weight (normalised, summing to 1); None: the worst case counts
        self.weights = study.case_weights if study.robust and study.case_aggregate == CaseAggregate.MEAN else None
        self.fns = fns
        #: IPOPT's KKT solver (``kkt.LINEAR_SOLVERS``), resolved to ``arrow`` or ``mumps``
        self.linear_solver = kkt.resolve(linear_solver)
        self.band_hz = np.asarray(band_hz)
        #: each gridded constraint's frequencies (Hz), by its label
        self.grids = {label: np.asarray(f) for label, f in grids.items()}
        self.screen_iterations = screen_iterations
        self.slots = slots
        #: the constraint blocks, in row order
        self.blocks: list[Block] = []
        #: per grid (the band, each gridded constraint) with slots: the indices of its slot frequencies in p
        self.slot_params: dict[str, np.ndarray] = {}
        n = len(fns.names)
        z = ca.SX.sym("z", n)
        t = ca.SX.sym("t")
        # the case's numbers are parameters of the NLP, not constants of its
        # graph, so that studies of one structure (a sweep's cases) share the
        # graph, its compiled library and its IPOPT instances (``for_study``)
        bounds = ca.SX.sym("lo", n), ca.SX.sym("span", n)
        case: list[ca.SX] = list(bounds)
        x = fns.physical(z, bounds)
        obj = study.objective
        g: list[ca.SX] = []
        lbg: list[float] = []
        ubg: list[float] = []
        excess = [ca.SX(0)]  # how far z is from satisfying the design constraints
        params: list[ca.SX] = []

        def add(expr, lo, hi, kind: str, freqs=None, slot=False):
            expr = ca.SX(expr)  # a constraint on fixed values only is a constant
            self.blocks.append(Block(kind=kind, start=len(lbg), rows=expr.numel(), freqs_hz=freqs, slot=slot))
            g.append(expr)
            lbg.extend([lo] * expr.numel()); ubg.extend([hi] * expr.numel())
            if kind not in self.band_kinds and kind != Rows.MEAN and not slot:  # slot rows: judged by the exchange
                excess.append(ca.mmax(ca.fabs(expr - hi)) if lo == hi else
                              ca.mmax(expr - hi) if hi != ca.inf else ca.mmax(lo - expr))

        def slot_symbols(kind: str, name: str) -> ca.SX:
            """The exchange's slot frequencies (Hz) of a grid: parameters of the NLP."""
            self.slot_params[kind] = slots * len(params) + np.arange(slots)
            params.append(ca.SX.sym(f"f_{name}", slots))
            return params[-1]

        #: what turns the NLP's merit back into the physical objective (``Objective.denormalise``)
        self.scale = 1.0
        #: the NLP minimises the epigraph t (a min–max) rather than a merit of its band rows
        self.epigraph = obj.epigraph
        #: a quadrature's band in mapped chunks (``_chunked_quadrature``), not inline
        self.chunked = chunked and not self.epigraph
        if not self.chunked:  # every case's band rows, each normalised by its baseline's peak
            bands = [cf.abs2_rows(x, obj.metric, 2 * np.pi * self.band_hz) / peak**2
                     for cf, peak in zip(fns.cases, self.case_peaks)]
            h2 = ca.vertcat(*bands)
        band_slots = [cf.abs2_rows(x, obj.metric, 2 * np.pi * slot_symbols(kind, "band" + (str(i) if i else ""))) / peak**2
                      for i, (cf, peak, kind) in enumerate(zip(fns.cases, self.case_peaks, self.band_kinds))
                      ] if slots else []
        # each case's level of its band rows: the one t (the worst case's), or under a weighted mean
        # a t_c of its own, the mean's row bounding t by them
        t_case = ca.SX.sym("t_case", len(self.band_kinds)) if self.weights else None
        levels = [t] * len(self.band_kinds) if t_case is None else ca.vertsplit(t_case)
        if self.epigraph:
            for kind, rows, level in zip(self.band_kinds, bands, levels):
                add(rows - level, -ca.inf, 0.0, kind, self.band_hz)
            if self.weights:
                # Σ w_c·√t_c is the cases' ratios peak_c/baseline_peak_c weighted (t_c the square of one,
                # tight at the optimum as w_c > 0); it is smooth where every t_c > 0, which the band rows force
                # (|H| > 0) and IPOPT's interior iterates keep to (the bound t_c ≥ 0). Its square bounds t, so
                # that t is the squared normalised objective in either aggregate: the tunnelling bound on t,
                # the starts and ``denormalise`` are the worst case's
                add(self._mean(levels) ** 2 - t, -ca.inf, 0.0, Rows.MEAN)
            f = t
        elif self.chunked:
            f = ca.SX(0)  # the merit is ``_quadrature``'s, joined to the rows in the oracle below
            self._quadrature = self._chunked_quadrature(x, z, bounds)
        else:
            f, self.scale = self.quadrature.merit(h2, self.band_hz, fns.baseline_on(self.band_hz).magnitude(obj.metric),
                                                  baseline_peak)
        # each constraint's rows at its level, a parameter ((limit·(1 − margin))² and the like,
        # ``Quantity.level``); a gridded one's at its grid, and at its slots for the exchange
        slot_rows = []
        for c in study.constraints:
            q = c.quantity
            if q.gridded and c.label not in self.grids:
                continue
            level = ca.SX.sym(f"level_{q.key}")
            case.append(level)
            # a quantity of the vehicle holds in every case; one of the absorber alone, once
            for i, cf in enumerate(fns.cases if q.varies_with_vehicle() else fns.cases[:1]):
                kind = cf.case.label(c.label)
                if q.gridded:
                    freqs = self.grids[c.label]
                    if slots:
                        name = q.key if i == 0 else f"{q.key}{i}"
                        slot_rows.append((kind, q.bound, q.rows(cf, x, slot_symbols(kind, name), level)))
                    add(q.rows(cf, x, freqs, level), -ca.inf, q.bound, kind, freqs)
                else:
                    add(q.rows(cf, x, None, level), -ca.inf, q.bound, kind)
        k = len(fns.derived_names)
        derived = fns.derived(x)
        validity = derived[k:k + len(fns.validity_names)]
        if validity.numel():
            add(validity, 0.0, ca.inf, Rows.VALIDITY)
        if study.damping_in_nlp:  # the fairness rule as an equality, Rh a variable: qsd/b12 − 1 = 0
            add(derived[fns.derived_names.index("quasi_static_damping")] / derived[fns.derived_names.index("b12")] - 1,
                0.0, 0.0, Rows.DAMPING)
        if slots:  # the exchange's rows: free until ``slot_inputs`` gives them bounds
            if self.epigraph:
                for kind, rows, level in zip(self.band_kinds, band_slots, levels):
                    add(rows - level, -ca.inf, ca.inf, kind, slot=True)
            for kind, _, rows in slot_rows:
                add(rows, -ca.inf, ca.inf, kind, slot=True)
        #: the upper bound of each grid's rows (its slots get it when they hold a point)
        self.slot_bounds = {**dict.fromkeys(self.band_kinds, 0.0), **{kind: bound for kind, bound, _ in slot_rows}}
        #: the number of the exchange's slot frequencies, the first of the NLP's parameters
        self.n_slot_params = sum(q.numel() for q in params)
        case_p = ca.vertcat(*case)
        p_all = ca.vertcat(*params, case_p)
        #: the number of the NLP's parameters (the slot frequencies, then the case's numbers)
        self.n_params = p_all.numel()
        self.n = n
        #: the peak of the normalised |H|² over the band (the epigraph's t where it is tight), at (z, case)
        self._peak2 = None if self.chunked else ca.Function("peak2", [z, case_p], [ca.mmax(h2)])
        case_peak2 = [ca.mmax(b) for b in bands] if self.weights else []
        #: under a weighted mean, each case's peak of its normalised |H|² (its t_c where tight), at (z, case)
        self._case_peak2 = ca.Function("case_peak2", [z, case_p], [ca.vertcat(*case_peak2)]) if self.weights else None
        self.lbg, self.ubg = np.array(lbg), np.array(ubg)
        lbx, ubx = np.zeros(n), np.ones(n)
        if t_case is not None:
            lbx, ubx = np.append(lbx, np.zeros(len(bands))), np.append(ubx, np.full(len(bands), np.inf))
        if self.epigraph:
            lbx, ubx = np.append(lbx, -np.inf), np.append(ubx, np.inf)
        # as DM once, not converted from NumPy on every solve (~0.04 ms of a ~4.5 ms screening run)
        self._bounds = {"lbx": ca.DM(lbx), "ubx": ca.DM(ubx), "lbg": ca.DM(self.lbg), "ubg": ca.DM(self.ubg)}
        variables = ca.vertcat(z, *([] if t_case is None else [t_case]), t) if self.epigraph else z
        # each block of rows (band, travel, harshness) inlines the coefficient
        # expressions afresh; merging them (CSE) cuts the exact Hessian by
        # 12 % (Model A) to 17 % (Model B, with harshness rows)
        f, g_all = ca.cse(ca.SX(f)), ca.cse(ca.vertcat(*g))
        # the problem IPOPT is built from, as a Function (what nlpsol makes of
        # the expressions itself, bit for bit): it pickles exactly
        # (serialised), so a worker started by spawn or forkserver builds
        # the same IPOPT instances from it (``__getstate__``)
        self._oracle = ca.Function("nlp", [variables, p_all], [f, g_all], ["x", "p"], ["f", "g"])
        self._solvers: dict[tuple[str, bool], ca.Function] = {}
        self.compile, self.compile_slots = compile, compile_slots
        excess_max = ca.mmax(ca.vertcat(*excess))
        if not self.chunked:
            peak_or_mean = (ca.mmax(h2) if not self.weights else self._mean(case_peak2) ** 2) if self.epigraph else f
            #: (objective normalised by the baseline, constraint excess) at (z, case) (grid rows only)
            self._merit = ca.Function("merit", [z, case_p], [peak_or_mean, excess_max])
        else:  # the quadrature's merit (MX) beside the rows (SX), in the oracle and the merit alike
            vm, pm = ca.MX.sym("x", variables.numel()), ca.MX.sym("p", p_all.numel())
            g_mx: ca.MX = self._oracle(vm, pm)[1]
            self._oracle = ca.Function("nlp", [vm, pm], [self._on_case(vm[:n], pm[self.n_slot_params:]), g_mx],
                                       ["x", "p"], ["f", "g"])
            zm, cm = ca.MX.sym("z", n), ca.MX.sym("case", case_p.numel())
            excess_fn = ca.Function("excess", [z, case_p], [excess_max])
            self._merit = ca.Function("merit", [zm, cm], [self._on_case(zm, cm), excess_fn(zm, cm)])
        self._case = ca.DM(self.case_values())
        #: what every study's view of this NLP (``for_study``) shares, made
        #: once per structure: the NLPs derived from it (``coarse``; the
        #: exchange's slot NLPs, ``exchange.Exchange.slot_nlp``), each viewed
        #: for its study, the compiled library's path (``source``) and the
        #: functions IPOPT's instances evaluate, derived by the first (``solver``)
        self.shared: dict = {}

    def case_values(self) -> np.ndarray:
        """The NLP's case parameters for its study: the tuned bounds
        (``StudyFunctions.unit_bounds``), then the level of each constraint
        the NLP has rows of (``Quantity.level``: its limit backed off by
        ``constraints.FEASIBILITY_MARGIN``), in row order."""
        lo, span = self.fns.unit_bounds()
        levels = [c.quantity.level(c.limit) for c in self.fns.study.constraints if self.block(c.label)]
        return np.array([*lo, *span, *levels], dtype=float)

    def _chunked_quadrature(self, x: ca.SX, z: ca.SX, bounds: tuple[ca.SX, ca.SX]) -> ca.Function:
        """The quadrature objective's merit (``Quadrature.merit``) at unit-scaled z on tuned bounds
        (lo, span), as an MX Function: the normalised |H|² at ``QUADRATURE_CHUNK`` frequencies, an SX
        Function, mapped over the band's chunks (``Function.map``; the last padded with its end
        point); sets ``scale``. The nominal case's band: a quadrature objective has one case (a
        robust study's aggregate is the epigraph's)."""
        obj, cf, peak = self.fns.study.objective, self.fns.cases[0], self.case_peaks[0]
        k = QUADRATURE_CHUNK
        w = ca.SX.sym("f_hz", k)
        chunk = ca.Function("band_chunk", [z, *bounds, w], [ca.cse(cf.abs2_rows(x, obj.metric, 2 * np.pi * w) / peak**2)])
        zm, lo, span = ca.MX.sym("z", z.numel()), ca.MX.sym("lo", z.numel()), ca.MX.sym("span", z.numel())
        n = len(self.band_hz)
        m = -(-n // k)
        padded = np.append(self.band_hz, np.full(m * k - n, self.band_hz[-1]))
        h2 = ca.vec(chunk.map(m)(zm, lo, span, ca.DM(padded.reshape(m, k).T)))[:n]
        merit, self.scale = self.quadrature.merit(h2, self.band_hz, self.fns.baseline_on(self.band_hz).magnitude(obj.metric),
                                                  self.baseline_peak)
        return ca.Function("quadrature", [zm, lo, span], [merit])

    def _on_case(self, z: ca.MX, case: ca.MX) -> ca.MX:
        """``_quadrature`` at z on the tuned bounds at the head of the case parameters (``case_values``)."""
        n = z.numel()
        return self._quadrature(z, case[:n], case[n:2 * n])

    def _mean(self, levels):
        """Σ w_c·√t_c over the cases' levels t_c (symbols, or numbers): the weighted mean of the ratios."""
        assert self.weights is not None
        return sum(w * (ca.sqrt(v) if isinstance(v, ca.SX) else math.sqrt(max(float(v), 0.0)))
                   for w, v in zip(self.weights, levels))

    def case_levels(self, x: np.ndarray) -> list[float]:
        """Each case's level of its band rows at the NLP's variables x (its normalised peak squared where
        tight): the one epigraph t in every case, or each case's own t_c under a weighted mean."""
        if self.weights is None:
            return [float(x[-1])] * len(self.band_kinds)
        return [float(v) for v in x[self.n:self.n + len(self.band_kinds)]]

    def lifted(self, x: np.ndarray, levels: list[float]) -> np.ndarray:
        """The NLP's variables x with the epigraph's raised so that each case's band rows hold where its
        normalised |H|² is at most ``levels`` (one per case, or one for all; the mean's row too)."""
        x = x.copy()
        if self.weights is None:
            x[-1] = max(x[-1], max(levels))
        else:
            k = len(self.band_kinds)
            x[self.n:self.n + k] = np.maximum(x[self.n:self.n + k], levels)
            x[-1] = max(x[-1], self._mean(x[self.n:self.n + k]) ** 2)
        return x

    def peak_levels(self, z: np.ndarray) -> list[float]:
        """The band rows' levels where tight at unit-scaled z (``lifted``'s ``levels``): the peak of
        the normalised |H|² over the band and cases, or under a weighted mean each case's."""
        if self._case_peak2 is None:
            return [self.peak2(z)]
        return [float(v) for v in np.array(self._case_peak2(z, self._case)).ravel()]

    def tight(self, z: np.ndarray) -> np.ndarray:
        """The epigraph's variables where every band row (and the mean's) is tight at unit-scaled z."""
        levels = self.peak_levels(z)
        return np.array(levels if self.weights is None else [*levels, self._mean(levels) ** 2])

    def seeded(self, z0: np.ndarray) -> WarmState:
        """A start at unit-scaled z0, a point given as near an optimum, for the
        warm solver: the variables of a cold start there (the epigraph tight),
        the multipliers zero. From a neighbouring sweep case's optimum it ends
        sooner than a cold start, and in the seed's basin, which a cold start
        often leaves (``benchmarks/warm_seeds.py``, docs/benchmarks.md)."""
        x = self.start(z0)
        return WarmState(x, np.zeros(len(x)), np.zeros(len(self.lbg)))

    def start(self, z0: np.ndarray) -> np.ndarray:
        """The NLP's variables at unit-scaled z0 (clipped into the box), the epigraph's tight there."""
        z0 = np.clip(np.asarray(z0, dtype=float), 0.0, 1.0)
        return np.append(z0, self.tight(z0)) if self.epigraph else z0

    def for_study(self, fns: StudyFunctions) -> "NLP":
        """This NLP for the functions of a study of the same structure
        (``StudyFunctions.for_study``: other tuned bounds and limits): the
        same graph, compiled library and IPOPT instances (and screening and
        slot NLPs, in views of their own), that study's numbers as parameters."""
        other = _view(self)
        other.fns = fns
        other._case = ca.DM(other.case_values())
        other.__dict__.pop("coarse", None)  # this study's view of it, made on first use
        return other

    def peak2(self, z: np.ndarray) -> float:
        """The peak of the normalised |H|² over the band at unit-scaled z."""
        if self._peak2 is None:
            raise ValueError("a chunked quadrature NLP has no band rows to take the peak of")
        return float(self._peak2(z, self._case))

    def merit(self, z: np.ndarray) -> tuple[float, float]:
        """(the objective normalised by the baseline, the design-constraint excess) at z (grid rows)."""
        m, e = self._merit(z, self._case)
        return float(m), float(e)

    def functions(self, v):
        """(f, g) at the NLP's variables v (numbers or CasADi symbols), for
        solvers other than IPOPT (benchmarks); without the exchange's slots."""
        return self._oracle(v, ca.vertcat(ca.DM.ones(self.n_slot_params) * float(self.band_hz[0]), self._case))

    # tol 1e-6: tighter tolerances make IPOPT stall in the degenerate optimum
    # (several band peaks and bounds active) and report failure. The linear
    # solver's options are ``kkt.ipopt_options``. No iterative refinement of a step unless its residual asks for it (IPOPT
    # refines at least once by default): −9 % per iteration, +5 % iterations,
    # as many failed starts (Model B relaxed 3 against 1, external 1 and 1,
    # of 128 each). No multipliers of the parameters (``lam_p``, an extra
    # derivative evaluation after each solve): nothing uses them (docs/benchmarks.md).
    _OPTIONS = {"ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": False, "ipopt.tol": 1e-6,
                "error_on_fail": False, "ipopt.min_refinement_steps": 0, "calc_lam_p": False}

    #: multistart stages: screening (a short cold run), its resumption (a
    #: short warm one), and the solve to the end (cold, or warm from screening)
    STAGES = ("screen", "resume", "full", "exchange", "tunnel")

    def __getstate__(self) -> dict:
        """What a worker started by spawn or forkserver gets (pickled): every
        attribute but the IPOPT instances, which it builds from the same
        ``_oracle`` on first use; CasADi Functions pickle serialised, the
        study's functions are rebuilt from the study (``StudyFunctions``)."""
        return {**self.__dict__, "_solvers": {}}

    def block(self, kind: str, slot: bool = False) -> Block | None:
        """The block of rows of a kind (grid points, or the exchange's slots), if the NLP has it."""
        return next((b for b in self.blocks if b.kind == kind and b.slot == slot), None)

    def required_block(self, kind: str, slot: bool = False) -> Block:
        """The block of rows of a kind that the NLP was built with (``block``); KeyError if it has none."""
        b = self.block(kind, slot)
        if b is None:
            raise KeyError(f"the NLP has no {'slot ' if slot else ''}rows of {kind!r}")
        return b

    @property
    def quadrature(self) -> Quadrature:
        """The study's objective as the quadrature over the band that an NLP
        without an epigraph minimises (``Quadrature.merit``)."""
        obj = self.fns.study.objective
        if not isinstance(obj, Quadrature):
            raise TypeError(f"the objective {obj.aggregate!r} is not a quadrature over the band")
        return obj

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
            max_iter = {"screen": first, "resume": second, "full": 1000, "exchange": 1000, "tunnel": TUNNEL_ITERATIONS}
            options: dict[str, float | str] = {"ipopt.max_iter": max_iter[stage]}
            if stage == "tunnel":
                options["ipopt.max_resto_iter"] = TUNNEL_RESTORATION_ITERATIONS
            if stage == "exchange":  # rows of squared magnitudes: 1e-9 there is ~5e-10 on a magnitude
                options["ipopt.constr_viol_tol"] = EXCHANGE_CONSTR_VIOL_TOL
            if not all(c.quantity.exact_hessian for c in self.fns.study.constraints):
                options["ipopt.hessian_approximation"] = "limited-memory"
            if warm:
                push = 1e-3
                options.update({"ipopt.warm_start_init_point": "yes",
                                "ipopt.mu_init": 1e-5 if stage == "full" else 1e-4,
                                "ipopt.warm_start_bound_push": push, "ipopt.warm_start_mult_bound_push": push,
                                "ipopt.warm_start_slack_bound_push": push})
            # the derivatives (Hessian of the Lagrangian, Jacobians) are those
            # of the first instance: derived once per graph, not per stage
            # (Model A 80 ms, its road objective 0.56 s each, docs/benchmarks.md)
            derived = self.shared.get("derived", {})
            solver = ca.nlpsol(f"{stage}_{'warm' if warm else 'cold'}", "ipopt", self.source(),
                               {**self._OPTIONS, **kkt.ipopt_options(self.linear_solver), **options,
                                "cache": derived})
            if not derived:
                self.shared["derived"] = {name: solver.get_function(name) for name in solver.get_function()}
            self._solvers[key] = solver
        return self._solvers[key]

    def source(self) -> ca.Function | str:
        """What IPOPT's instances are built from: the compiled library's path,
        or the oracle Function (compiling off, no compiler, a failed build).
        The path is found (or the library built) once, before a pool forks,
        and pickled with the NLP, so that a spawned worker loads the library
        instead of compiling (or hashing the graph) again."""
        library = self.shared.get("library")
        if library is None or (library and not Path(library).is_file()):
            load_libraries([self])
        return self.shared["library"] or self._oracle

    @cached_property
    def coarse(self) -> "NLP":
        """The same NLP on every other point of the constraint grids (travel,
        harshness; ends kept), for ranking candidates cheaply. The objective
        band keeps every point: where a design can gain only ~1 % (Model C),
        a coarser band misjudges peaks by as much and ranks "decoupler off"
        starts first (23 of 64 starts at the best optimum against 64 of 64).
        Built once per structure (``shared``), viewed for this study."""
        def half(f: np.ndarray) -> np.ndarray:
            return np.unique(np.append(f[::2], f[-1]))
        if "coarse" not in self.shared:
            self.shared["coarse"] = NLP(self.fns, self.band_hz, {k: half(f) for k, f in self.grids.items()},
                                         self.baseline_peak, self.screen_iterations, self.linear_solver,
                                         compile=self.compile, case_peaks=self.case_peaks)
        return self.shared["coarse"].for_study(self.fns)

    def shared_rows(self, other: "NLP") -> np.ndarray:
        """For each constraint row of ``other`` (an NLP on a subset of this
        one's grid points), the row of this NLP that states the same constraint."""
        rows = np.empty(len(other.lbg), dtype=int)
        for theirs in other.blocks:
            mine = self.required_block(theirs.kind, theirs.slot)
            if theirs.freqs_hz is None or theirs.slot:
                rows[theirs.span] = mine.start + np.arange(theirs.rows)
                continue
            freqs = theirs.freqs_hz
            per = theirs.rows // len(freqs)  # rows per frequency (several decouplers)
            grid = mine.grid
            at = np.minimum(np.searchsorted(grid, freqs), len(grid) - 1)
            if not np.allclose(grid[at], freqs, rtol=1e-12, atol=0):
                raise ValueError(f"{theirs.kind}: the other NLP's grid is not a subset of this one's")
            rows[theirs.span] = (mine.start + per * at[:, None] + np.arange(per)).ravel()
        return rows

    def warm_from(self, other: "NLP", warm: WarmState) -> WarmState:
        """``other``'s primal–dual point as a start for this NLP: the same
        variables and bound multipliers, the constraint multipliers of the
        grid points they share (zero at the others), and for the epigraph t
        raised to this grid's peak so that every band constraint holds."""
        lam = np.zeros(len(self.lbg))
        lam[self.shared_rows(other)] = warm.lam_g
        x = self.lifted(warm.x, self.peak_levels(np.clip(warm.x[:self.n], 0.0, 1.0))) if self.epigraph else warm.x.copy()
        return WarmState(x, warm.lam_x, lam)

    def slot_inputs(self, points: dict[str, np.ndarray]) -> dict:
        """Solver inputs that put ``points`` (Hz, per grid kind) into the slots
        and bound their rows like the grid's; the other slots stay free."""
        p = np.full(self.n_params, float(self.band_hz[0]))
        p[self.n_slot_params:] = np.array(self._case).ravel()
        ubg = self.ubg.copy()
        for kind, freqs in points.items():
            if len(freqs) > self.slots:
                raise ValueError(f"{kind}: {len(freqs)} points for {self.slots} slots")
            p[self.slot_params[kind][:len(freqs)]] = freqs
            b = self.required_block(kind, slot=True)
            per = b.rows // self.slots
            ubg[b.start:b.start + per * len(freqs)] = self.slot_bounds[kind]
        return {"p": ca.DM(p), "ubg": ca.DM(ubg)}

    def inputs(self, points: dict[str, np.ndarray] | None = None) -> dict:
        """An IPOPT instance's inputs but the start: the bounds of the
        variables and rows, and the parameters (the case's numbers; with
        slots, ``points`` in them, ``slot_inputs``)."""
        return {**self._bounds, **(self.slot_inputs(points or {}) if self.slots else {"p": self._case})}

    def solve(self, z0: np.ndarray | None = None, warm: WarmState | None = None, stage: str = "full",
              points: dict[str, np.ndarray] | None = None, t_max: float | None = None) -> Solve:
        """One IPOPT run of a stage (``STAGES``) from unit-scaled start z0, or
        from a previous run's ``warm`` state (from z0 if that state is not
        finite), with ``points`` in the slots and the epigraph bounded by
        ``t_max`` (tunnelling). The result's ``warm`` is the primal–dual point reached."""
        inputs = self.inputs(points)
        if t_max is not None:
            ubx = np.array(inputs["ubx"]).ravel()
            ubx[-1] = t_max
            inputs["ubx"] = ca.DM(ubx)
        if warm is not None and warm.finite:
            solver = self.solver(stage, warm=True)
            sol = solver(x0=warm.x, lam_x0=warm.lam_x, lam_g0=warm.lam_g, **inputs)
        else:
            if z0 is None:
                raise ValueError("NLP.solve: no start z0, and no finite warm state to start from")
            solver = self.solver(stage)
            x0 = self.start(z0)
            if self.epigraph:  # t at most t_max
                x0[-1] = min(x0[-1], t_max or np.inf)
            sol = solver(x0=x0, **inputs)
        stats = solver.stats()
        state = WarmState(*(np.array(sol[k]).ravel() for k in ("x", "lam_x", "lam_g")))
        zopt = np.clip(state.x[: self.n], 0.0, 1.0)
        merit, excess = self.merit(zopt)
        x = self.fns.physical(zopt)
        finite = all(math.isfinite(v) for v in (merit, excess)) and bool(np.all(np.isfinite(x)))
        # a non-finite response or metric is never a result: the start is recorded as failed
        return Solve(z=zopt, x=x, status=stats["return_status"] if finite else "Non_Finite_Response",
                     success=bool(stats["success"]) and finite, iterations=int(stats["iter_count"]),
                     objective=self.denormalise(merit) if finite else math.inf, violation=max(excess, 0.0) if finite else math.inf,
                     warm=state)

    def active_set(self, state: WarmState) -> tuple[str, ...]:
        """The constraints active at a solve's end (``warm`` state): each block
        of rows (travel, harshness, rod area) and each validity row within
        ``ACTIVE_ATOL`` of its bound (rows are O(1)), and each variable bound
        with a multiplier above ``ACTIVE_MULTIPLIER`` (a flat direction, such
        as a locked decoupler's mass, has none, wherever it ends)."""
        g = np.array(self.functions(state.x)[1]).ravel()
        active = []
        for b in self.blocks:
            if b.kind in self.band_kinds or b.kind == Rows.MEAN or b.slot:
                continue
            rows = b.span
            near = (np.abs(g[rows] - self.ubg[rows]) <= ACTIVE_ATOL) | (np.abs(g[rows] - self.lbg[rows]) <= ACTIVE_ATOL)
            if b.kind == Rows.VALIDITY:
                active += [f"{Rows.VALIDITY}: {name}" for name, on in zip(self.fns.validity_names, near) if on]
            elif near.any():
                active.append(str(b.kind))
        z, lam = state.x[:self.n], state.lam_x[:self.n]
        for name, zi, li in zip(self.fns.names, z, lam):
            if zi <= ACTIVE_ATOL and li < -ACTIVE_MULTIPLIER:
                active.append(f"{name} at lower bound")
            elif zi >= 1 - ACTIVE_ATOL and li > ACTIVE_MULTIPLIER:
                active.append(f"{name} at upper bound")
        return tuple(active)

    def denormalise(self, merit: float) -> float:
        """The physical objective (peak |H|, mean |H|^power, RMS on the road) from the normalised merit."""
        return self.fns.study.objective.denormalise(merit, self.baseline_peak, self.scale)


def load_libraries(nlps: list[NLP]) -> None:
    """Find the compiled libraries of ``nlps`` (those that ``compile``), the
    missing ones built side by side (``compiled.libraries``)."""
    todo = [n for n in nlps if n.compile]
    for n in nlps:
        if not n.compile:
            n.shared["library"] = ""  # the oracle is used
    if not todo:
        return
    rows = " and ".join(str(len(n.lbg)) for n in todo)
    paths = compiled.libraries([n._oracle for n in todo],
                               f"{todo[0].fns.study.name}'s NLP{'s' * (len(todo) > 1)} ({rows} rows)",
                               [_graph_keys(n) for n in todo] if compiled.enabled() else None)
    for n, path in zip(todo, paths):
        n.shared["library"] = path or ""


def _graph_keys(nlp: NLP) -> compiled.Keys:
    """The cache keys of ``nlp``'s compiled library, found once per structure
    (its graph's, kept in ``shared``) for every later view of it."""
    if "keys" not in nlp.shared:
        nlp.shared["keys"] = compiled.graph_keys(nlp._oracle)
    return nlp.shared["keys"]
