"""Time-domain simulation of a model's root equations: the damper
dynamometer and the free quarter car.

The root equations Σ_k A_k s^k u = Σ_k B_k s^k x (``RootEquations``) are
integrated directly as the descriptor system they are: every s acting on an
unknown becomes the BDF2 derivative (3y_{n+1} − 4y_n + y_{n−1})/2h, applied
once for s and twice for s², so each step solves one linear system
(A0 + αA1 + α²A2)u_{n+1} = …, α = 3/2h. BDF2 is L-stable and convergent for
the index-1 and index-2 algebraic constraints these lumped models contain
(volumes tied to the stroke, massless pistons), which explicit integrators
cannot take; its error is O((ωh)²). Inputs x(t) are prescribed analytically,
with exact derivatives.

One discretisation, two drivers. ``bdf2_maps`` writes the step's linear maps
in CasADi operations, so the same code gives numbers and expressions:

* the rig (thesis Sections 2.1.5, 4.4.5, ``Dyno``): x1 = 0,
  x2 = a·sin(2πft); the force F2 on the cylinder is recorded over a periodic
  steady state (successive periods agreeing to a relative 1e-9; the linear
  rig's periodic state is solved for as the fixed point of the period's step
  map rather than by running lightly damped transients out, hundreds of
  periods), and the force at peak velocity (t = kT, where the stroke crosses
  zero) is the F–v point, for each frequency. Its maps are evaluated once,
  numerically; the periodic state and the nonlinear orifice's Newton step
  are NumPy.
* the free quarter car (``quarter_car_response``) from rest under a sampled
  road xr: the maps are expressions of the parameter vector, and the step is
  folded over the samples (``Function.mapaccum``) in blocks of ``BLOCK``
  steps, so that a response (and any metric of it) is a CasADi expression of
  the parameters with exact derivatives, or numbers when they are numbers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property, lru_cache
from typing import Any, Mapping, Sequence
from weakref import WeakKeyDictionary

import casadi as ca
import numpy as np

from ..models.base import Model
from .orifice import Orifice
from .quarter_car import QuarterCar
from .response import ResponseFunction


class NoSteadyState(RuntimeError):
    """The rig never settles: the model's internal dynamics are unstable (an
    active, non-passive model) or too slow for ``max_periods``."""


DEGREES = 3  # coefficient stacks hold s^0, s^1, s^2
#: the step matrix K = A0 + αA1 + α²A2 spans ~23 decades (Rh·α² beside unit
#: rows): LU with partial pivoting inverts it to round-off, CasADi's QR loses
#: 8 digits of it
LINSOL = "lapacklu"
#: steps per folded block: one CasADi call per block, not per step (≈8× faster)
BLOCK = 50

_STACKS: WeakKeyDictionary = WeakKeyDictionary()


def _stack_function(model: Model) -> ca.Function:
    """p (``model.symbols`` order) → the coefficient stacks A0, A1, A2 (n×n),
    B0.. (n×2), C0.. (m×n), D0.. (m×2), built once per model."""
    if model not in _STACKS:
        eqs = model.root_equations()
        polys = {"A": eqs.A, "B": eqs.B, "C": eqs.Cy, "D": eqs.Dy}
        if any(len(q) > DEGREES for rows in polys.values() for row in rows for q in row):
            raise ValueError("root equations above second order in s are not supported in the time domain")
        n, m, k_in = len(eqs.unknowns), len(eqs.outputs), len(eqs.inputs)
        shapes = {"A": (n, n), "B": (n, k_in), "C": (m, n), "D": (m, k_in)}
        out = {key: [ca.SX(*shape) for _ in range(DEGREES)] for key, shape in shapes.items()}
        for key, rows in polys.items():
            for i, row in enumerate(rows):
                for j, q in enumerate(row):
                    for k, c in enumerate(q):
                        out[key][k][i, j] = c
        _STACKS[model] = ca.Function("coefficient_stacks", [ca.vertcat(*model.symbols.values())],
                                     [M for key in "ABCD" for M in out[key]])
    return _STACKS[model]


def parameter_vector(model: Model, values: Mapping[str, float]) -> ca.DM:
    """``values`` as the vector the model's symbols are stacked in."""
    return ca.DM([float(values[name]) for name in model.symbols])


