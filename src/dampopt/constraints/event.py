"""A peak metric of a road event on the free vehicle (``physics.events``) ≤ a
limit: e.g. the decoupler's peak travel over the 50 mm bump ≤ the stroke it has.

The NLP states the peak max_k |y(t_k)| as an epigraph without a variable: one
pair of rows y_k/level ≤ 1 and −y_k/level ≤ 1 per sample of the signal y
(``events.peak_signal_function``), over the first ``NLP_WINDOW_S`` of the event
at its default step. Every row is smooth in the parameters (no arg-max jumps);
their exact second derivatives through the fold cost too much (``exact_hessian``),
so a study bounding one runs IPOPT on a limited-memory Hessian. Verification
re-simulates the whole window at the default step and at half the step: the
value is the default step's, and it holds when value + margin ≤ limit, margin
= max(2·|half-step difference|, 1e-4·value) (``Measurement.margin``). The NLP's
rows are the same samples, so the two agree unless the peak falls after the
NLP's window; the NLP's own peak is reported beside the value, and a peak it
missed is still judged by the whole window's value.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import lru_cache
from typing import Any

import casadi as ca
import numpy as np
from pydantic import BaseModel, Field

from ..models.base import Model
from ..physics import events
from ..physics.timedomain import parameter_vector
from .base import Entries, Measurement, Quantity, Setting, limit_note

#: the NLP's rows are the samples over this much of the event (s); verification simulates the whole window.
#: Every peak of the default events on Model A's designs and the baseline falls within 0.12 s (docs/events.md)
NLP_WINDOW_S = 0.15
#: the margin is at least this share of the value, and twice the half-step difference
MARGIN_RTOL = 1e-4
#: the NLP's level is the limit backed off by this (relative), so that an optimum at its level holds
#: with the margin (the default events' half-step differences are ≤ 3.7e-4 relative: 2× ≤ 7.4e-4)
LEVEL_BACKOFF = 8e-4
#: the metrics that are no peak of one signal, so no rows of the NLP: why each is refused
NOT_CONSTRAINABLE = {"tyre_load_rms_N": "an RMS over the whole window, not a peak",
                     "contact_loss_s": "a duration, not a peak",
                     "settling_time_s": "a crossing time that jumps where a local peak crosses its threshold, "
                                        "not a peak"}

DEFINITION = ("the metric over the whole window at the default step; holds when value + margin ≤ limit; "
              "margin = max(2·|half_step_difference|, 1e-4·value), "
              "half_step_difference = the value at the step minus at half the step")


class EventResult(BaseModel):
    """``constraints.event`` in result.json."""

    event: str = Field(description="the road event (physics.events.DEFAULT_EVENTS)")
    metric: str = Field(description="its peak metric (SI unit in the name)")
    value: float = Field(description="the metric over the whole window at the default step")
    half_step_difference: float = Field(description="the value minus the value at half the step")
    margin: float = Field(description="max(2·|half_step_difference|, 1e-4·value)")
    bound: float = Field(description="what verification holds below the limit: value + margin")
    nlp_value: float = Field(description="the peak over the NLP's rows (its window at the default step)")
    nlp_window_s: float = Field(description="the NLP's window from t = 0 (s)")
    limit: float | None = Field(description="its limit (null: measured, not bounded)")
    step_s: float = Field(description="the default step over the input (s)")
    definition: str


class EventEntries(Entries):
    """The event constraint's entry in result.json's ``constraints`` (absent where the study has none)."""

    event: EventResult | None = None


def _event(name: str) -> events.RoadEvent:
    return next(e for e in events.DEFAULT_EVENTS if e.name == name)


@lru_cache(maxsize=None)
def _rows_signal(model: Model, event: str, metric: str) -> ca.Function:
    """The metric's signal over the NLP's window at the default step, p → y (1 × samples), called (not
    inlined) by the NLP's rows so that its graph is one fold however many rows read it."""
    e = _event(event)
    f = events.peak_signal_function(model, replace(e, window_s=NLP_WINDOW_S), metric)
    p = ca.MX.sym("p", f.size1_in(0))
    return ca.Function(f"rows_{event}_{metric}", [p], [f(p)], {"never_inline": True})


