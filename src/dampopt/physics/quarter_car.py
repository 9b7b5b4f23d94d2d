"""The quarter car around an absorber: one definition for both domains.

Two vehicles (thesis Table 3-2 parameters):

* ``grounded`` (Fig. 4-12, Eqs. 4.13–4.16, 4.30–4.31): the chassis is fixed,
  x1 = 0, and the absorber acts on the wheel as Z22:
  X2/Xr = k2r / (m2 s² + k12 + k2r + Z22).
* ``free``: the 2-DOF quarter car, body m1 on spring k12 and the absorber,
  wheel m2 on the tyre k2r:
      (m1 s² + k12 − Z11)·X1 − (k12 + Z12)·X2 = 0
      (Z21 − k12)·X1 + (m2 s² + k12 + k2r + Z22)·X2 = k2r·Xr

Both are ``(M s² + K)·X − S·F = r·Xr`` with the absorber's port forces
F = (F1, F2) entering the body row as +F1 and the wheel row as −F2
(``QuarterCar``). The frequency responses (``responses``, with F = Z·X) and
the time-domain descriptor system (``timedomain.quarter_car_matrices``,
with F from the root equations) are built from that one statement.

Metrics are transfers per unit road displacement Xr (accelerations in 1/s²).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

from ..models.base import Ports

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


@dataclass(kw_only=True, frozen=True)
class QuarterCar:
    """``(M s² + K)·X − S·F = r·Xr`` in X = (x1, x2), F = (F1, F2) the
    absorber's port forces: body and wheel masses m1, m2 (kg), the coil
    spring k12 and the tyre k2r (N/m), so M = diag(m1, m2),
    K = [[k12, −k12], [−k12, k12 + k2r]], S = diag(1, −1), r = (0, k2r).
    The coil spring is 0 here when the absorber's ports hold it."""

    m1: Any
    m2: Any
    k12: Any
    k2r: Any

    @staticmethod
    def of(p: Mapping[str, Any], spring_in_ports: bool = False) -> "QuarterCar":
        return QuarterCar(m1=p["m1"], m2=p["m2"], k12=0.0 if spring_in_ports else p["k12"], k2r=p["k2r"])

    @property
    def M(self) -> tuple[tuple[Any, Any], tuple[Any, Any]]:
        return (self.m1, 0.0), (0.0, self.m2)

    @property
    def K(self) -> tuple[tuple[Any, Any], tuple[Any, Any]]:
        return (self.k12, -self.k12), (-self.k12, self.k12 + self.k2r)

    @property
    def S(self) -> tuple[float, float]:
        """The signs the port forces enter the body and wheel rows with."""
        return 1.0, -1.0

    @property
    def r(self) -> tuple[Any, Any]:
        return 0.0, self.k2r


@dataclass(kw_only=True, frozen=True)
class VehicleResponse:
    """Complex transfers per unit road input Xr (in the type of s: ``cplx.C``
    for s = jω, ``rational.Rational`` for fractions in s)."""

    #: body X1/Xr (0 on the grounded vehicle)
    X1: Any
    #: wheel X2/Xr
    X2: Any
    #: metric name → its complex transfer (``METRICS``)
    metrics: dict[str, Any]
    #: per travel output X_L per unit compression or per unit road input
    travel: tuple[Any, ...]


def responses(vehicle: str, ports: Ports, p: Mapping, s: Any, spring_in_ports: bool = False,
              travel_per: str = "stroke") -> VehicleResponse:
    """The vehicle's responses with the absorber given by its ports (F = Z·X).
    ``travel_per``: X_L per unit compression (``"stroke"``) or per unit road
    input (``"road"``). ``spring_in_ports``: the ports already hold the spring
    k12 (the external mount design), so it is not added again."""
    if vehicle not in VEHICLES:
        raise ValueError(f"unknown vehicle {vehicle!r}")
    car = QuarterCar.of(p, spring_in_ports)
    (Z11, Z12), (Z21, Z22) = ports.Z
    s2 = s * s
    # the rows of (M s² + K)·X − S·Z·X = r·Xr, each entry written in the form
    # the committed results were computed with: the NLP's exact Hessian
    # follows the expression graph, and another arrangement of the same sums
    # moved the road study's optimum by 7.5e-8 (relative)
    a22 = s2 * car.m2 + (car.k12 + car.k2r) + Z22
    if vehicle == "grounded":  # x1 = 0: the wheel row alone
        X1, X2 = 0.0, car.k2r / a22
    else:
        a11, a12, a21 = s2 * car.m1 + car.k12 - Z11, -(Z12 + car.k12), Z21 - car.k12
        det = a11 * a22 - a12 * a21
        X1 = (-a12 * car.k2r) / det
        X2 = (a11 * car.k2r) / det
    metrics = {"relative_position": X2 - 1.0, "absolute_position": X2, "absolute_acceleration": s2 * X2}
    if vehicle == "free":
        metrics["body_acceleration"] = s2 * X1
    travel = []
    for T1, T2 in ports.travels():
        if vehicle == "grounded":  # X1 = 0: the stroke is X2 itself
            travel.append(T2 * X2 if travel_per == "road" else T2)
        else:
            XL = T1 * X1 + T2 * X2
            travel.append(XL if travel_per == "road" else XL / (X2 - X1))
    return VehicleResponse(X1=X1, X2=X2, metrics=metrics, travel=tuple(travel))