def coefficient_stacks(model: Model, p: Any) -> dict[str, list]:
    """{"A", "B", "C", "D"} → their three coefficient matrices at the parameter
    vector ``p`` (numbers or a CasADi expression)."""
    flat = _stack_function(model)(p)
    return {key: list(flat[i * DEGREES:(i + 1) * DEGREES]) for i, key in enumerate("ABCD")}


def _matrices(model: Model, values: Mapping[str, float]):
    """Numeric coefficient stacks A[k] (n×n), B[k] (n×2), C[k] (m×n), D[k] (m×2),
    k = 0, 1, 2, as NumPy arrays."""
    stacks = coefficient_stacks(model, parameter_vector(model, values))
    return {key: np.stack([np.array(M) for M in Ms]) for key, Ms in stacks.items()}, \
        list(model.root_equations().outputs)


@lru_cache(maxsize=None)
def _inverse(n: int) -> ca.Function:
    K = ca.MX.sym("K", n, n)
    return ca.Function("inverse", [K], [ca.solve(K, ca.DM.eye(n), LINSOL, {})])


def bdf2_maps(A: Sequence[Any], h: float) -> list:
    """BDF2 on Σ_k A_k s^k u = b with a constant step h, as linear maps of
    [S; b], S = (u_{n−1}, u_n, d1_{n−1}, d1_n): s acting on y becomes
    (3y_{n+1} − 4y_n + y_{n−1})/2h, applied once for s and twice for s², so
    d1 = α·u_{n+1} + β1 and d2 = α·d1_{n+1} + β2 with α = 3/2h, and each step
    solves K·u_{n+1} = b − A1·β1 − A2·(α·β1 + β2), K = A0 + α·A1 + α²·A2.
    Returns the maps [S; b] → u, d1, d2 at the new step (each n × 5n), in the
    type of ``A`` (numbers or CasADi expressions)."""
    n = A[0].shape[1]
    alpha = 3.0 / (2.0 * h)
    K_inv = _inverse(n)(A[0] + alpha * A[1] + alpha**2 * A[2])  # constant step: factor once (n ≤ ~12)
    eye, zero = np.eye(n), np.zeros((n, n))
    beta1 = np.hstack([eye, -4 * eye, zero, zero]) / (2 * h)  # β1, β2 as maps of S
    beta2 = np.hstack([zero, zero, eye, -4 * eye]) / (2 * h)
    U = ca.horzcat(-ca.mtimes(K_inv, ca.mtimes(A[1], beta1) + ca.mtimes(A[2], alpha * beta1 + beta2)), K_inv)
    D1 = alpha * U + np.hstack([beta1, zero])
    return [U, D1, alpha * D1 + np.hstack([beta2, zero])]


