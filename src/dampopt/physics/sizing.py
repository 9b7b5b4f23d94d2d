"""Physical sizing of a design (thesis Sections 4.4.8 and 4.5.8).

* Inner bore diameter from the piston area Ap, rod diameter from Ar.
* Radial decoupler band (Models A, C–I): Eqs. 4.18–4.19. Eq. 4.18 is printed
  as circumference = (inner diameter + gap)·π, but a band resting a radial
  gap outside the bore has diameter bore + 2·gap, and only that reproduces
  the thesis' own figures (0.236 m and 0.00651 m at 10 mm, 0.205 m and
  0.00751 m at 5 mm); dampopt uses the geometric form. Height = AL/circumference.
* Vertical decoupler plate (Model B): a disc of area AL; the steel thickness
  that gives mass mL (an upper bound: mL also holds the entrained fluid).
"""

from __future__ import annotations

import math
from typing import Mapping

STEEL_DENSITY = 7850.0  # kg/m^3 (7.85 g/cm^3, Section 4.5.8)
GAPS_M = (0.005, 0.010)  # the two rest gaps of Section 4.4.8


def diameter(area: float) -> float:
    return math.sqrt(4.0 * area / math.pi)


def _band(area: float, bore: float, gaps_m: tuple[float, ...]) -> list[dict]:
    """Eqs. 4.18-4.19 in geometric form: circumference π(bore + 2·gap), height area/circumference."""
    return [{"gap_m": g, "circumference_m": math.pi * (bore + 2 * g),
             "height_m": area / (math.pi * (bore + 2 * g))} for g in gaps_m]


def sizing(values: Mapping[str, float], layout: str | None, gaps_m: tuple[float, ...] = GAPS_M,
           steel_density: float = STEEL_DENSITY) -> dict | None:
    """Dimensions (m) for a design; ``layout`` is "radial", "vertical" or None."""
    if "Ap" not in values or "Ar" not in values or layout is None:
        return None
    bore = diameter(values["Ap"])
    out: dict = {"bore_diameter_m": bore, "rod_diameter_m": diameter(values["Ar"])}
    if layout == "radial":
        out["decoupler_band"] = _band(values["AL"], bore, gaps_m)
        if "AL2" in values:  # Model H's second band, at the same gaps
            out["decoupler_band_2"] = _band(values["AL2"], bore, gaps_m)
    elif layout == "vertical":
        out["decoupler_plate"] = {"diameter_m": diameter(values["AL"]),
                                  "steel_thickness_m": values["mL"] / (steel_density * values["AL"]),
                                  "steel_density_kg_m3": steel_density}
    return out
