"""Post-processing of an outcome, run before anything is serialised: the
quantities a report shows that are computed from the design rather than by
the optimiser (the ISO 8608 road metrics on the free quarter car, the sizing
of the hardware), and the typed :class:`~dampopt.results.result.Result` they end in."""

from __future__ import annotations

from functools import lru_cache

from ..models import Baseline
from ..optimise.runner import Outcome
from ..physics.road import Road, frequency_rms
from ..physics.sizing import sizing
from .events import event_runs, events_section
from .report import design_values, result_dict
from .result import Result


def road_metrics(o: Outcome, values: dict[str, float]) -> dict:
    """ISO 8608 RMS metrics on the free 2-DOF quarter car, modified and baseline.
    They assume a stable vehicle, which a passive absorber guarantees; for a
    non-passive one they are flagged as not valid."""
    s = o.study
    mod = frequency_rms(s.model, values, s.road)
    base = dict(_baseline_road(Baseline.vehicle(s.values), s.road))
    return {"class": s.road.road_class, "speed_m_s": s.road.speed_m_s, "band_hz": list(s.road.band_hz),
            "vehicle": "free 2-DOF quarter car", "valid": o.verification.passive["passive"], "modified": mod,
            "baseline": base, "improvement_pct": {k: 100 * (1 - mod[k] / base[k]) for k in mod}}


@lru_cache(maxsize=8)
def _baseline_road(vehicle: tuple[float, ...], road: Road) -> dict[str, float]:
    """The baseline's road metrics on ``vehicle`` (``Baseline.vehicle``):
    the same for every design on it, so computed once per process (a sweep's cases, a front's points)."""
    return frequency_rms(Baseline(), Baseline.vehicle_values(vehicle), road)


def summarise(o: Outcome) -> Result:
    """The Result of an outcome: post-processing done, every section typed."""
    design = design_values(o)
    values = design[0]
    s, passive = o.study, o.verification.passive["passive"]
    # the events at the final design only (2-3 s for Model A: docs/events.md); a
    # non-passive absorber's vehicle need not be stable, so it has none
    runs = event_runs(s, values) if s.vehicle == "free" and passive else None
    doc = result_dict(o, design, road=road_metrics(o, values), sizing=sizing(values, s.model.decoupler_layout),
                      events=events_section(runs, passive) if s.vehicle == "free" else None)
    result = Result.of(doc, o)
    result._events = runs
    return result