class _BDF2:
    """``bdf2_maps`` at numeric A, as NumPy: one step is
    S' = TE·[S; b] = T·S + E·b (+ e·φ, a force φ added to one row, the
    nonlinear orifice: ``force_column``), and [u, d1, d2] at the new step are
    ``W`` · [S; b]."""

    def __init__(self, A: np.ndarray, h: float):
        n = A.shape[1]
        self.n = n
        self.W = np.stack([np.array(M) for M in bdf2_maps([ca.DM(Ak) for Ak in A], h)])
        shift = np.zeros((2 * n, 5 * n))  # u_n and d1_n move down a place
        shift[:n, n:2 * n] = shift[n:, 3 * n:4 * n] = np.eye(n)
        #: the step map of [S; b], and its parts acting on S and on b
        self.TE = np.vstack([shift[:n], self.W[0], shift[n:], self.W[1]])
        self.T, self.E = self.TE[:, :4 * n], self.TE[:, 4 * n:]

    def force_column(self, row: int) -> tuple[np.ndarray, np.ndarray]:
        """Where a force on equation ``row`` enters: u, d1, d2 at the new step
        (3 × n, the maps' column of b_row) and the state (4n)."""
        w = self.W[:, :, 4 * self.n + row]
        return w, np.concatenate([np.zeros(self.n), w[0], np.zeros(self.n), w[1]])

    @cached_property
    def spectral_radius(self) -> float:
        """max |λ(T)|: the transients decay where it is below 1."""
        return float(np.max(np.abs(np.linalg.eigvals(self.T))))

    def periodic_state(self, b: np.ndarray) -> np.ndarray | None:
        """The state at the start of a period of the linear recurrence's
        periodic steady state under the period's forcing ``b`` (steps × n),
        (I − T^N)·S = Σ_j T^(N−1−j)·E·b_j, found directly instead of by
        running the transient out; None where the transient decays too
        slowly over a period for that solve to be well conditioned."""
        c = np.zeros(4 * self.n)
        for bj in b:
            c = self.T @ c + self.E @ bj
        if self.spectral_radius ** len(b) > 1 - 1e-6:  # the spectral radius of T^N
            return None
        return np.linalg.solve(np.eye(4 * self.n) - np.linalg.matrix_power(self.T, len(b)), c)


@dataclass(kw_only=True, frozen=True)
class _NonlinearOrifice:
    """Where the rig's nonlinear orifice acts: its equation ``row``, the flow
    unknown ``col``, the piston's annulus ``area`` = Ap − Ar (m²), the
    linear Rh (N·s/m⁵) and the ``law``."""

    row: int
    col: int
    area: float
    Rh: float
    law: Orifice


