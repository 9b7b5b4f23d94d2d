"""Re-evaluation of a design the way a reviewer would.

Every reported number comes from here: a dense grid (≥ 20× the optimiser's
points and ≥ 10 000 over the grid range) to find the peaks, constraints
re-checked on it, and two physical checks over wider bands:

* ``harshness``: max |D_modified(jω)| / |D_baseline(jω)| over the study's
  harshness band (30–150 Hz by default), with D = Z22, the dynamic stiffness
  the wheel sees (thesis Fig. 1-1); for a design whose ports include the
  spring k12 (the external mount), the baseline is k12 + b12·s;
* ``passive``: the absorber never delivers power over 0.01–1000 Hz
  (``passivity``), its worst frequency refined like every peak.

Every maximum (objective metrics over the band, travel, harshness) and the
passivity minimum are refined on the continuous frequency (``peaks``), and a
constraint holds only when that converged maximum is within
``FEASIBILITY_RTOL`` (1e-6, relative) of its limit.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..errors import NonFiniteDesign
from ..models.passivity import PASSIVITY_RTOL, passivity
from ..models.peaks import Peaks, refine
from ..physics.response import Response, magnitude
from .problem import Rows, StudyFunctions, band_grid, mean_weights, road_weights

MIN_DENSE_POINTS = 10_000
DENSE_FACTOR = 20
HARSHNESS_POINTS = 2001
PASSIVITY_BAND_HZ = (0.01, 1000.0)
PASSIVITY_POINTS = 4001
#: a constraint holds when its converged maximum is ≤ limit·(1 + FEASIBILITY_RTOL)
FEASIBILITY_RTOL = 1e-6
#: validity rows (≥ 0, each in its own O(1) scale) hold to ≥ −VALIDITY_ATOL
VALIDITY_ATOL = 1e-9


@dataclass(frozen=True)
class Violation:
    """A constraint that does not hold: its converged value, limit and where."""

    constraint: str
    value: float
    limit: float
    at_hz: float | None = None

    @property
    def excess(self) -> float:
        """Relative excess over the limit (absolute for limits of 0)."""
        return (self.value - self.limit) / abs(self.limit) if self.limit else self.limit - self.value

    def __str__(self) -> str:
        where = f" at {self.at_hz:.4g} Hz" if self.at_hz is not None else ""
        if self.limit == 0:
            return f"{self.constraint} {self.value:.3g} < 0{where}"
        return f"{self.constraint} {self.value:.7g} > {self.limit:.7g}{where} (+{100 * self.excess:.2g} %)"

    def to_dict(self) -> dict:
        return {"constraint": str(self.constraint), "value": self.value, "limit": self.limit, "at_hz": self.at_hz,
                "excess_relative": self.excess}


@dataclass
class Verification:
    freqs_hz: np.ndarray
    #: the design's and the baseline's responses on the dense grid
    modified: Response
    baseline: Response
    improvement_pct: dict[str, float]
    objective_value: float
    baseline_value: float
    travel_max: float | None
    travel_at_hz: float | None
    rod_area_ratio: float | None
    harshness: dict
    passive: dict
    derived: dict[str, float]
    validity: dict[str, float]
    violations: list[Violation] = field(default_factory=list)
    #: refined local maxima of the objective metric over its band and of every
    #: grid constraint (``problem.GRIDS``), what the exchange adds
    peaks: dict[Rows, Peaks] = field(default_factory=dict)

    @property
    def feasible(self) -> bool:
        return not self.violations


def dense_grid(fns: StudyFunctions, optimiser_points: int) -> np.ndarray:
    s = fns.study
    n = max(MIN_DENSE_POINTS, DENSE_FACTOR * optimiser_points)
    edges = (s.objective.band_hz,) + ((s.travel_range_hz,) if s.travel_range_hz else ())
    return band_grid(*s.grid_range_hz, n, edges)


def aggregate(values: np.ndarray, freqs_hz: np.ndarray, study) -> float:
    """The objective over band samples: peak |H| for max, the trapezoidal mean
    of |H|^power for sum, the RMS √∫|H|²G df on the study's ISO 8608 road."""
    obj = study.objective
    if obj.aggregate == "max":
        return float(np.max(values))
    if obj.aggregate == "road_rms":
        return float(np.sqrt(np.sum(road_weights(freqs_hz, study) * values**2)))
    return float(np.sum(mean_weights(freqs_hz) * values ** obj.power))


def _passive(fns: StudyFunctions, x: np.ndarray) -> dict:
    fp = np.geomspace(*PASSIVITY_BAND_HZ, PASSIVITY_POINTS)
    Z = fns.evaluate(x, fp).Z
    _, rel = passivity(Z, fp)
    worst = refine(lambda f: -passivity(fns.evaluate(x, f).Z, f)[1], fp, -rel)
    f_worst = worst.at_hz
    lam_worst = float(passivity(fns.evaluate(x, [f_worst]).Z, [f_worst])[0][0])
    damping = Z[1, 1].imag / (2 * np.pi * fp)  # what the wheel sees with the chassis grounded
    k = int(np.argmin(damping))
    return {"passive": bool(-worst.max >= -PASSIVITY_RTOL), "band_hz": list(PASSIVITY_BAND_HZ), "points": len(fp),
            "refined": True, "worst_hz": f_worst, "worst_eigenvalue_Ns_per_m": lam_worst,
            "worst_relative_eigenvalue": -worst.max, "tolerance_relative": PASSIVITY_RTOL,
            "min_grounded_damping_Ns_per_m": float(damping[k]), "min_grounded_damping_at_hz": float(fp[k])}


