"""Model A: radial decoupler below the piston (thesis Section 4.4, Fig. 4-4).

Monotube absorber: the piston (area Ap, rod area Ar, orifice resistance Rh)
separates the top and bottom chambers; a massless dividing piston on a gas
spring kB closes the bottom chamber; a radial decoupler band (area AL, mass
mL, resistance RL, chamber compliance CL) opens off the bottom chamber. The
decoupler moves radially, so the cylinder's acceleration does not load it and
F1 = F2.
"""

from __future__ import annotations

from typing import Mapping

import casadi as ca

from ..cplx import C
from ..parameters import Parameter
from .base import Model, Ports


class ModelA(Model):
    name = "modelA"
    title = "Model A: radial decoupler"
    source = "thesis Section 4.4, Eqs. 4.1-4.5, Table 4-1"
    # defaults: the thesis optimum of Table 4-1
    parameters = (
        Parameter("AL", "m^2", 0.0015388, "effective cross-sectional area of the decoupler"),
        Parameter("Ap", "m^2", 0.0023939, "cross-sectional area of the main piston"),
        Parameter("Ar", "m^2", 0.0010000, "cross-sectional area of the piston rod"),
        Parameter("CL", "m^5/N", 0.0013102, "compliance of the decoupler chamber"),
        Parameter("kB", "N/m", 9882.7, "effective stiffness of the gas below the dividing piston"),
        Parameter("mL", "kg", 0.5, "effective total mass of the decoupler (fluid + steel)",
                  sign="nonnegative"),
        Parameter("RL", "N·s/m^5", 6_284_800.0, "effective resistance of the decoupler"),
        Parameter("rho", "kg/m^3", 1000.0, "fluid density (a fixed property, for sizing)"),
    )
    normalised = Parameter("Rh", "N·s/m^5", 0.0, "orifice resistance, fixed so that the "
                           "quasi-static damping equals b12", sign="nonnegative")
    travel_output = "XL"

    def equations(self, p: Mapping[str, ca.SX], s: ca.SX):
        """Eqs. 4.1-4.3 in volumes instead of flows (Q = s·V), relative to the cylinder.

        Unknowns: Vh (volume through the orifice into the top chamber), PT, PB,
        YB (dividing piston relative to the cylinder, up), VL (volume into the
        decoupler), PL (decoupler-chamber pressure), XL (decoupler, outward).
        """
        AL, Ap, Ar, CL, kB, mL, RL, Rh = (p[k] for k in ("AL", "Ap", "Ar", "CL", "kB", "mL", "RL", "Rh"))
        u = {k: ca.SX.sym(k) for k in ("Vh", "PT", "PB", "YB", "VL", "PL", "XL")}
        Vh, PT, PB, YB, VL, PL, XL = u.values()
        d = self.x2 - self.x1  # compression
        IL = mL / AL**2
        residuals = [
            Vh - (Ap - Ar) * d,                 # top chamber volume, V_T = (Ap − Ar)(x2 − x1)
            PB - PT - Rh * s * Vh,              # orifice, PB − PT = Rh·Qh
            Vh + VL - Ap * d - Ap * YB,         # bottom chamber continuity
            Ap * PB + kB * YB,                  # massless dividing piston on the gas spring
            PB - PL - (IL * s**2 + RL * s) * VL,  # decoupler inertia and resistance
            CL * PL - VL,                       # decoupler compliance
            VL - AL * XL,                       # decoupler displacement
        ]
        force = Ap * PB - (Ap - Ar) * PT        # on the piston, up = on the cylinder, down
        return residuals, u, {"F1": force, "F2": force, "XL": XL}

    def closed_form(self, p: Mapping[str, ca.SX], s: C) -> Ports:
        """Eqs. 4.4-4.5 with D = −F12/δ:
        D = Rh(Ap−Ar)²s + Ar²kB·sZ/(Ap²sZ + kB), XL/δ = Ar·kB/(AL(Ap²sZ + kB)),
        sZ = (mL/AL²)s² + RL·s + 1/CL."""
        AL, Ap, Ar, CL, kB, mL, RL, Rh = (p[k] for k in ("AL", "Ap", "Ar", "CL", "kB", "mL", "RL", "Rh"))
        sZ = s * s * (mL / AL**2) + s * RL + 1.0 / CL
        den = sZ * Ap**2 + kB
        D = s * (Rh * (Ap - Ar) ** 2) + sZ * (Ar**2 * kB) / den
        return Ports.one_port(D, (Ar * kB / AL) / den)

    def validity(self, p: Mapping[str, ca.SX]) -> dict[str, ca.SX]:
        # Rh ≥ 0: the decoupler branch alone must not exceed the baseline damping
        return {"Rh >= 0": p["Rh"] * (p["Ap"] - p["Ar"]) ** 2 / p["b12"],
                "Ar < Ap": (p["Ap"] - p["Ar"]) / p["Ap"]}