@dataclass
class Dyno:
    """The dynamometer rig on one model at fixed parameter values; with an
    ``orifice``, the model's orifice term Rh·s·Vh is replaced by the nonlinear
    (and possibly semi-active) law of ``orifice.py``, solved by Newton's method
    at every step."""

    model: Model
    values: Mapping[str, float]
    orifice: Orifice | None = None

    def __post_init__(self) -> None:
        self.m, self.outputs = _matrices(self.model, self.values)
        self.linear_A = self.m["A"].copy()  # with the model's linear orifice: the start of a nonlinear run
        self.nonlinear: _NonlinearOrifice | None = None
        if self.orifice is not None:
            term = self.model.orifice_term
            if term is None:
                raise ValueError(f"{self.model.name} does not declare its orifice term; a nonlinear orifice "
                                 f"needs one (Model A and embodiments C-I have it)")
            row, unknown = term
            col = list(self.model.root_equations().unknowns).index(unknown)
            area = self.values["Ap"] - self.values["Ar"]
            self.m["A"][1, row, col] = 0.0  # the linear orifice leaves; Φ takes its place
            self.nonlinear = _NonlinearOrifice(row=row, col=col, area=area, Rh=self.values["Rh"], law=self.orifice)

    def force_at_peak_velocity(self, amplitude: float, freqs_hz: np.ndarray, steps_per_period: int = 400,
                               max_periods: int = 400, output: str = "F2",
                               rebound: bool = False) -> tuple[np.ndarray, ...]:
        """(peak velocity, force at peak compression velocity[, force at peak
        rebound velocity]) per frequency, from the time domain."""
        v, F, R = [], [], []
        for f in np.asarray(freqs_hz, dtype=float):
            t, force = self.steady_period(amplitude, f, steps_per_period, max_periods, output)
            v.append(amplitude * 2 * np.pi * f)
            F.append(force[0])  # t = kT: stroke zero, velocity +aω (compression)
            R.append(force[steps_per_period // 2])  # t = kT + T/2: velocity −aω (rebound)
        return (np.array(v), np.array(F), np.array(R)) if rebound else (np.array(v), np.array(F))

    def steady_period(self, amplitude: float, freq_hz: float, steps_per_period: int = 400,
                      max_periods: int = 400, output: str = "F2") -> tuple[np.ndarray, np.ndarray]:
        """One period of the output at periodic steady state.

        The linear rig's periodic state is solved for directly
        (``_BDF2.periodic_state``), after checking that its transients decay
        (a spectral radius of the step map above 1 is an unstable model,
        whose periodic solution never occurs); the nonlinear rig starts from
        the linear orifice's. Periods are then stepped until two agree to a
        relative 1e-9, as from rest (the linear rig's first two agree)."""
        B, C, D = (self.m[k] for k in "BCD")
        w = 2 * np.pi * freq_hz
        h = 1.0 / (freq_hz * steps_per_period)
        iy = self.outputs.index(output)
        # x1 = 0, x2 = a sin(ωt) at the period's steps t = (j + 1)h: the k-th derivative is a ω^k sin(ωt + kπ/2)
        t = (np.arange(steps_per_period) + 1) * h
        xs = [np.stack([np.zeros_like(t), amplitude * w**k * np.sin(w * t + k * np.pi / 2)], axis=1)
              for k in range(DEGREES)]
        b = np.asarray(sum(x @ Bk.T for x, Bk in zip(xs, B)))
        dx = np.asarray(sum(x @ Dk[iy] for x, Dk in zip(xs, D)))
        linear = _BDF2(self.linear_A, h)
        unstable = linear.spectral_radius > 1 + 1e-9
        if unstable and self.nonlinear is None:
            raise NoSteadyState(f"the response grows without bound at {freq_hz:g} Hz: the model's internal "
                                f"dynamics are unstable on the rig")
        state = None if unstable else linear.periodic_state(b)
        state = np.zeros(4 * linear.n) if state is None else state
        nl = self.nonlinear
        bdf = linear if nl is None else _BDF2(self.m["A"], h)
        Y = sum(C[k][iy] @ bdf.W[k] for k in range(DEGREES))  # the output of [S; b], less D·x
        if nl is not None:
            w_phi, e_phi = bdf.force_column(nl.row)
            gain = nl.Rh * nl.area / (nl.law.low_speed_rate * nl.law.control(amplitude * w * np.cos(w * t)))
            flow = bdf.W[1][nl.col]  # the orifice flow q = d1[col] of [S; b], less the force's share
            q_phi = w_phi[1][nl.col]  # and per unit force
            y_phi = sum(C[k][iy] @ w_phi[k] for k in range(DEGREES))
        previous = None
        for period in range(max_periods):
            y = np.empty(steps_per_period)
            for j in range(steps_per_period):
                sb = np.concatenate([state, b[j]])
                y[j] = Y @ sb + dx[j]
                state = bdf.TE @ sb
                if nl is not None:
                    phi = gain[j] * _orifice_law(nl, flow @ sb, q_phi * gain[j], sb[3 * bdf.n + nl.col])
                    y[j] += y_phi * phi
                    state += e_phi * phi
            if not np.all(np.isfinite(y)) or (previous is not None and np.max(np.abs(y)) > 1e6 * np.max(np.abs(previous))):
                raise NoSteadyState(f"the response grows without bound at {freq_hz:g} Hz: the model's internal "
                                    f"dynamics are unstable on the rig")
            if previous is not None and np.max(np.abs(y - previous)) <= 1e-9 * max(np.max(np.abs(y)), 1e-300):
                break
            previous = y
        else:
            raise NoSteadyState(f"no periodic steady state after {max_periods} periods at {freq_hz:g} Hz")
        # y[j] is at t = (j + 1)h; rotate so that entry 0 is t = kT (stroke 0, velocity +aω)
        y = np.roll(y, 1)
        return np.arange(steps_per_period) * h, y


def _orifice_law(nl: _NonlinearOrifice, q_linear: float, c: float, q: float) -> float:
    """The orifice law F(q/area) (times the step's gain: the force Φ on the
    orifice's equation) at the flow q solving q = q_linear + c·F(q/area), the
    step's one nonlinear equation (the flow is linear in the force), by
    Newton's method from the previous step's flow ``q``."""
    o, area = nl.law, nl.area
    for _ in range(50):
        residual = q - q_linear - c * o.passive_force(q / area)
        dq = -residual / (1.0 - c * o.passive_slope(q / area) / area)
        q += dq
        if abs(dq) <= 1e-12 * max(abs(q), 1e-300):
            return float(o.passive_force(q / area))
    raise NoSteadyState("Newton's method did not converge on the orifice law; increase its smoothing")


def frequency_domain_fv(model: Model, values: Mapping[str, float], amplitude: float,
                        freqs_hz: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The same F–v points from the frequency response: at t = kT the stroke
    a·sin(ωt) is zero with velocity aω, and F2 = a·Im Z22(jω)."""
    D = ResponseFunction(model, values)([], freqs_hz).stiffness
    return amplitude * 2 * np.pi * np.asarray(freqs_hz), amplitude * D.imag


@dataclass(kw_only=True, frozen=True)
class QuarterCarSystem:
    """The free quarter car (``quarter_car.QuarterCar``, the statement the
    frequency responses use) around the absorber's root equations, as one
    descriptor system in unknowns [u, x1, x2] driven by the road xr:
    A(s)u = B(s)[x1; x2] and (M s² + K)[x1; x2] − S·[F1; F2] = r·xr with
    F = C(s)u + D(s)[x1; x2]; entries are numbers or expressions of the
    parameter vector."""

    #: the coefficient stacks of s^0, s^1, s^2 (N × N)
    A: list
    #: the road's column (N × 1): it enters without derivatives
    b: Any
    #: probe rows over [u; d1; d2] (3N columns): the body acceleration s²x1,
    #: then each travel output (``Model.travel_outputs``)
    probes: Any
    probe_names: tuple[str, ...]

    @property
    def size(self) -> int:
        return self.A[0].shape[1]


def quarter_car_matrices(model: Model, p: Any) -> QuarterCarSystem:
    """The free quarter car around ``model`` at the parameter vector ``p``."""
    stacks = coefficient_stacks(model, p)
    A, B, C, D = (stacks[k] for k in "ABCD")
    car = QuarterCar.of(dict(zip(model.symbols, ca.vertsplit(p))), model.includes_spring)
    outputs = list(model.root_equations().outputs)
    forces = [outputs.index("F1"), outputs.index("F2")]
    AA = []
    for k in range(DEGREES):
        car_k = car.M if k == 2 else car.K if k == 0 else ((0.0, 0.0), (0.0, 0.0))
        rows = [ca.horzcat(-car.S[i] * C[k][forces[i], :], ca.horzcat(*car_k[i]) - car.S[i] * D[k][forces[i], :])
                for i in range(2)]
        AA.append(ca.vertcat(ca.horzcat(A[k], -B[k]), *rows))
    n = A[0].shape[1]
    N = n + 2
    body = np.zeros((1, 3 * N))
    body[0, 2 * N + n] = 1.0  # d2 of x1
    travel = [ca.horzcat(*[ca.horzcat(C[k][outputs.index(y), :], D[k][outputs.index(y), :]) for k in range(DEGREES)])
              for y in model.travel_outputs]
    return QuarterCarSystem(A=AA, b=ca.vertcat(ca.DM.zeros(n), 0.0, car.r[1]), probes=ca.vertcat(body, *travel),
                            probe_names=("a1",) + tuple(model.travel_outputs))


@lru_cache(maxsize=None)
def _block(N: int, probes: int) -> ca.Function:
    """``BLOCK`` BDF2 steps of an N-unknown system in one SX function:
    (S, r[1 × BLOCK], U, G, c) → (S after the block, histories), U the map
    [S; r] → u_{n+1} (``bdf2_maps`` with the road's column folded in), G the
    probe rows, c = 1/2h; histories are [u; d1; G·[u; d1; d2]] per step."""
    S0, r = ca.SX.sym("S", 4 * N), ca.SX.sym("r", 1, BLOCK)
    U, G, c = ca.SX.sym("U", N, 4 * N + 1), ca.SX.sym("G", probes, 3 * N), ca.SX.sym("c")
    S, out = S0, []
    for j in range(BLOCK):
        u_prev, u, d_prev, d = S[:N], S[N:2 * N], S[2 * N:3 * N], S[3 * N:]
        u_new = ca.mtimes(U, ca.vertcat(S, r[j]))
        d_new = (3 * u_new - 4 * u + u_prev) * c  # as bdf2_maps: the BDF2 derivative, once and twice
        dd_new = (3 * d_new - 4 * d + d_prev) * c
        out.append(ca.vertcat(u_new, d_new, ca.mtimes(G, ca.vertcat(u_new, d_new, dd_new))))
        S = ca.vertcat(u, u_new, d, d_new)
    return ca.Function("bdf2_block", [S0, r, U, G, c], [S, ca.horzcat(*out)])


@lru_cache(maxsize=None)
def _run(N: int, probes: int, blocks: int) -> ca.Function:
    """``blocks`` of ``_block`` in sequence (a mapaccum), built once per size:
    building it costs more than a numeric run (docs/benchmarks.md)."""
    return _block(N, probes).mapaccum("bdf2_run", blocks, 1, {"base": -1})


def quarter_car_response(model: Model, p: Any, segments: Sequence[tuple[float, np.ndarray]]) -> dict[str, Any]:
    """Histories of the free quarter car from rest under the road xr, sampled
    over ``segments`` of constant step: (h, xr at t_0 + h, t_0 + 2h, …), the
    first from t = 0 at its first sample (xr(0)), each next step an integer
    multiple of the one before, its BDF2 history read off the previous
    segment's samples. Returns "x1", "x2" (m), "a1" (the BDF2 second
    derivative of x1, m/s²) and each travel output (m) as 1 × samples rows,
    numbers or expressions of the parameter vector ``p`` as ``p`` is."""
    system = quarter_car_matrices(model, p)
    N = system.size
    n = N - 2
    # the rows returned (x1, x2, the probes): taken from each segment's whole
    # history at once, as slicing and joining the whole of it was most of a
    # free-vehicle result's event time (docs/benchmarks.md)
    keep = [n, n + 1, *range(2 * N, 2 * N + len(system.probe_names))]
    rows, state, h_prev, samples = [], ca.DM.zeros(4 * N), None, 0
    last: Any = None  # the last segment's whole history
    for h, xr in segments:
        xr = np.asarray(xr, dtype=float).ravel()
        if h_prev is not None:
            k = round(h / h_prev)
            if abs(k * h_prev - h) > 1e-9 * h or k < 1 or k >= samples:
                raise ValueError(f"a segment's step {h:g} s is not a multiple of the last's {h_prev:g} s")
            j = samples - 1
            state = ca.vertcat(last[:N, j - k], last[:N, j], last[N:2 * N, j - k], last[N:2 * N, j])
        U = bdf2_maps(system.A, h)[0]
        U_r = ca.horzcat(U[:, :4 * N], ca.mtimes(U[:, 4 * N:], system.b))
        blocks = math.ceil(len(xr) / BLOCK)
        padded = np.zeros((1, blocks * BLOCK))
        padded[0, :len(xr)] = xr  # the tail past the last sample is computed and dropped
        _, last = _run(N, len(system.probe_names), blocks)(state, padded, U_r, system.probes, 1.0 / (2 * h))
        rows.append(last[keep, :len(xr)])
        h_prev, samples = h, len(xr)
    Y = ca.horzcat(*rows)
    return {"x1": Y[0, :], "x2": Y[1, :], **{name: Y[2 + i, :] for i, name in enumerate(system.probe_names)}}