@dataclass(frozen=True)
class EventMeasurement(Measurement):
    """An event metric measured (``value``, at the default step; ``margin`` from its half-step
    difference), the NLP's peak and the default step (s) beside it."""

    half_step_difference: float = 0.0
    nlp_value: float = 0.0
    step_s: float = 0.0


@dataclass(frozen=True)
class RoadEventPeak(Quantity):
    """One peak metric of one default road event on the free quarter car (SI unit in its name)."""

    event: str
    metric: str

    key = "event"
    label = "road event"
    order = 40
    gridded = False
    entries_model = EventEntries
    #: the rows' Hessian through the fold costs ~0.7 s an evaluation against ~0.15 s for their Jacobian
    exact_hessian = False

    @classmethod
    def read(cls, section: Any, setting: Setting) -> tuple[Quantity | None, float | None]:
        if section in (None, "off", False):
            return None, None
        setting.needs_free("constraints.event", "a road event", "the grounded quarter car has no body and no tyre")
        if section.metric in NOT_CONSTRAINABLE:
            raise setting.fail("constraints.event.metric", f"{section.metric} is reported, not bounded: "
                               f"{NOT_CONSTRAINABLE[section.metric]}")
        peaks = events.peak_metrics(setting.model)
        if section.metric not in peaks:
            raise setting.fail("constraints.event.metric", f"{section.metric!r} is not a peak metric of "
                               f"{setting.model.name}; expected one of: {', '.join(peaks)}")
        return cls(section.event, section.metric), section.limit

    def varies_with_vehicle(self) -> bool:
        return True

    def level(self, limit: float) -> float:
        return limit * (1 - LEVEL_BACKOFF)

    @staticmethod
    def _p(study: Any, tuned: dict[str, Any]) -> Any:
        """The model's parameter vector at tuned values (numbers or symbols), the fairness rules applied."""
        resolved = study.resolved({**study.values, **tuned})
        return ca.vertcat(*(resolved[name] for name in study.model.symbols))

    def rows(self, fns, x, freqs_hz, level):
        y = _rows_signal(fns.study.model, self.event, self.metric)(self._p(fns.study, dict(zip(fns.names, ca.vertsplit(x)))))
        return ca.vertcat(y.T, -y.T) / level  # |y_k| ≤ level, both signs

    def measure(self, fns, x, freqs_hz, modified, limit):
        s = fns.study
        values = s.resolved({**s.values, **dict(zip(fns.names, map(float, x)))})
        run = events.simulate(s.model, values, _event(self.event))
        value, diff = run.metrics[self.metric], run.half_step_difference[self.metric]
        margin = max(2 * abs(diff), MARGIN_RTOL * abs(value))
        rows = _rows_signal(s.model, self.event, self.metric)(parameter_vector(s.model, values))
        nlp_value = float(np.max(np.abs(np.array(rows))))
        return EventMeasurement(value, margin=margin, half_step_difference=diff, nlp_value=nlp_value,
                                step_s=run.step_s)

    def entries(self, m, limit):
        assert isinstance(m, EventMeasurement)
        return {"event": {"event": self.event, "metric": self.metric, "value": m.value,
                          "half_step_difference": m.half_step_difference, "margin": m.margin, "bound": m.value + m.margin,
                          "nlp_value": m.nlp_value, "nlp_window_s": NLP_WINDOW_S, "limit": limit,
                          "step_s": m.step_s, "definition": DEFINITION}}

    @classmethod
    def summary(cls, doc: dict) -> list[str]:
        e = doc["constraints"].get("event")
        if e is None:
            return []
        return [f"  road event {e['event']}: {e['metric']} {e['value']:.6g} (half-step difference "
                f"{e['half_step_difference']:.2g}, margin {e['margin']:.2g}, NLP's {e['nlp_value']:.6g})"
                f"{limit_note(e['limit'])}"]


KIND = RoadEventPeak
