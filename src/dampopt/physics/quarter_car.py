"""Quarter-car frequency responses for an absorber given by its port matrix.

Two vehicles (thesis Table 3-2 parameters):

* ``grounded`` (Fig. 4-12, Eqs. 4.13–4.16, 4.30–4.31): the chassis is fixed,
  x1 = 0, and the absorber acts on the wheel as Z22:
  X2/Xr = k2r / (m2 s² + k12 + k2r + Z22).
* ``free``: the 2-DOF quarter car, body m1 on spring k12 and the absorber,
  wheel m2 on the tyre k2r:
      (m1 s² + k12 − Z11)·X1 − (k12 + Z12)·X2 = 0
      (Z21 − k12)·X1 + (m2 s² + k12 + k2r + Z22)·X2 = k2r·Xr

Metrics are transfers per unit road displacement Xr (accelerations in 1/s²).
"""

from __future__ import annotations

from typing import Mapping

from ..models.base import Ports
from ..models.cplx import C

VEHICLES = ("grounded", "free")

#: metric name → what it is, with units (per unit road input Xr)
METRICS: dict[str, str] = {
    "relative_position": "wheel–ground relative position |X2/Xr − 1| (-)",
    "absolute_position": "wheel absolute position |X2/Xr| (-)",
    "absolute_acceleration": "wheel absolute acceleration |s²X2/Xr| (1/s²)",
    "body_acceleration": "body acceleration |s²X1/Xr| (1/s²)",
}


def metrics_available(vehicle: str) -> tuple[str, ...]:
    """The metrics a vehicle defines (a grounded chassis has no body motion)."""
    names = tuple(METRICS)
    return names if vehicle == "free" else names[:-1]


def responses(vehicle: str, ports: Ports, p: Mapping, s: C, spring_in_ports: bool = False,
              travel_per: str = "stroke") -> dict:
    """Complex metric transfers, plus ``travel`` (a tuple, one per travel
    output) when the model has a decoupler: X_L per unit compression
    (``travel_per="stroke"``) or per unit road input (``"road"``). ``spring_in_ports``: the ports already hold the spring k12
    (the external mount design), so it is not added again."""
    (Z11, Z12), (Z21, Z22) = ports.Z
    m1, m2, k2r = p["m1"], p["m2"], p["k2r"]
    k12 = 0.0 if spring_in_ports else p["k12"]
    s2 = s * s
    if vehicle == "grounded":  # x1 = 0 (no X1 below)
        X2 = k2r / (s2 * m2 + (k12 + k2r) + Z22)
    elif vehicle == "free":
        a11, a12 = s2 * m1 + k12 - Z11, -(Z12 + k12)
        a21, a22 = Z21 - k12, s2 * m2 + (k12 + k2r) + Z22
        det = a11 * a22 - a12 * a21
        X1 = (-a12 * k2r) / det
        X2 = (a11 * k2r) / det
    else:
        raise ValueError(f"unknown vehicle {vehicle!r}")
    out = {
        "relative_position": X2 - 1.0,
        "absolute_position": X2,
        "absolute_acceleration": s2 * X2,
    }
    if vehicle == "free":
        out["body_acceleration"] = s2 * X1
    travel = []
    for T1, T2 in ports.travels():
        if vehicle == "grounded":  # X1 = 0: the stroke is X2 itself
            travel.append(T2 * X2 if travel_per == "road" else T2)
        else:
            XL = T1 * X1 + T2 * X2
            travel.append(XL if travel_per == "road" else XL / (X2 - X1))
    if travel:
        out["travel"] = tuple(travel)
    return out
