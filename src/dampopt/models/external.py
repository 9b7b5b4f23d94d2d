"""External hydraulic-mount design (thesis Chapter 3, Fig. 3-4, Eqs. 3.1-3.4).

A hydromount (decoupler model) in series with the suspension spring k12 and
the baseline shock b12: spring and shock act between the body (x1) and the
massless mount base (xb); the mount acts between the base and the wheel (x2)
through its rubber (kr, br), its upper chamber (k1 = Ap²/C1) and its
decoupler (mass md at xd, absolute; area ratio r = Ad/Ap; lower chamber
k2 = Ap²/C2; damping bd = Rd·Ad²). With y = x2 − xb and u = xd − xb:

    md·s²·xd = r·k1·y − r²(k1 + k2)·u − bd·s·u                      (3.3)
    0 = (k12 + b12 s)(x1 − xb) + (kr + k1 + br s)·y − r·k1·u − md s² xd   (3.4)

The ports hold the whole assembly, spring included, so the quarter car does
not add k12 again and harshness compares against k12 + b12·s. The decoupler
travel is taken against the road input, |Xd/Xr| (Figs. 3-7, 3-10).

Two variants:

* ``normalised`` (default): the rubber damping br is not set but fixed so that
  the assembly's quasi-static damping equals b12, like every internal model's
  Rh, so that no improvement is bought with extra low-frequency damping;
* ``published``: br = 100 000 kg/s as printed in Table 3-3, which reproduces
  Tables 3-5, 3-6 and 3-8 but gives the assembly about 4× the baseline's
  quasi-static damping.
"""

from __future__ import annotations

from typing import Mapping

import casadi as ca

from .base import Model
from .parameters import Parameter


class External(Model):
    name = "external"
    title = "External hydraulic mount (decoupler model)"
    source = "thesis Chapter 3, Eqs. 3.1-3.4, Tables 3-2 to 3-4"
    includes_spring = True
    travel_reference = "road"
    variants = ("normalised", "published")
    travel_outputs = ("xd",)
    # Table 3-3 values; C1 and md at the Table 3-4 optimum
    parameters: tuple[Parameter, ...] = (
        Parameter(name="Rd", unit="kg/(s·m^4)", default=1.17e7, description="resistance of fluid flow through the decoupler"),
        Parameter(name="C1", unit="m^5/N", default=5.0098e-10, description="compliance of the mount upper chamber"),
        Parameter(name="C2", unit="m^5/N", default=2.6e-9, description="compliance of the mount lower chamber"),
        Parameter(name="kr", unit="N/m", default=225_000.0, description="stiffness of the mount rubber"),
        Parameter(name="br", unit="kg/s", default=100_000.0, description="damping of the mount rubber (as printed in Table 3-3)"),
        Parameter(name="Ap", unit="m^2", default=0.0025, description="effective pumping area of the mount rubber"),
        Parameter(name="Ad", unit="m^2", default=0.00066, description="decoupler area"),
        Parameter(name="md", unit="kg", default=0.1264, description="effective mass of the decoupler"),
    )

    def __init__(self, variant: str | None = None):
        super().__init__(variant)
        if self.variant == "normalised":  # br becomes the normalised parameter
            self.parameters = tuple(q for q in External.parameters if q.name != "br")
            self.normalised = Parameter(name="br", unit="kg/s", default=0.0, description="damping of the mount rubber, fixed so that "
                                        "the quasi-static damping equals b12", sign="nonnegative")

    def equations(self, p: Mapping[str, ca.SX], s: ca.SX):
        Rd, C1, C2, kr, br, Ap, Ad, md = (p[k] for k in ("Rd", "C1", "C2", "kr", "br", "Ap", "Ad", "md"))
        k12, b12 = p["k12"], p["b12"]
        u_ = {k: ca.SX.sym(k) for k in ("xb", "xd")}
        xb, xd = u_.values()
        r, k1, k2, bd = Ad / Ap, Ap**2 / C1, Ap**2 / C2, Rd * Ad**2
        y, u = self.x2 - xb, xd - xb
        residuals = [
            md * s**2 * xd - (r * k1 * y - r**2 * (k1 + k2) * u - bd * s * u),                   # (3.3)
            (k12 + b12 * s) * (self.x1 - xb) + (kr + k1 + br * s) * y - r * k1 * u - md * s**2 * xd,  # (3.4)
        ]
        F1 = (k12 + b12 * s) * (xb - self.x1)       # on the body, up (3.1)
        F2 = (kr + k1 + br * s) * y - r * k1 * u    # on the wheel, down (3.2)
        return residuals, u_, {"F1": F1, "F2": F2, "xd": xd}

    def validity(self, p: Mapping[str, ca.SX]) -> dict[str, ca.SX]:
        return {"Ad < Ap": (p["Ap"] - p["Ad"]) / p["Ap"], "br >= 0": p["br"] / p["b12"]}
