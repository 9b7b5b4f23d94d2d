"""Nonlinear and semi-active orifices (thesis Eq. 2.2, Sections 5.1, 5.3.3).

A real damper's force–velocity curve has four zones: low- and high-speed
rates, each in compression and rebound, rebound about 2–3× compression
(Eq. 2.2, Fig. 2-7). With v the compression rate (positive in compression),
b1/b2 the low/high-speed rates, v' the changeover velocity and r the rebound
ratio:

    F(v) = b1·h(v) − (b1 − b2)·h(v − v') − r·[b1·h(−v) − (b1 − b2)·h(−v − v')]

where h(x) = max(x, 0). The corners are rounded just enough for Newton's
method inside the implicit integrator: h(x) = (x + √(x² + ε²))/2, with ε the
``smoothing`` velocity (default 1 % of v'), which changes the force by at most
(slope change)·ε/2 at a corner, and the slopes by under 2 % once |v − corner|
exceeds about 4ε.

Model A's orifice gets "the same four damper rates as the baseline"
(Section 5.1): its pressure drop is the linear Rh·Q scaled by the same shape,
ΔP = Rh·(Ap − Ar)·F(Q/(Ap − Ar))/b1, so that at low compression speeds it is the
linear orifice of the frequency-domain model. A semi-active valve (Section
5.3.3) opens with speed: the control signal u(v) = 1 + k·h(|v| − v_open) ≥ 1
divides the orifice force, so the damper is unchanged below the opening
velocity and softer above it (Figs. 5-8–5-10).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(kw_only=True, frozen=True)
class Orifice:
    """Four-zone damping law, optionally with a speed-opened valve."""

    low_speed_rate: float = 500.0      # b1, N·s/m (compression)
    high_speed_rate: float = 250.0     # b2, N·s/m (compression)
    changeover_velocity: float = 0.3   # v', m/s
    rebound_ratio: float = 2.5         # r: rebound rates = r × compression rates
    smoothing: float | None = None     # ε, m/s (default 1 % of v')
    opening_velocity: float | None = None  # v_open, m/s: semi-active when set
    opening_gain: float = 0.5          # k, 1/(m/s): control signal slope above v_open

    @property
    def eps(self) -> float:
        return self.smoothing if self.smoothing is not None else 0.01 * self.changeover_velocity

    def _h(self, x):
        return 0.5 * (x + np.sqrt(x * x + self.eps**2))

    def _dh(self, x):
        return 0.5 * (1.0 + x / np.sqrt(x * x + self.eps**2))

    def passive_force(self, v):
        """F(v) of Eq. 2.2 (compression positive), smoothed corners."""
        b1, b2, vc, r = self.low_speed_rate, self.high_speed_rate, self.changeover_velocity, self.rebound_ratio
        h = self._h
        return b1 * h(v) - (b1 - b2) * h(v - vc) - r * (b1 * h(-v) - (b1 - b2) * h(-v - vc))

    def passive_slope(self, v):
        b1, b2, vc, r = self.low_speed_rate, self.high_speed_rate, self.changeover_velocity, self.rebound_ratio
        dh = self._dh
        return b1 * dh(v) - (b1 - b2) * dh(v - vc) + r * (b1 * dh(-v) - (b1 - b2) * dh(-v - vc))

    def control(self, v):
        """Valve opening signal u(v) ≥ 1 (1 = the passive orifice)."""
        if self.opening_velocity is None:
            return np.ones_like(np.asarray(v, dtype=float))
        speed = np.sqrt(np.asarray(v, dtype=float) ** 2 + self.eps**2)
        return 1.0 + self.opening_gain * self._h(speed - self.opening_velocity)
