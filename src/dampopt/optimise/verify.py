"""Re-evaluation of a design the way a reviewer would.

Every reported number comes from here: a dense grid (≥ 20× the optimiser's
points and ≥ 10 000 over the grid range) to find the peaks, constraints
re-checked on it, and two physical checks over wider bands:

* every quantity of the study (``constraints``: the travel ratio, the
  harshness over 30–150 Hz by default, the rod area ratio, …), each measured
  by its own kind and checked against its limit where the study bounds it;
* ``passive``: the absorber never delivers power over 0.01–1000 Hz
  (``passivity``), its worst frequency refined like every peak.

Every maximum (objective metrics over the band, each gridded quantity) and the
passivity minimum are refined on the continuous frequency (``peaks``), and a
constraint holds only when that converged maximum is within
``FEASIBILITY_RTOL`` (1e-6, relative) of its limit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Callable

import numpy as np

from ..errors import NonFiniteDesign
from ..models.passivity import PASSIVITY_RTOL, passivity
from ..models.peaks import Peaks, refine
from ..physics.response import Response
from ..constraints import FEASIBILITY_RTOL, Measurement
from ..physics.frequency import band_grid
from ..study import CaseAggregate
from .problem import Rows, StudyFunctions

MIN_DENSE_POINTS = 10_000
DENSE_FACTOR = 20
PASSIVITY_BAND_HZ = (0.01, 1000.0)
PASSIVITY_POINTS = 4001
__all__ = ["FEASIBILITY_RTOL", "VALIDITY_ATOL", "Verification", "Violation", "verify"]
#: validity rows (≥ 0, each in its own O(1) scale) hold to ≥ −VALIDITY_ATOL
VALIDITY_ATOL = 1e-9


@dataclass(kw_only=True, frozen=True)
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
        if self.constraint == Rows.DAMPING:
            return f"{self.constraint} {self.value:.7g} N·s/m, not b12 = {self.limit:g}"
        where = f" at {self.at_hz:.4g} Hz" if self.at_hz is not None else ""
        if self.limit == 0:
            return f"{self.constraint} {self.value:.3g} < 0{where}"
        return f"{self.constraint} {self.value:.7g} > {self.limit:.7g}{where} (+{100 * self.excess:.2g} %)"

    def to_dict(self) -> dict:
        return {"constraint": str(self.constraint), "value": self.value, "limit": self.limit, "at_hz": self.at_hz,
                "excess_relative": self.excess}


@dataclass(kw_only=True)
class Verification:
    freqs_hz: np.ndarray
    #: the design's and the baseline's responses on the dense grid
    modified: Response
    baseline: Response
    improvement_pct: dict[str, float]
    objective_value: float
    baseline_value: float
    #: each quantity of the study measured (``Quantity.measure``), by its key
    measured: dict[str, Measurement]
    passive: dict
    derived: dict[str, float]
    validity: dict[str, float]
    violations: list[Violation] = field(default_factory=list)
    #: refined local maxima of the objective metric over its band and of every
    #: gridded constraint (by its label; another case's by ``VehicleCase.label``), what the exchange adds
    peaks: dict[str, Peaks] = field(default_factory=dict)
    #: a study of several vehicle cases: each case's own verification, by name (the
    #: fields above then hold the worst case's curves, the objective as a ratio, baseline 1:
    #: the worst case's ratio, or under ``cases.aggregate: mean`` the weighted mean)
    cases: dict[str, "Verification"] = field(default_factory=dict)
    #: the case of the worst ratio peak/baseline peak
    worst_case: str | None = None
    #: the cases' ratios weighted by ``StudySpec.case_weights`` (the objective under ``cases.aggregate: mean``)
    weighted_mean: float | None = None

    @property
    def feasible(self) -> bool:
        return not self.violations

    @property
    def ratios(self) -> dict[str, float]:
        """Each vehicle case's ratio of its peak to its own baseline's, by name (none for one vehicle)."""
        return _ratios(self.cases)


def _ratios(per: dict[str, Verification]) -> dict[str, float]:
    return {name: v.objective_value / v.baseline_value for name, v in per.items()}


def dense_grid(fns: StudyFunctions, optimiser_points: int) -> np.ndarray:
    s = fns.study
    n = max(MIN_DENSE_POINTS, DENSE_FACTOR * optimiser_points)
    edges = (s.objective.band_hz,) + tuple(e for q in s.quantities for e in q.dense_edges_hz())
    return band_grid(*s.grid.range_hz, n, edges)


def _passive(fns: StudyFunctions, x: np.ndarray) -> dict:
    fp = np.geomspace(*PASSIVITY_BAND_HZ, PASSIVITY_POINTS)
    Z = fns.evaluate(x, fp).Z
    _, rel = passivity(Z, fp)
    # relative eigenvalues: a one-port's zero one is ±1e-16 everywhere, rounding of 1, not of itself
    worst = refine(lambda f: -passivity(fns.evaluate(x, f).Z, f)[1], fp, -rel, scale=1.0)
    f_worst = worst.at_hz
    at_worst = np.array([f_worst])
    lam_worst = float(passivity(fns.evaluate(x, at_worst).Z, at_worst)[0][0])
    damping = Z[1, 1].imag / (2 * np.pi * fp)  # what the wheel sees with the chassis grounded
    k = int(np.argmin(damping))
    return {"passive": bool(-worst.max >= -PASSIVITY_RTOL), "band_hz": list(PASSIVITY_BAND_HZ), "points": len(fp),
            "refined": True, "worst_hz": f_worst, "worst_eigenvalue_Ns_per_m": lam_worst,
            "worst_relative_eigenvalue": -worst.max, "tolerance_relative": PASSIVITY_RTOL,
            "min_grounded_damping_Ns_per_m": float(damping[k]), "min_grounded_damping_at_hz": float(fp[k])}


def verify(fns: StudyFunctions, x: np.ndarray, optimiser_points: int, physics: bool = True,
           partial: Verification | None = None) -> Verification:
    """Every reported number of a design x (tuned values), with each band
    maximum refined on the continuous frequency (``peaks``). ``physics=False``
    skips what the exchange does not need: passivity and the peaks of the
    metrics other than the objective's. ``partial``: such a verification of
    this x, whose responses, objective peaks and measured constraints are
    taken as they are (the exchange's last round, then verified in full). A
    study of several vehicle cases is verified in each (``cases``) and
    reported by its worst case, its objective the worst ratio or
    (``cases.aggregate: mean``) the ratios' weighted mean."""
    if len(fns.cases) == 1:
        return _verify(fns, x, optimiser_points, physics, partial=partial)
    # passivity is the absorber's alone: checked once, on the nominal vehicle
    per = {cf.case.name: _verify(cf, x, optimiser_points, physics, passivity=physics and cf is fns,
                                 partial=None if partial is None else partial.cases[cf.case.name])
           for cf in fns.cases}
    ratios = _ratios(per)
    worst = max(ratios, key=lambda name: ratios[name])
    mean = math.fsum(w * ratios[cf.case.name] for w, cf in zip(fns.study.case_weights, fns.cases))
    nominal, w = per[fns.case.name], per[worst]
    varying = {q.key for q in fns.study.quantities if q.varies_with_vehicle()}
    measured = {key: max((v.measured[key] for v in per.values()), key=lambda m: m.value) if key in varying else m
                for key, m in nominal.measured.items()}
    peaks, violations = {}, list(nominal.violations)
    seen = {(v.constraint, v.value) for v in violations}
    for cf in fns.cases:
        v = per[cf.case.name]
        peaks.update({cf.case.label(kind): p for kind, p in v.peaks.items()})
        violations += [replace(viol, constraint=cf.case.label(viol.constraint)) for viol in v.violations
                       if (viol.constraint, viol.value) not in seen]  # an absorber's violation, once
    improvement = {m: min(v.improvement_pct[m] for v in per.values()) for m in nominal.improvement_pct}
    objective = mean if fns.study.case_aggregate == CaseAggregate.MEAN else ratios[worst]
    return Verification(freqs_hz=w.freqs_hz, modified=w.modified, baseline=w.baseline, improvement_pct=improvement,
                        objective_value=objective, baseline_value=1.0, measured=measured, passive=nominal.passive,
                        derived=nominal.derived, validity=nominal.validity, violations=violations, peaks=peaks,
                        cases=per, worst_case=worst, weighted_mean=mean)


def baseline_peak(fns: StudyFunctions, f: np.ndarray, metric: str) -> float:
    """The baseline's peak of ``metric`` over the objective band, refined on
    the continuous frequency from the dense grid ``f`` (Hz)."""
    lo, hi = fns.study.objective.band_hz
    key = (np.asarray(f, dtype=float).tobytes(), metric, lo, hi)
    if key not in fns.baseline_peaks:  # the same at every design: once per grid, metric and band
        band = (f >= lo) & (f <= hi)
        fns.baseline_peaks[key] = refine(lambda q: fns.baseline([], q).magnitude(metric), f[band],
                                         fns.baseline_on(f).magnitude(metric)[band]).max
    return fns.baseline_peaks[key]


def _verify(fns: StudyFunctions, x: np.ndarray, optimiser_points: int, physics: bool,
            passivity: bool | None = None, partial: Verification | None = None) -> Verification:
    """``verify`` on one vehicle (``passivity``: check it too; default with ``physics``)."""
    study = fns.study
    f = dense_grid(fns, optimiser_points) if partial is None else partial.freqs_hz
    if partial is None:
        mod, bas = fns.evaluate(x, f), fns.baseline_on(f)
        _finite(fns, x, mod.nonfinite())
    else:
        mod, bas = partial.modified, partial.baseline
    lo, hi = study.objective.band_hz
    band = (f >= lo) & (f <= hi)
    fb = f[band]

    def modified(metric: str) -> Callable[[np.ndarray], np.ndarray]:
        return lambda q: fns.evaluate(x, q).magnitude(metric)

    metrics = fns.metrics if physics else (study.objective.metric,)
    done = {} if partial is None else {study.objective.metric: partial.peaks[Rows.BAND]}
    peaks = {m: done[m] if m in done else refine(modified(m), fb, mod.magnitude(m)[band]) for m in metrics}
    base_peaks = {m: baseline_peak(fns, f, m) for m in metrics}
    improvement = {m: 100.0 * (1.0 - peaks[m].max / base_peaks[m]) for m in metrics}
    obj = study.objective
    if obj.epigraph:  # the peak, refined on the continuous frequency
        value, base_value = peaks[obj.metric].max, base_peaks[obj.metric]
    else:
        value = obj.value(mod.magnitude(obj.metric)[band], fb)
        base_value = obj.value(bas.magnitude(obj.metric)[band], fb)
    out_peaks: dict[str, Peaks] = {Rows.BAND: peaks[obj.metric]}

    violations: list[Violation] = []
    measured = partial.measured if partial is not None else {
        q.key: q.measure(fns, x, f, mod, study.limit(q)) for q in study.quantities}
    for c in study.constraints:
        m = measured[c.quantity.key]
        if c.quantity.gridded and m.peaks is not None:
            out_peaks[c.label] = m.peaks
        if not c.holds(m):
            # a margin is the measurement's own error bound: the violation is of the limit less it
            violations.append(Violation(constraint=c.quantity.violation_name or c.label, value=m.value,
                                        limit=c.limit - m.margin, at_hz=m.at_hz))
    derived, validity = fns.derived_values(x)
    violations += [Violation(constraint=name, value=v, limit=0.0) for name, v in validity.items() if not v >= -VALIDITY_ATOL]
    qsd, b12 = derived["quasi_static_damping"], derived["b12"]
    if study.damping_in_nlp and not abs(qsd - b12) <= FEASIBILITY_RTOL * b12:  # the rule, held by the NLP
        violations.append(Violation(constraint=Rows.DAMPING, value=qsd, limit=b12))
    passive = _passive(fns, x) if (physics if passivity is None else passivity) else {}
    numbers = {"the objective": value, **{f"the {q.label}": m.value for q, m in zip(study.quantities, measured.values())},
               **{f"the improvement in {m}": v for m, v in improvement.items()},
               **{f"the derived {k}": v for k, v in derived.items()}, **{f"the validity {k}": v for k, v in validity.items()},
               **{f"the passivity's {k}": v for k, v in passive.items() if isinstance(v, float)}}
    _finite(fns, x, next((k for k, v in numbers.items() if v is not None and not np.isfinite(v)), None))
    return Verification(freqs_hz=f, modified=mod, baseline=bas, improvement_pct=improvement, objective_value=value, baseline_value=base_value, measured=measured, passive=passive, derived=derived, validity=validity,
                        violations=violations, peaks=out_peaks)


def _finite(fns: StudyFunctions, x: np.ndarray, what: str | None) -> None:
    """Refuse a design whose responses or reported numbers hold a NaN or an
    infinity (``what`` names the first): such a design is never verified nor
    written (a parameter makes det A(jω) vanish or Rh infinite)."""
    if what is not None:
        at = ", ".join(f"{n} = {v:g}" for n, v in zip(fns.names, x))
        raise NonFiniteDesign(f"{what} is not finite at {at}: a parameter makes det A(jω) vanish or Rh infinite")
