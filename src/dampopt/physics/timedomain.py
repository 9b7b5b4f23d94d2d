"""Time-domain simulation of a model's root equations (the damper dynamometer).

The root equations Σ_k A_k s^k u = Σ_k B_k s^k x (``RootEquations``) are
integrated directly as the descriptor system they are: every s acting on an
unknown becomes the BDF2 derivative (3y_{n+1} − 4y_n + y_{n−1})/2h, applied
once for s and twice for s², so each step solves one linear system
(A0 + αA1 + α²A2)u_{n+1} = …, α = 3/2h. BDF2 is L-stable and convergent for
the index-1 and index-2 algebraic constraints these lumped models contain
(volumes tied to the stroke, massless pistons), which explicit integrators
cannot take; its error is O((ωh)²). Inputs x(t) are prescribed analytically,
with exact derivatives.

The rig (thesis Sections 2.1.5, 4.4.5): x1 = 0, x2 = a·sin(2πft); the force
F2 on the cylinder is recorded over a periodic steady state (successive
periods agreeing to a relative 1e-9; the linear rig's periodic state is
solved for as the fixed point of the period's step map rather than by
running lightly damped transients out, hundreds of periods), and the force
at peak velocity (t = kT, where the stroke crosses zero) is the F–v point,
for each frequency.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Mapping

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


def _matrices(model: Model, values: Mapping[str, float]):
    """Numeric coefficient stacks A[k] (n×n), B[k] (n×2), C[k] (m×n), D[k] (m×2),
    k = 0, 1, 2, from one evaluation of all the root-equation coefficients."""
    eqs = model.root_equations()
    sym = model.symbols
    polys = {"A": eqs.A, "B": eqs.B, "C": eqs.Cy, "D": eqs.Dy}
    if any(len(p) > DEGREES for rows in polys.values() for row in rows for p in row):
        raise ValueError("root equations above second order in s are not supported in the time domain")
    n, m, k_in = len(eqs.unknowns), len(eqs.outputs), len(eqs.inputs)
    shapes = {"A": (n, n), "B": (n, k_in), "C": (m, n), "D": (m, k_in)}
    slots = [(key, k, i, j, c) for key, rows in polys.items() for i, row in enumerate(rows)
             for j, p in enumerate(row) for k, c in enumerate(p)]
    coeffs = ca.Function("coefficients", [ca.vertcat(*sym.values())], [ca.vertcat(*[c for *_, c in slots])])
    flat = np.array(coeffs([float(values[name]) for name in sym])).ravel() if slots else []
    out = {key: np.zeros((DEGREES,) + shape) for key, shape in shapes.items()}
    for (key, k, i, j, _), v in zip(slots, flat):
        out[key][k, i, j] = v
    return out, list(eqs.outputs)


class _BDF2:
    """BDF2 on Σ_k A_k s^k u = b with a constant step h, as a linear map of
    the state S = (u_{n−1}, u_n, d1_{n−1}, d1_n): s acting on y becomes
    (3y_{n+1} − 4y_n + y_{n−1})/2h, applied once for s and twice for s², so
    d1 = α·u_{n+1} + β1 and d2 = α·d1_{n+1} + β2 with α = 3/2h, and each step
    solves K·u_{n+1} = b − A1·β1 − A2·(α·β1 + β2), K = A0 + α·A1 + α²·A2.

    One step is S' = TE·[S; b] = T·S + E·b (+ e·φ, a force φ added to one
    row, the nonlinear orifice), and [u, d1, d2] at the new step are
    ``W`` · [S; b]."""

    def __init__(self, A: np.ndarray, h: float, row: int | None = None):
        n = A.shape[1]
        self.n = n
        alpha = 3.0 / (2.0 * h)
        K_inv = np.linalg.inv(A[0] + alpha * A[1] + alpha**2 * A[2])  # constant step: factor once (n ≤ ~12)
        eye, zero = np.eye(n), np.zeros((n, n))
        beta1 = np.hstack([eye, -4 * eye, zero, zero]) / (2 * h)  # β1, β2 as maps of S
        beta2 = np.hstack([zero, zero, eye, -4 * eye]) / (2 * h)
        U = np.hstack([-K_inv @ (A[1] @ beta1 + A[2] @ (alpha * beta1 + beta2)), K_inv])  # u_{n+1} of [S; b]
        D1 = alpha * U + np.hstack([beta1, zero])
        self.W = np.stack([U, D1, alpha * D1 + np.hstack([beta2, zero])])  # u, d1, d2 of [S; b]
        shift = np.zeros((2 * n, 5 * n))  # u_n and d1_n move down a place
        shift[:n, n:2 * n] = shift[n:, 3 * n:4 * n] = eye
        #: the step map of [S; b], and its parts acting on S and on b
        self.TE = np.vstack([shift[:n], U, shift[n:], D1])
        self.T, self.E = self.TE[:, :4 * n], self.TE[:, 4 * n:]
        #: where a force on equation ``row`` enters: u, d1, d2 and the state
        self.w = None if row is None else np.stack([K_inv[:, row], alpha * K_inv[:, row], alpha**2 * K_inv[:, row]])
        self.e = None if row is None else np.concatenate([np.zeros(n), self.w[0], np.zeros(n), self.w[1]])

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


@dataclass
class Dyno:
    """The dynamometer rig on one model at fixed parameter values; with an
    ``orifice``, the model's orifice term Rh·s·Vh is replaced by the nonlinear
    (and possibly semi-active) law of ``orifice.py``, solved by Newton's method
    at every step."""

    model: Model
    values: Mapping[str, float]
    orifice: Orifice | None = None

    def __post_init__(self):
        self.m, self.outputs = _matrices(self.model, self.values)
        self.linear_A = self.m["A"].copy()  # with the model's linear orifice: the start of a nonlinear run
        self.nonlinear = None
        if self.orifice is not None:
            term = self.model.orifice_term
            if term is None:
                raise ValueError(f"{self.model.name} does not declare its orifice term; a nonlinear orifice "
                                 f"needs one (Model A and embodiments C-I have it)")
            row, unknown = term
            col = list(self.model.root_equations().unknowns).index(unknown)
            area = self.values["Ap"] - self.values["Ar"]
            self.m["A"][1, row, col] = 0.0  # the linear orifice leaves; Φ takes its place
            self.nonlinear = (row, col, area, self.values["Rh"])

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
        b = sum(x @ Bk.T for x, Bk in zip(xs, B))
        dx = sum(x @ Dk[iy] for x, Dk in zip(xs, D))
        linear = _BDF2(self.linear_A, h)
        unstable = linear.spectral_radius > 1 + 1e-9
        if unstable and self.nonlinear is None:
            raise NoSteadyState(f"the response grows without bound at {freq_hz:g} Hz: the model's internal "
                                f"dynamics are unstable on the rig")
        state = None if unstable else linear.periodic_state(b)
        state = np.zeros(4 * linear.n) if state is None else state
        bdf = linear if self.nonlinear is None else _BDF2(self.m["A"], h, row=self.nonlinear[0])
        Y = sum(C[k][iy] @ bdf.W[k] for k in range(DEGREES))  # the output of [S; b], less D·x
        if self.nonlinear is not None:
            row, col, area, Rh = self.nonlinear
            gain = Rh * area / (self.orifice.low_speed_rate * self.orifice.control(amplitude * w * np.cos(w * t)))
            flow = bdf.W[1][col]  # the orifice flow q = d1[col] of [S; b], less the force's share
            q_phi = bdf.w[1][col]  # and per unit force
            y_phi = sum(C[k][iy] @ bdf.w[k] for k in range(DEGREES))
        previous = None
        for period in range(max_periods):
            y = np.empty(steps_per_period)
            for j in range(steps_per_period):
                sb = np.concatenate([state, b[j]])
                y[j] = Y @ sb + dx[j]
                state = bdf.TE @ sb
                if self.nonlinear is not None:
                    phi = gain[j] * self._orifice_law(flow @ sb, q_phi * gain[j], area, sb[3 * bdf.n + col])
                    y[j] += y_phi * phi
                    state += bdf.e * phi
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

    def _orifice_law(self, q_linear: float, c: float, area: float, q: float) -> float:
        """The orifice law F(q/area) (times the step's gain: the force Φ on
        the orifice's equation) at the flow q solving q = q_linear + c·F(q/area),
        the step's one nonlinear equation (the flow is linear in the force),
        by Newton's method from the previous step's flow ``q``."""
        o = self.orifice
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


def quarter_car_matrices(model: Model, values: Mapping[str, float]) -> tuple[np.ndarray, np.ndarray]:
    """The free quarter car (``quarter_car.QuarterCar``, the statement the
    frequency responses use) around the absorber's root equations, as one
    descriptor system in unknowns [u, x1, x2] driven by the road xr:
    A(s)u = B(s)[x1; x2] and (M s² + K)[x1; x2] − S·[F1; F2] = r·xr with
    F = C(s)u + D(s)[x1; x2]. Returns coefficient stacks AA (3 × N × N) and
    BB (3 × N × 1)."""
    m, outputs = _matrices(model, values)
    A, B, C, D = (m[k] for k in "ABCD")
    car = QuarterCar.of(values, model.includes_spring)
    n = A.shape[1]
    N = n + 2
    forces = [outputs.index("F1"), outputs.index("F2")]
    AA = np.zeros((3, N, N))
    BB = np.zeros((3, N, 1))
    AA[:, :n, :n], AA[:, :n, n:] = A, -B
    for i in range(2):
        row = n + i
        AA[2, row, n:] += car.M[i]
        AA[0, row, n:] += car.K[i]
        AA[:, row, :n] -= car.S[i] * C[:, forces[i]]
        AA[:, row, n:] -= car.S[i] * D[:, forces[i]]
        BB[0, row, 0] = car.r[i]
    return AA, BB


def simulate_linear(AA: np.ndarray, BB: np.ndarray, xr: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """BDF2 (as in ``Dyno``) on Σ AA_k s^k u = BB_0·xr for a sampled input xr
    (step h, from rest); returns u and its BDF2 second derivative per step."""
    if np.any(BB[1:]):
        raise ValueError("input derivatives are not supported here")
    bdf = _BDF2(AA, h)
    U, acc = np.empty((len(xr), AA.shape[1])), np.empty((len(xr), AA.shape[1]))
    state, b = np.zeros(4 * bdf.n), BB[0][:, 0]
    for j, x in enumerate(xr):
        sb = np.concatenate([state, b * x])
        U[j], acc[j] = bdf.W[0] @ sb, bdf.W[2] @ sb
        state = bdf.TE @ sb
    return U, acc