def verify(fns: StudyFunctions, x: np.ndarray, optimiser_points: int, physics: bool = True) -> Verification:
    """Every reported number of a design x (tuned values), with each band
    maximum refined on the continuous frequency (``peaks``). ``physics=False``
    skips what the exchange does not need: passivity and the peaks of the
    metrics other than the objective's."""
    study = fns.study
    base = fns.baseline
    f = dense_grid(fns, optimiser_points)
    mod, bas = fns.evaluate(x, f), fns.baseline_on(f)
    _finite(fns, x, mod.nonfinite())
    lo, hi = study.objective.band_hz
    band = (f >= lo) & (f <= hi)
    fb = f[band]

    def modified(metric: str) -> Callable[[np.ndarray], np.ndarray]:
        return lambda q: fns.evaluate(x, q).magnitude(metric)

    def baseline(metric: str) -> Callable[[np.ndarray], np.ndarray]:
        return lambda q: base([], q).magnitude(metric)

    metrics = fns.metrics if physics else (study.objective.metric,)
    peaks = {m: refine(modified(m), fb, mod.magnitude(m)[band]) for m in metrics}
    base_peaks = {m: refine(baseline(m), fb, bas.magnitude(m)[band]).max for m in metrics}
    improvement = {m: 100.0 * (1.0 - peaks[m].max / base_peaks[m]) for m in metrics}
    obj = study.objective
    if obj.aggregate == "max":
        value, base_value = peaks[obj.metric].max, base_peaks[obj.metric]
    else:
        value = aggregate(mod.magnitude(obj.metric)[band], fb, study)
        base_value = aggregate(bas.magnitude(obj.metric)[band], fb, study)
    out_peaks = {Rows.BAND: peaks[obj.metric]}

    violations: list[Violation] = []
    travel_max = travel_at = None
    if fns.has_travel:
        rng = study.travel_range_hz or study.grid_range_hz
        sel = (f >= rng[0]) & (f <= rng[1])
        tp = refine(lambda q: fns.evaluate(x, q).travel_max, f[sel], mod.travel_max[sel], study.travel_limit)
        travel_max, travel_at = tp.max, tp.at_hz
        out_peaks[Rows.TRAVEL] = tp
        if study.travel_limit is not None and travel_max > study.travel_limit * (1 + FEASIBILITY_RTOL):
            violations.append(Violation(Rows.TRAVEL, travel_max, study.travel_limit, travel_at))
    values = dict(study.values)
    values.update(dict(zip(fns.names, map(float, x))))
    rod = values["Ar"] / values["Ap"] if {"Ar", "Ap"} <= set(values) else None
    if study.rod_area_k is not None and rod is not None and rod > study.rod_area_k * (1 + FEASIBILITY_RTOL):
        violations.append(Violation("rod area ratio", rod, study.rod_area_k))
    derived, validity = fns.derived_values(x)
    violations += [Violation(name, v, 0.0) for name, v in validity.items() if not v >= -VALIDITY_ATOL]

    fh = np.geomspace(*study.harshness_band_hz, HARSHNESS_POINTS)
    def ratio(q: np.ndarray) -> np.ndarray:
        return np.abs(fns.evaluate(x, q).stiffness) / magnitude(base([], q).stiffness)
    eps = study.harshness_epsilon
    hp = refine(ratio, fh, ratio(fh), None if eps is None else 1 + eps)
    harshness = {"value": hp.max, "at_hz": hp.at_hz, "band_hz": list(study.harshness_band_hz),
                 "points": len(fh), "refined": True, "limit": None if eps is None else 1 + eps}
    if eps is not None:
        out_peaks[Rows.HARSHNESS] = hp
        if hp.max > (1 + eps) * (1 + FEASIBILITY_RTOL):
            violations.append(Violation(Rows.HARSHNESS, hp.max, 1 + eps, hp.at_hz))
    passive = _passive(fns, x) if physics else {}
    numbers = {"the objective": value, "the travel ratio": travel_max, "the harshness": hp.max,
               **{f"the improvement in {m}": v for m, v in improvement.items()},
               **{f"the derived {k}": v for k, v in derived.items()}, **{f"the validity {k}": v for k, v in validity.items()},
               **{f"the passivity's {k}": v for k, v in passive.items() if isinstance(v, float)}}
    _finite(fns, x, next((k for k, v in numbers.items() if v is not None and not np.isfinite(v)), None))
    return Verification(f, mod, bas, improvement, value, base_value, travel_max, travel_at, rod,
                        harshness, passive, derived, validity, violations, out_peaks)


def _finite(fns: StudyFunctions, x: np.ndarray, what: str | None) -> None:
    """Refuse a design whose responses or reported numbers hold a NaN or an
    infinity (``what`` names the first): such a design is never verified nor
    written (a parameter makes det A(jω) vanish or Rh infinite)."""
    if what is not None:
        at = ", ".join(f"{n} = {v:g}" for n, v in zip(fns.names, x))
        raise NonFiniteDesign(f"{what} is not finite at {at}: a parameter makes det A(jω) vanish or Rh infinite")
