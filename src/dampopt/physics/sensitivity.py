"""Parameter sensitivity (thesis Section 2.5, Eqs. 2.3–2.5; Section 5.3.2).

For each tuned parameter α_i the percent change of a response J per 1 %
change of α_i, δJ = U_i·(α_i/J)·1 % with U_i = ∂J/∂α_i (Eq. 2.5), i.e. the
elasticity ∂ln J/∂ln α_i, over frequency, for

* F: the dynamic stiffness |D(jω)| (D = Z22, the force on the wheel side),
* F/s: the dynamic damping |D(jω)|/ω,
* XL: the decoupler travel |X_L/δ| (every travel output of the model).

Derivatives are exact (CasADi AD through the whole chain), and derived
quantities are re-derived from the perturbed parameters: Rh (or br) follows
the quasi-static damping rule at every parameter value, so a 1 % change of Ap
also moves Rh. Since ω does not depend on α, F and F/s have the same
elasticities; both are reported because the thesis plots both (Figs. 5-5, 5-6).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..study import StudySpec
from .response import ResponseFunction

QUANTITIES = ("F", "F/s", "XL")


@dataclass
class Sensitivity:
    freqs_hz: np.ndarray
    names: list[str]
    #: quantity → array (parameters × frequencies) of % change per 1 % change
    values: dict[str, np.ndarray]

    def summary(self) -> dict[str, dict[str, dict[str, float]]]:
        """quantity → parameter → {min, max} over frequency (Figs. 5-5 to 5-7)."""
        return {q: {n: {"min": float(v[i].min()), "max": float(v[i].max())} for i, n in enumerate(self.names)}
                for q, v in self.values.items()}


class SensitivityFunctions:
    """Elasticities as CasADi functions of (tuned values, ω), built once."""

    def __init__(self, study: StudySpec):
        self.study = study
        self.names = [t.name for t in study.tuned]
        # Rh (and the coil spring) re-derived from the perturbed parameters
        self.response = ResponseFunction(study.model, study.values, "grounded", self.names, study.resolved)
        x, w, ports = self.response.x, self.response.w, self.response.ports
        outs = [ports.Z[1][1].abs2()] + [T2.abs2() for _, T2 in ports.travels()]
        # elasticity of |y| = x·∂|y|²/∂x / (2|y|²)
        el = [ca.jacobian(y, x).T * x / (2 * y) for y in outs]
        self.n_travel = len(outs) - 1
        self.function = ca.Function("elasticity", [x, w], [ca.horzcat(*el)])

    def evaluate(self, x: np.ndarray, freqs_hz: np.ndarray) -> Sensitivity:
        omega = 2 * np.pi * np.asarray(freqs_hz, dtype=float).reshape(1, -1)
        n = len(self.names)
        E = np.array(self.function.map(omega.shape[1])(x, omega))  # n × (k·N), k = 1 + travels
        E = E.reshape(n, omega.shape[1], 1 + self.n_travel)  # % change per 1 % change
        values = {"F": E[:, :, 0], "F/s": E[:, :, 0].copy()}
        if self.n_travel:
            # with several decouplers, the one that moves most at each frequency
            worst = np.argmax(self.magnitudes(x, freqs_hz)[1:], axis=0)
            values["XL"] = np.take_along_axis(E[:, :, 1:], worst[None, :, None], axis=2)[:, :, 0]
        return Sensitivity(np.asarray(freqs_hz), self.names, values)

    def magnitudes(self, x: np.ndarray, freqs_hz: np.ndarray) -> np.ndarray:
        """|D| and each |X_L/δ| (rows) over the frequencies, from ``response``."""
        r = self.response(x, freqs_hz)
        return np.abs(np.vstack([r.stiffness[None], r.T[1::2]]))
