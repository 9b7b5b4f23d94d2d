"""Named physical parameters with units, defaults and validity.

The quarter-car vehicle of thesis Table 3-2 is shared by every study; each
model adds its own absorber parameters. A study sees one flat namespace.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(kw_only=True, frozen=True)
class Parameter:
    """One model parameter.

    ``sign`` is the physical validity of a value: ``"positive"`` (> 0, e.g.
    masses of the vehicle, stiffnesses, areas), ``"nonnegative"`` (≥ 0, e.g.
    a decoupler mass that may vanish) or ``"any"``.
    """

    name: str
    unit: str
    default: float
    description: str
    sign: str = "positive"

    def check(self, value: float) -> str | None:
        """Return why ``value`` is physically invalid, or None."""
        if self.sign == "positive" and not value > 0:
            return f"must be > 0 {self.unit} (got {value:g})"
        if self.sign == "nonnegative" and not value >= 0:
            return f"must be >= 0 {self.unit} (got {value:g})"
        return None


#: Quarter car and baseline shock, thesis Table 3-2.
VEHICLE: tuple[Parameter, ...] = (
    Parameter(name="m1", unit="kg", default=300.0, description="sprung (body) mass"),
    Parameter(name="m2", unit="kg", default=30.0, description="unsprung (wheel) mass"),
    Parameter(name="k12", unit="N/m", default=35_000.0, description="suspension spring stiffness"),
    Parameter(name="b12", unit="N·s/m", default=500.0, description="baseline damping rate; every model's quasi-static damping"),
    Parameter(name="k2r", unit="N/m", default=190_000.0, description="tyre stiffness"),
)
