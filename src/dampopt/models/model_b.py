"""Model B: vertical decoupler below the piston, gas spring above it (thesis
Section 4.5, Fig. 4-29, root equations 4.20-4.24 as decoded in the
model-facts note).

The decoupler plate (area AL, mass mL) moves along the absorber axis, so its
inertia loads the cylinder and F1 ≠ F2; studies use F2, the force on the
cylinder (wheel side), as the thesis does (Section 4.5.4).

Two variants:

* ``published``: the equations as printed. They contain two errors: the
  orifice flow Q_h = −v_T runs from low to high pressure (a negative
  resistance), and the decoupler-chamber compliance C_L·Ṗ_L = Q_L follows the
  decoupler's absolute motion. The absorber then delivers power below ~3 Hz;
  every result made with it reports ``passive: false``. Rh = b12/(Ap − Ar)², as
  in the thesis (the quasi-static rule cannot hold: its low-frequency damping
  is negative).
* ``corrected`` (default): Q_h = +v_T and C_L·Ṗ_L = Q_L + AL·ẋ2 (compliance
  driven by the motion relative to the cylinder); passive; Rh by the
  quasi-static damping rule like every other model.
"""

from __future__ import annotations

from typing import Mapping

import casadi as ca

from .base import Model
from .parameters import Parameter


class ModelB(Model):
    name = "modelB"
    title = "Model B: vertical decoupler"
    source = "thesis Section 4.5, Eqs. 4.20-4.24, Table 4-6"
    variants = ("corrected", "published")
    harshness_by_default = True
    decoupler_layout = "vertical"
    # defaults: the thesis optimum of Table 4-6
    parameters = (
        Parameter(name="AL", unit="m^2", default=0.0018211, description="effective area of the decoupler plate"),
        Parameter(name="Ap", unit="m^2", default=0.0025799, description="cross-sectional area of the main piston"),
        Parameter(name="Ar", unit="m^2", default=0.0000200, description="cross-sectional area of the piston rod"),
        Parameter(name="CL", unit="m^5/N", default=0.0057348, description="compliance of the decoupler chamber"),
        Parameter(name="kT", unit="N/m", default=5011.6, description="effective stiffness of the gas above the dividing piston"),
        Parameter(name="mL", unit="kg", default=0.5, description="effective total mass of the decoupler (fluid + steel)",
                  sign="nonnegative"),
        Parameter(name="RL", unit="N·s/m^5", default=3.9990e7, description="effective resistance of the decoupler"),
        Parameter(name="rho", unit="kg/m^3", default=1000.0, description="fluid density (a fixed property, for sizing)"),
    )
    normalised = Parameter(name="Rh", unit="N·s/m^5", default=0.0, description="orifice resistance: quasi-static damping = b12 "
                           "(corrected); b12/(Ap−Ar)^2 (published)", sign="nonnegative")
    travel_outputs = ("XL",)

    def equations(self, p: Mapping[str, ca.SX], s: ca.SX):
        """Eqs. 4.20-4.24 in displacements (v = s·volume, Q_L = AL·s·x_L).

        Unknowns: xT (dividing piston, absolute, up), xL (decoupler, absolute,
        positive down), PT, PB, PL. The travel output is xL for the published
        variant (what the thesis constrains, |XL/X2| ≈ 1 at low frequency) and
        the decoupler's motion relative to the cylinder, xL + x2, for the
        corrected one (what its cage limits).
        """
        AL, Ap, Ar, CL, kT, mL, RL, Rh = (p[k] for k in ("AL", "Ap", "Ar", "CL", "kT", "mL", "RL", "Rh"))
        u = {k: ca.SX.sym(k) for k in ("xT", "xL", "PT", "PB", "PL")}
        xT, xL, PT, PB, PL = u.values()
        x1, x2 = self.x1, self.x2
        IL = mL / AL**2
        published = self.variant == "published"
        VT = (Ap - Ar) * (xT - x1)            # v_T = s·VT
        VB = Ap * (x1 - x2) + AL * (xL + x2)  # v_B = s·VB
        Vh = -VT if published else VT         # Q_h = s·Vh: the sign error of Eq. 4.24
        VL = AL * xL if published else AL * (xL + x2)  # what C_L·P_L stores (Eq. 4.22)
        residuals = [
            VT + VB,                                            # v_T + v_B = 0 (4.23)
            PT * (Ap - Ar) - kT * (xT - x2),                    # gas spring above (4.24)
            PB - PT - Rh * s * Vh,                              # orifice (4.24)
            PB - PL - IL * AL * s**2 * xL - RL * AL * s * (xL + x2),  # decoupler (4.22)
            CL * PL - VL,                                       # compliance (4.22)
        ]
        F1 = PB * Ap - PT * (Ap - Ar)                           # (4.20)
        F2 = ((PB - PL) * (Ap - AL) + PL * Ap + AL * RL * AL * s * (xL + x2)
              - kT * (xT - x2))                                 # (4.21)
        travel = xL if published else xL + x2
        return residuals, u, {"F1": F1, "F2": F2, "XL": travel}

    def normalise(self, p: Mapping[str, ca.SX | float]) -> dict[str, ca.SX | float]:
        if self.variant == "published":
            return {**p, "Rh": p["b12"] / (p["Ap"] - p["Ar"]) ** 2}
        return super().normalise(p)

    def validity(self, p: Mapping[str, ca.SX]) -> dict[str, ca.SX]:
        return {"Rh >= 0": p["Rh"] * (p["Ap"] - p["Ar"]) ** 2 / p["b12"],
                "Ar < Ap": (p["Ap"] - p["Ar"]) / p["Ap"],
                "AL < Ap": (p["Ap"] - p["AL"]) / p["Ap"]}
