"""The study the optimiser sees: a typed, validated domain object (a model,
fixed and tuned parameters with bounds, an objective, constraints, a grid, a
multistart, the fairness rules). It is built from a config by
:mod:`dampopt.config.reader`, which sits above it; nothing here reads files.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, replace
from typing import Any, Mapping, Sequence

from .constraints import Constraint, Quantity
from .objectives import Objective
from .models import Model
from .models.parameters import VEHICLE, Parameter
from .physics.orifice import Orifice
from .physics.quarter_car import metrics_available
from .physics.road import Road

__all__ = ["FrequencyGrid", "SearchSettings", "StudySpec", "Tuned", "VehicleCase"]


class CaseAggregate(enum.StrEnum):
    """How a study of several vehicle cases aggregates their ratios peak_c/baseline_peak_c."""

    MAX = "max"    # the worst case
    MEAN = "mean"  # their mean, weighted by ``StudySpec.case_weights``


@dataclass(kw_only=True, frozen=True)
class VehicleCase:
    """A vehicle the absorber serves: a name and overrides of the vehicle's
    values (m1, m2 kg; k2r N/m). The nominal case overrides nothing."""

    name: str
    overrides: dict[str, float]
    #: its weight in the weighted mean over the cases (``StudySpec.case_weights`` normalises them)
    weight: float = 1.0

    def label(self, kind: str) -> str:
        """A row kind of this case: the kind itself for the nominal case, ``kind @ name`` for another."""
        return kind if not self.overrides and self.name == NOMINAL else f"{kind} @ {self.name}"


#: the name of the case that overrides nothing
NOMINAL = "nominal"
#: the most points of an objective band: a config's ``grid.band_points``, and
#: what the exchange doubles a quadrature's band up to
MAX_BAND_POINTS = 5000


@dataclass(kw_only=True, frozen=True)
class Tuned:
    """A tuned parameter with bounds; ``log`` scales it by decades."""

    name: str
    lower: float
    upper: float
    log: bool

    def to_unit(self, value: float) -> float:
        if self.log:
            return (math.log10(value) - math.log10(self.lower)) / (math.log10(self.upper) - math.log10(self.lower))
        return (value - self.lower) / (self.upper - self.lower)


@dataclass(kw_only=True, frozen=True)
class FrequencyGrid:
    """The config's ``grid``: the frequency range (Hz) and points the NLP starts
    from; ``band_points`` at most ``MAX_BAND_POINTS``."""

    range_hz: tuple[float, float]
    points: int
    band_points: int


@dataclass(kw_only=True, frozen=True)
class SearchSettings:
    """The config's ``multistart`` (its names): screened ``starts`` from a Latin
    hypercube of ``seed``, ``screen_factor`` candidates each screened for
    ``screen_iterations``; at most ``unscreened`` independent starts in batches
    of ``batch``; ``tunnelling`` starts per tunnelling round (0: none)."""

    starts: int
    seed: int
    screen_factor: int
    screen_iterations: int
    unscreened: int
    batch: int
    tunnelling: int


@dataclass(kw_only=True, frozen=True)
class StudySpec:
    """A validated study. ``values`` holds every parameter's value (defaults,
    then ``fixed`` overrides); tuned ones there are only defaults. Its
    defaults live in the schema (:mod:`dampopt.config.schema`), not here."""

    name: str
    path: str
    model: Model
    vehicle: str
    values: dict[str, float]
    tuned: tuple[Tuned, ...]
    objective: Objective
    #: the design quantities verification measures and reports (``constraints.KINDS``), in NLP row order
    quantities: tuple[Quantity, ...]
    #: the limits on them the design must meet, in the same order; a constraint that is off is absent
    constraints: tuple[Constraint, ...]
    grid: FrequencyGrid
    #: the search (the config's ``multistart`` but its initial points, ``initial_points`` below)
    multistart: SearchSettings
    orifice: Orifice
    road: Road
    reference: dict[str, Any]
    description: str
    #: the static-stiffness rule: "hold" (the coil spring is re-specified so that
    #: the static wheel rate stays k12) or "free" (the absorber's static
    #: stiffness adds to k12, as the thesis' tables assume)
    static_stiffness: str
    #: extra starting points (tuned name → value, files read, clipped into the bounds), each solved warm from itself
    initial_points: tuple[dict[str, float], ...]
    #: IPOPT's KKT solver as asked for (``kkt.LINEAR_SOLVERS``: auto, arrow, mumps); ``kkt.resolve`` says which runs
    linear_solver: str
    #: the config in canonical form (``config.reader.canonical_study``): it parses anywhere into this study
    canonical: dict[str, Any]
    #: the quasi-static damping rule is an equality row of the NLP, the normalised parameter
    #: (Rh) one of the tuned variables, because the model's damping is not affine in it
    #: (``Model.damping_rule_affine``); elsewhere ``Model.normalise`` solves the rule exactly
    damping_in_nlp: bool = False
    #: the vehicles the design serves, the nominal first (one physical absorber: Rh and the coil spring
    #: follow the rules on the nominal vehicle); the min–max runs over frequencies and cases
    cases: tuple[VehicleCase, ...] = (VehicleCase(name=NOMINAL, overrides={}),)
    #: how the objective aggregates the cases' ratios (``CaseAggregate``)
    case_aggregate: CaseAggregate = CaseAggregate.MAX

    @property
    def b12_tuned(self) -> bool:
        """b12 is a tuned parameter (of the design and, along a front, of the
        conventional damper it is compared with): the damping rule holds the
        design's quasi-static damping to its own b12."""
        return any(t.name == "b12" for t in self.tuned)

    @property
    def robust(self) -> bool:
        """The study serves more than the nominal vehicle."""
        return len(self.cases) > 1

    @property
    def case_weights(self) -> tuple[float, ...]:
        """Each case's weight (``VehicleCase.weight``) normalised so that they sum to 1, in case order."""
        total = math.fsum(c.weight for c in self.cases)
        return tuple(c.weight / total for c in self.cases)

    def for_case(self, case: VehicleCase) -> "StudySpec":
        """The single-case study of one of its cases: the vehicle's values overridden."""
        return replace(self, values={**self.values, **case.overrides}, cases=(case,))

    def limit(self, quantity: Quantity) -> float | None:
        """The limit on ``quantity`` (None: measured, not bounded)."""
        return next((c.limit for c in self.constraints if c.quantity == quantity), None)

    def gridded(self) -> tuple[Constraint, ...]:
        """The constraints sampled over frequency (the NLP's grids, the exchange's slots)."""
        return tuple(c for c in self.constraints if c.quantity.gridded)

    @property
    def parameters(self) -> dict[str, Parameter]:
        return {q.name: q for q in VEHICLE + self.model.parameters}

    def metrics(self) -> tuple[str, ...]:
        return metrics_available(self.vehicle)

    def planned_starts(self, starts: int | None = None) -> int:
        """The starts a multistart plans: screened (``starts`` overrides),
        unscreened (its budget: it may stop earlier), given, and one tunnelling round (further rounds come on
        top when a round finds a better design)."""
        ms = self.multistart
        return ((starts or ms.starts) + ms.unscreened + len(self.initial_points)
                + (ms.tunnelling if self.objective.epigraph else 0))

    def searching(self, **settings: int) -> "StudySpec":
        """The study with multistart settings changed (by their config names: starts, unscreened, …)."""
        return replace(self, multistart=replace(self.multistart, **settings))

    def seeded(self, points: Sequence[Mapping[str, float]]) -> "StudySpec":
        """The study with ``points`` added to its initial points: each one's
        tuned values (the study's own value where a point lacks one) clipped
        into the tuned bounds."""
        def value(pt: Mapping[str, float], t: Tuned) -> float:  # (Rh, where tuned, has no default value)
            return float(pt.get(t.name, self.values.get(t.name, math.sqrt(t.lower * t.upper))))
        extra = tuple({t.name: min(max(value(pt, t), t.lower), t.upper) for t in self.tuned} for pt in points)
        initial = self.initial_points + extra
        canonical = {**self.canonical, "multistart": {**self.canonical["multistart"],
                                                      "initial_points": [dict(p) for p in initial]}}
        return replace(self, initial_points=initial, canonical=canonical)

    def resolved(self, p: Mapping[str, Any]) -> dict[str, Any]:
        """Every parameter of a design (numeric or symbolic): ``p`` with the
        fairness rules applied. First the static stiffness (under "hold" the
        coil spring k12 becomes k12 − Z22(0) for an absorber beside it, or is
        solved inside an assembly that includes it so that Z22(0) = k12; a
        resistance does not enter Z22(0)), then the quasi-static damping rule
        (``Model.normalise``, which may depend on that spring)."""
        p = dict(p)
        if self.static_stiffness == "hold":
            k12 = self.values["k12"]
            if self.model.includes_spring:
                p["k12"] = self.model.spring_for_static_stiffness(p, k12)
            else:
                p["k12"] = k12 - self.model.static_stiffness(p)
        return p if self.damping_in_nlp else self.model.normalise(p)
