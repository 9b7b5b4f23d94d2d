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
periods agreeing to a relative 1e-9), and the force at peak velocity (t = kT,
where the stroke crosses zero) is the F–v point, for each frequency.
"""

from __future__ import annotations

from dataclasses import dataclass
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
    """BDF2 on Σ_k A_k s^k u = rhs with a constant step h: s acting on y becomes
    (3y_{n+1} − 4y_n + y_{n−1})/2h, applied once for s and twice for s², so
    d1 = α·u_{n+1} + β1 and d2 = α·d1_{n+1} + β2 with α = 3/2h, and each step
    solves K·u_{n+1} = rhs − A1·β1 − A2·(α·β1 + β2), K = A0 + α·A1 + α²·A2."""

    def __init__(self, A: np.ndarray, h: float):
        self.A1, self.A2, self.h = A[1], A[2], h
        self.alpha = 3.0 / (2.0 * h)
        self.K = A[0] + self.alpha * A[1] + self.alpha**2 * A[2]
        self.K_inv = np.linalg.inv(self.K)  # constant step: factor once (n ≤ ~12)
        n = A.shape[1]
        self.u, self.d1 = [np.zeros(n), np.zeros(n)], [np.zeros(n), np.zeros(n)]  # at rest

    def prepare(self, rhs: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The step's right-hand side and the history terms β1, β2."""
        beta1 = (-4 * self.u[1] + self.u[0]) / (2 * self.h)
        beta2 = (-4 * self.d1[1] + self.d1[0]) / (2 * self.h)
        return rhs - self.A1 @ beta1 - self.A2 @ (self.alpha * beta1 + beta2), beta1, beta2

    def advance(self, un: np.ndarray, beta1: np.ndarray, beta2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Accept u_{n+1}; return its first and second derivatives."""
        d1n = self.alpha * un + beta1
        self.u, self.d1 = [self.u[1], un], [self.d1[1], d1n]
        return d1n, self.alpha * d1n + beta2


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
        """One period of the output at periodic steady state, from rest at t = 0."""
        B, C, D = (self.m[k] for k in "BCD")
        w = 2 * np.pi * freq_hz
        h = 1.0 / (freq_hz * steps_per_period)
        bdf = _BDF2(self.m["A"], h)
        iy = self.outputs.index(output)

        def x_derivs(t: float) -> list[np.ndarray]:
            # x1 = 0, x2 = a sin(ωt): the k-th derivative is a ω^k sin(ωt + kπ/2)
            return [np.array([0.0, amplitude * w**k * np.sin(w * t + k * np.pi / 2)]) for k in range(DEGREES)]

        previous = None
        for period in range(max_periods):
            y = np.empty(steps_per_period)
            for j in range(steps_per_period):
                t = (period * steps_per_period + j + 1) * h
                xs = x_derivs(t)
                rhs, beta1, beta2 = bdf.prepare(sum(Bk @ xk for Bk, xk in zip(B, xs)))
                un = (bdf.K_inv @ rhs if self.nonlinear is None
                      else self._newton(bdf, rhs, beta1, amplitude * w * np.cos(w * t)))
                d1n, d2n = bdf.advance(un, beta1, beta2)
                y[j] = (C[0][iy] @ un + C[1][iy] @ d1n + C[2][iy] @ d2n
                        + sum(Dk[iy] @ xk for Dk, xk in zip(D, xs)))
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


    def _newton(self, bdf: _BDF2, rhs, beta1, stroke_rate):
        """Solve K·u − e_row·Φ(q(u)) = rhs, q = α·u[col] + β1[col] (the orifice
        flow), from the previous step's u."""
        row, col, area, Rh = self.nonlinear
        o = self.orifice
        K, alpha = bdf.K, bdf.alpha
        gain = Rh * area / (o.low_speed_rate * float(o.control(stroke_rate)))
        u = bdf.u[1].copy()
        for _ in range(50):
            q = alpha * u[col] + beta1[col]
            phi = gain * o.passive_force(q / area)
            dphi = gain * o.passive_slope(q / area) / area
            G = K @ u - rhs
            G[row] -= phi
            J = K.copy()
            J[row, col] -= alpha * dphi
            du = np.linalg.solve(J, -G)
            u += du
            if np.max(np.abs(du)) <= 1e-12 * max(np.max(np.abs(u)), 1e-300):
                return u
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
    b = BB[0][:, 0]
    for j, x in enumerate(xr):
        rhs, beta1, beta2 = bdf.prepare(b * x)
        U[j] = bdf.K_inv @ rhs
        _, acc[j] = bdf.advance(U[j], beta1, beta2)
    return U, acc
