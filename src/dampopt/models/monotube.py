"""Monotube absorbers assembled from Model A's elements (thesis Sections 4.2,
4.4, 4.6): the embodiments A and C–I differ only in which elements they have
and where, so one assembly writes all their root equations.

Elements (volumes relative to the cylinder, Q = s·V):

* piston (area Ap, rod Ar) with orifice Rh: PB − PT = Rh·s·Vh, where Vh is
  the volume through the orifice into the top chamber;
* top chamber: (Ap − Ar)(δ + YT) = Vh − Σ_top V_in, with δ = x2 − x1 and YT
  the upper dividing piston (0 without an upper gas spring);
* bottom chamber: Ap(δ + YB) = Vh + Σ_bottom V_in, with YB the lower
  dividing piston (0 without a lower gas spring: the rod volume then goes to
  the decoupler compliance alone);
* lower gas spring kB under a dividing piston of mass mB (0 = massless):
  Ap·PB + kB·YB + mB·s²·(x2 + YB) = 0;
* upper gas spring kT above an annular dividing piston: PT(Ap − Ar) = kT·YT;
* radial decoupler on a chamber at pressure Pc (area AL, mass mL, resistance
  RL, compliance CL, optional leakage Rk in parallel with its fluid parcel):
  Pc − PL = (mL/AL²·s² + RL·s)·VL,  Pc − PL = Rk·s·(V_in − VL),
  CL·PL = V_in,  VL = AL·XL, where V_in is the volume the chamber takes in
  (V_in = VL without leakage).

Forces: on the piston F1 = Ap·PB − (Ap − Ar)·PT (up); on the cylinder
F2 = (−kB·YB with a lower gas spring, else Ap·PB) − (Ap − Ar)·PT (down). The
bands move radially, so only a dividing-piston mass makes F1 ≠ F2.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Mapping

import casadi as ca

from .base import Model, Ports
from .cplx import C
from .parameters import Parameter


@dataclass(kw_only=True, frozen=True)
class Decoupler:
    """A radial decoupler: its parameter names and the chamber it opens off."""

    chamber: str  # "bottom" | "top"
    AL: str = "AL"
    mL: str = "mL"
    RL: str = "RL"
    CL: str = "CL"
    Rk: str | None = None  # leakage resistance, if any


@dataclass(kw_only=True, frozen=True)
class Layout:
    lower_gas: bool = True
    dividing_mass: bool = False
    upper_gas: bool = False
    decouplers: tuple[Decoupler, ...] = (Decoupler(chamber="bottom"),)


def monotube_equations(layout: Layout, p: Mapping[str, ca.SX], s: ca.SX, x1: ca.SX, x2: ca.SX):
    """Root equations, unknowns and outputs of a monotube layout (see module doc)."""
    Ap, Ar, Rh = p["Ap"], p["Ar"], p["Rh"]
    u: dict[str, ca.SX] = {k: ca.SX.sym(k) for k in ("Vh", "PT", "PB")}
    Vh, PT, PB = u["Vh"], u["PT"], u["PB"]
    d = x2 - x1
    YB: ca.SX | float = 0.0
    YT: ca.SX | float = 0.0
    residuals = [PB - PT - Rh * s * Vh]
    if layout.lower_gas:
        YB = u.setdefault("YB", ca.SX.sym("YB"))
        mB = p["mB"] if layout.dividing_mass else 0.0
        residuals.append(Ap * PB + p["kB"] * YB + mB * s**2 * (x2 + YB))
    if layout.upper_gas:
        YT = u.setdefault("YT", ca.SX.sym("YT"))
        residuals.append(PT * (Ap - Ar) - p["kT"] * YT)
    intake: dict[str, ca.SX | float] = {"top": 0.0, "bottom": 0.0}
    for i, dec in enumerate(layout.decouplers, start=1):
        tag = "" if i == 1 else str(i)
        VL, PL, XL = (u.setdefault(f"{k}{tag}", ca.SX.sym(f"{k}{tag}")) for k in ("VL", "PL", "XL"))
        Pc = PB if dec.chamber == "bottom" else PT
        AL, mL, RL, CL = p[dec.AL], p[dec.mL], p[dec.RL], p[dec.CL]
        IL = mL / AL**2
        residuals.append(VL - AL * XL)
        if dec.Rk is None:
            residuals += [Pc - PL - (IL * s**2 + RL * s) * VL, CL * PL - VL]
            intake[dec.chamber] = intake[dec.chamber] + VL
        else:
            # Vc: volume into the decoupler chamber, VL through the parcel and
            # Vc − VL through the leak. The parcel law minus the leak law,
            # divided by s, fixes the static split of the two parallel paths
            # (by their resistances), which keeps A(0) regular.
            Rk = p[dec.Rk]
            Vc = u.setdefault(f"Vc{tag}", ca.SX.sym(f"Vc{tag}"))
            residuals += [Pc - PL - Rk * s * (Vc - VL), (IL * s + RL + Rk) * VL - Rk * Vc, CL * PL - Vc]
            intake[dec.chamber] = intake[dec.chamber] + Vc
    residuals += [(Ap - Ar) * (d + YT) - Vh + intake["top"],     # top chamber
                  Ap * (d + YB) - Vh - intake["bottom"]]         # bottom chamber
    F1 = Ap * PB - (Ap - Ar) * PT
    F2 = (-p["kB"] * YB if layout.lower_gas else Ap * PB) - (Ap - Ar) * PT
    travels = {k: u[k] for k in u if k.startswith("XL")}  # every decoupler's travel
    return residuals, u, {"F1": F1, "F2": F2, **travels}


#: Model A's parameters (defaults: the Table 4-1 optimum), shared by C–I
TABLE_4_1 = (
    Parameter(name="AL", unit="m^2", default=0.0015388, description="effective cross-sectional area of the decoupler"),
    Parameter(name="Ap", unit="m^2", default=0.0023939, description="cross-sectional area of the main piston"),
    Parameter(name="Ar", unit="m^2", default=0.0010000, description="cross-sectional area of the piston rod"),
    Parameter(name="CL", unit="m^5/N", default=0.0013102, description="compliance of the decoupler chamber"),
    Parameter(name="kB", unit="N/m", default=9882.7, description="effective stiffness of the gas below the dividing piston"),
    Parameter(name="mL", unit="kg", default=0.5, description="effective total mass of the decoupler (fluid + steel)", sign="nonnegative"),
    Parameter(name="RL", unit="N·s/m^5", default=6_284_800.0, description="effective resistance of the decoupler"),
    Parameter(name="rho", unit="kg/m^3", default=1000.0, description="fluid density (a fixed property, for sizing)"),
)
RH = Parameter(name="Rh", unit="N·s/m^5", default=0.0, description="orifice resistance, fixed so that the quasi-static damping "
               "equals b12", sign="nonnegative")


class Monotube(Model):
    """A model given by a monotube layout; subclasses set ``layout`` and parameters."""

    layout: ClassVar[Layout]
    decoupler_layout = "radial"
    #: residual row and unknown of the orifice term Rh·s·Vh, for nonlinear orifices
    orifice_term = (0, "Vh")
    normalised = RH
    travel_outputs: ClassVar[tuple[str, ...]] = ("XL",)  # two in Model H

    def equations(self, p: Mapping[str, ca.SX], s: ca.SX):
        return monotube_equations(self.layout, p, s, self.x1, self.x2)

    def validity(self, p: Mapping[str, ca.SX]) -> dict[str, ca.SX]:
        # Rh ≥ 0: the other paths alone must not exceed the baseline damping
        return {"Rh >= 0": p["Rh"] * (p["Ap"] - p["Ar"]) ** 2 / p["b12"],
                "Ar < Ap": (p["Ap"] - p["Ar"]) / p["Ap"]}


def _without(params: tuple[Parameter, ...], *names: str) -> tuple[Parameter, ...]:
    return tuple(q for q in params if q.name not in names)


class ModelA(Monotube):
    """Model A: radial decoupler and dividing piston, both below the piston."""

    name = "modelA"
    title = "Model A: radial decoupler"
    source = "thesis Section 4.4, Eqs. 4.1-4.5, Table 4-1"
    parameters = TABLE_4_1
    layout = Layout()

    def closed_form(self, p: Mapping[str, ca.SX], s: C) -> Ports:
        """Eqs. 4.4-4.5 with D = −F12/δ:
        D = Rh(Ap−Ar)²s + Ar²kB·sZ/(Ap²sZ + kB), XL/δ = Ar·kB/(AL(Ap²sZ + kB)),
        sZ = (mL/AL²)s² + RL·s + 1/CL."""
        AL, Ap, Ar, CL, kB, mL, RL, Rh = (p[k] for k in ("AL", "Ap", "Ar", "CL", "kB", "mL", "RL", "Rh"))
        sZ = s * s * (mL / AL**2) + s * RL + 1.0 / CL
        den = sZ * Ap**2 + kB
        D = s * (Rh * (Ap - Ar) ** 2) + sZ * (Ar**2 * kB) / den
        return Ports.one_port(D, (Ar * kB / AL) / den)


class ModelC(Monotube):
    name = "modelC"
    title = "Model C: no gas spring"
    source = "thesis Section 4.2, Fig. 4-3 c) (derived from Model A's elements)"
    parameters = _without(TABLE_4_1, "kB")
    layout = Layout(lower_gas=False)


class ModelD(Monotube):
    name = "modelD"
    title = "Model D: decoupler leakage"
    source = "thesis Section 4.2, Fig. 4-3 d) (derived from Model A's elements)"
    parameters = TABLE_4_1 + (Parameter(name="Rk", unit="N·s/m^5", default=1.0e9, description="leakage resistance past the decoupler"),)
    layout = Layout(decouplers=(Decoupler(chamber="bottom", Rk="Rk"),))


class ModelE(Monotube):
    name = "modelE"
    title = "Model E: dividing piston mass"
    source = "thesis Sections 4.2, 4.6, Figs. 4-3 e), 4-43 (derived from Model A's elements)"
    parameters = TABLE_4_1 + (Parameter(name="mB", unit="kg", default=0.2, description="mass of the dividing piston", sign="nonnegative"),)
    layout = Layout(dividing_mass=True)


class ModelF(Monotube):
    name = "modelF"
    title = "Model F: upper decoupler"
    source = "thesis Sections 4.2, 4.6, Figs. 4-3 f), 4-44 (derived from Model A's elements)"
    parameters = TABLE_4_1
    layout = Layout(decouplers=(Decoupler(chamber="top"),))


class ModelG(Monotube):
    name = "modelG"
    title = "Model G: upper gas spring"
    source = "thesis Section 4.2, Fig. 4-3 g) (Model A's decoupler, Model B's upper gas spring)"
    parameters = _without(TABLE_4_1, "kB") + (
        Parameter(name="kT", unit="N/m", default=5011.6, description="effective stiffness of the gas above the dividing piston"),)
    layout = Layout(lower_gas=False, upper_gas=True)


class ModelH(Monotube):
    name = "modelH"
    title = "Model H: two decouplers"
    source = "thesis Sections 4.2, 4.6, 5.2, Figs. 4-3 h), 4-45 (derived from Model A's elements)"
    parameters = TABLE_4_1 + (
        Parameter(name="AL2", unit="m^2", default=0.0015388, description="area of the second decoupler"),
        Parameter(name="CL2", unit="m^5/N", default=0.0013102, description="compliance of the second decoupler chamber"),
        Parameter(name="mL2", unit="kg", default=0.25, description="mass of the second decoupler", sign="nonnegative"),
        Parameter(name="RL2", unit="N·s/m^5", default=6_284_800.0, description="resistance of the second decoupler"),
    )
    layout = Layout(decouplers=(Decoupler(chamber="bottom"), Decoupler(chamber="bottom", AL="AL2", mL="mL2", RL="RL2", CL="CL2")))
    travel_outputs = ("XL", "XL2")


class ModelI(Monotube):
    name = "modelI"
    title = "Model I: two gas springs"
    source = "thesis Sections 4.2, 4.6, Figs. 4-3 i), 4-46 (Model A plus Model B's upper gas spring)"
    parameters = TABLE_4_1 + (
        Parameter(name="kT", unit="N/m", default=5011.6, description="effective stiffness of the gas above the upper dividing piston"),)
    layout = Layout(upper_gas=True)
