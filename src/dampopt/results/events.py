"""The road events of a free-vehicle result: each default event
(``physics.events.DEFAULT_EVENTS``) simulated at the design and at the
baseline on the study's (nominal) vehicle, for result.json's ``events``
section and the time-history plots (``plots.draw_event``).

Each simulation runs at the event's default step and again at half the
step (``events.simulate``): the section states each metric's half-step
difference, the estimate of its discretisation error.

The baseline's runs depend on the vehicle alone (``Baseline().symbols``), so
each process simulates them once per vehicle (``_baseline_runs``) and every
result gets its own copy.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from functools import lru_cache

from ..models import Baseline
from ..physics import events
from ..study import StudySpec

DEFINITION = ("each default road event crossed from rest by the free 2-DOF quarter car, BDF2 at step_s "
              "(physics.events); half_step_difference: each metric at step_s minus at step_s/2")


@dataclass(frozen=True)
class EventPair:
    """One event simulated at the design (``modified``) and at the baseline."""

    event: events.RoadEvent
    modified: events.EventRun
    baseline: events.EventRun


@lru_cache(maxsize=4)  # ~5 MB of histories a vehicle; a study has one (its robust cases a few)
def _baseline_runs(vehicle: tuple[float, ...]) -> dict[str, events.EventRun]:
    """Every default event at the baseline on ``vehicle`` (``Baseline.vehicle``), by event name."""
    values = Baseline.vehicle_values(vehicle)
    return {e.name: events.simulate(Baseline(), values, e) for e in events.DEFAULT_EVENTS}


def event_runs(study: StudySpec, values: dict[str, float]) -> dict[str, EventPair]:
    """Every default event at the design ``values`` (every parameter, the
    normalised one included) and at the baseline, by event name."""
    baseline = _baseline_runs(Baseline.vehicle(study.values))
    # a copy: a result's runs are its own, whatever a caller does to them
    return {e.name: EventPair(e, events.simulate(study.model, values, e), copy.deepcopy(baseline[e.name]))
            for e in events.DEFAULT_EVENTS}


def events_section(runs: dict[str, EventPair] | None, valid: bool) -> dict:
    """result.json's ``events``: each event's definition, its metrics at the
    design and the baseline, and their half-step differences (none where the
    absorber is not passive: the vehicle need not be stable)."""
    def entry(p: EventPair) -> dict:
        e = p.event
        return {"name": e.name, "shape": e.shape.value, "height_m": e.height_m, "length_m": e.length_m,
                "speed_m_s": e.speed_m_s, "window_s": e.window_s, "step_s": p.modified.step_s,
                "modified": p.modified.metrics, "baseline": p.baseline.metrics,
                "half_step_difference": {"modified": p.modified.half_step_difference,
                                         "baseline": p.baseline.half_step_difference}}
    return {"vehicle": "free 2-DOF quarter car", "valid": valid, "definition": DEFINITION,
            "list": [entry(p) for p in (runs or {}).values()]}
