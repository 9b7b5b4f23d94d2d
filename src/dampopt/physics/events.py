"""Road events in the time domain: the free quarter car over a bump, a
pothole, a step and an impulse (thesis Table 1-2 names the input classes
"road swell or bump", "step" and "impulse"; the sizes are dampopt's).

The defaults, in one place (``DEFAULT_EVENTS``), each crossed at 10 m/s from
rest at t = 0 and recorded over an 8 s window:

=========  =====================================  ==========  ==========
event      shape of xr over the distance x = V·t   height (m)  length (m)
=========  =====================================  ==========  ==========
bump       H/2·(1 − cos 2πx/L), 0 ≤ x ≤ L          0.050       0.5
pothole    the same dip                            −0.050      0.5
step       H/2·(1 − cos πx/L), then H              0.020       0.1
impulse    a short bump                            0.010       0.05
=========  =====================================  ==========  ==========

Metrics (``METRICS``), from the BDF2 histories of
``timedomain.quarter_car_response``: peaks are the max over samples (exact
derivatives almost everywhere, a kink where the arg-max jumps: fine for now,
a smooth max for IPOPT later); the contact loss and the settling time
interpolate linearly between samples, so that they move continuously with
the parameters (the settling time still jumps by half a period where a
local peak of |a1| crosses the threshold). The dynamic tyre load is
k2r·(xr − x2), positive when the tyre is compressed beyond its static load
(m1 + m2)·g; contact is lost where the sum is ≤ 0 (the linear tyre holds on,
so after the first loss the history is the linear model's, not a bouncing
wheel's). The RMS is over the whole window, so it depends on ``window_s``.

Steps: during the input (and at least the free steps' history) the step is
``step_s`` (default: the input's duration / ``STEPS_PER_INPUT``, at most
``FREE_STEP_S``); after it the car vibrates freely and the step is an integer
multiple of it, ``free_ratio`` (fixed per event from the default step, so
that halving ``step_s`` halves every step). ``simulate`` also re-runs at half
the step and reports each metric's difference: the verification margin.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field
from enum import Enum
from typing import Any, Mapping

import casadi as ca
import numpy as np

from ..models.base import Model
from .timedomain import parameter_vector, quarter_car_response

log = logging.getLogger("dampopt")

G = 9.80665  # m/s², standard gravity
#: default steps over the input's duration, and the longest step (s) for the
#: car's own dynamics (ω·h ≈ 0.02 at the 12 Hz wheel hop)
STEPS_PER_INPUT = 400
FREE_STEP_S = 2.5e-4
#: settling: the last time |body acceleration| exceeds this share of its peak
SETTLING_SHARE = 0.02

#: metric name → what it is (each travel output y of the model adds "{y}_peak_m")
METRICS: dict[str, str] = {
    "body_acceleration_peak_m_s2": "peak |body acceleration| (m/s²)",
    "tyre_load_peak_N": "peak |dynamic tyre load k2r·(xr − x2)| (N)",
    "tyre_load_rms_N": "RMS dynamic tyre load over the window (N)",
    "contact_loss_s": "time the tyre force (m1 + m2)·g + k2r·(xr − x2) is ≤ 0 (s; 0 if never)",
    "suspension_travel_peak_m": "peak |suspension travel x2 − x1| (m)",
    "settling_time_s": "last time |body acceleration| exceeds 2 % of its peak (s; the window's end if it still does)",
}


class Shape(Enum):
    """The profile xr(x) over the distance x = V·t from the event's start."""

    #: H/2·(1 − cos 2πx/L) for 0 ≤ x ≤ L, 0 elsewhere (a pothole: H < 0)
    BUMP = "bump"
    #: H/2·(1 − cos πx/L) for 0 ≤ x ≤ L, H beyond (a half-cosine ramp)
    STEP = "step"


@dataclass(kw_only=True, frozen=True)
class RoadEvent:
    """One road event crossed at a constant speed, from rest at t = 0."""

    name: str
    shape: Shape
    #: height H (m; negative: a dip)
    height_m: float
    #: length L over which the profile changes (m)
    length_m: float
    #: vehicle speed V (m/s)
    speed_m_s: float = 10.0
    #: recorded time from t = 0 (s)
    window_s: float = 8.0

    @property
    def input_s(self) -> float:
        """How long the road moves under the wheel, L/V (s)."""
        return self.length_m / self.speed_m_s

    @property
    def default_step_s(self) -> float:
        """The input's duration / ``STEPS_PER_INPUT``, at most ``FREE_STEP_S`` (s)."""
        return min(self.input_s / STEPS_PER_INPUT, FREE_STEP_S)

    @property
    def free_ratio(self) -> int:
        """Steps after the input are this many input steps."""
        return max(1, math.floor(FREE_STEP_S / self.default_step_s + 1e-9))

    @property
    def _half_periods(self) -> float:
        """Half cosine periods over L: 2 for a bump, 1 for a step."""
        return 2.0 if self.shape is Shape.BUMP else 1.0

    def _phase(self, t: np.ndarray) -> np.ndarray:
        """The profile's phase θ ∈ [0, 1] at times t (s)."""
        return np.clip(np.asarray(t, dtype=float) * self.speed_m_s / self.length_m, 0.0, 1.0)

    def xr(self, t: np.ndarray) -> np.ndarray:
        """The road displacement xr(t) (m) under the wheel."""
        return self.height_m / 2 * (1 - np.cos(self._half_periods * np.pi * self._phase(t)))

    def xr_rate(self, t: np.ndarray) -> np.ndarray:
        """Its derivative dxr/dt (m/s), exact: 0 outside the input."""
        t = np.asarray(t, dtype=float)
        w = self._half_periods * np.pi * self.speed_m_s / self.length_m  # rad/s
        rate = self.height_m / 2 * w * np.sin(w * t)
        return np.where((t > 0) & (t < self.input_s), rate, 0.0)

    def grid(self, step_s: float) -> tuple[list[tuple[float, np.ndarray]], np.ndarray]:
        """The simulation's segments (step, xr at its samples) and all sample
        times: ``step_s`` from t = 0 over the input, then free steps of
        ``free_ratio``·``step_s`` to the window's end."""
        k = self.free_ratio
        t_in = np.arange(max(math.ceil(self.input_s / step_s - 1e-9), k) + 1) * step_s
        H = k * step_s
        t_free = t_in[-1] + np.arange(1, max(math.ceil((self.window_s - t_in[-1]) / H - 1e-9), 0) + 1) * H
        segments = [(step_s, self.xr(t_in))] + ([(H, self.xr(t_free))] if len(t_free) else [])
        return segments, np.concatenate([t_in, t_free])


DEFAULT_EVENTS: tuple[RoadEvent, ...] = (
    RoadEvent(name="bump", shape=Shape.BUMP, height_m=0.050, length_m=0.5),
    RoadEvent(name="pothole", shape=Shape.BUMP, height_m=-0.050, length_m=0.5),
    RoadEvent(name="step", shape=Shape.STEP, height_m=0.020, length_m=0.1),
    RoadEvent(name="impulse", shape=Shape.BUMP, height_m=0.010, length_m=0.05),
)


def metric_names(model: Model) -> tuple[str, ...]:
    """The metrics of an event on ``model``, in ``metric_function``'s order."""
    return tuple(METRICS) + tuple(f"{y}_peak_m" for y in model.travel_outputs)


def peak_metrics(model: Model) -> tuple[str, ...]:
    """The metrics that are a peak max_k |y(t_k)| of one signal y (``peak_signal_function``)."""
    return _PEAKS + tuple(f"{y}_peak_m" for y in model.travel_outputs)


#: the peak metrics of every model, whose signals ``_peak_signals`` gives in this order
_PEAKS = ("body_acceleration_peak_m_s2", "tyre_load_peak_N", "suspension_travel_peak_m")


def _peak_signals(model: Model, hist: dict[str, Any], load: Any) -> dict[str, Any]:
    """Each peak metric's signal y over the samples (1 × samples; m/s², N or m), in ``peak_metrics``' order."""
    return dict(zip(peak_metrics(model), (hist["a1"], load, hist["x2"] - hist["x1"],
                                          *(hist[y] for y in model.travel_outputs))))


def _histories_and_metrics(model: Model, p: Any, event: RoadEvent, step_s: float):
    """(sample times, histories, peak signals, metrics) at the parameter
    vector ``p``: numbers or CasADi expressions of it, as ``p`` is."""
    segments, t = event.grid(step_s)
    xr = np.concatenate([x for _, x in segments])
    hist = quarter_car_response(model, p, segments)
    symbol = dict(zip(model.symbols, ca.vertsplit(p)))
    k2r, weight = symbol["k2r"], (symbol["m1"] + symbol["m2"]) * G
    a1, x1, x2 = hist["a1"], hist["x1"], hist["x2"]
    load = k2r * (ca.DM(xr).T - x2)
    dt = np.diff(t)
    trapezoid = np.concatenate([dt, [0.0]]) / 2 + np.concatenate([[0.0], dt]) / 2  # ∫ y dt ≈ Σ w·y
    signals = _peak_signals(model, hist, load)
    peaks = {name: ca.mmax(ca.fabs(y)) for name, y in signals.items()}
    # the tyre force linear between samples: the share of each interval where it is ≤ 0
    force = weight + load
    fa, fb = force[:, :-1], force[:, 1:]
    lost = ca.fmax(-fa, 0) + ca.fmax(-fb, 0)
    contact_loss = ca.mtimes(lost / ca.fmax(ca.fabs(fa) + ca.fabs(fb), 1e-300), ca.DM(dt))
    # settling: the last downward crossing of |a1| through the threshold, interpolated
    g = ca.fabs(a1) - SETTLING_SHARE * peaks["body_acceleration_peak_m_s2"]
    ga, gb = g[:, :-1], g[:, 1:]
    down = (ga > 0) * (gb <= 0)
    crossing = ca.DM(t[:-1]).T + ca.DM(dt).T * ga / ca.if_else(down, ga - gb, 1)
    settling = ca.if_else(g[:, -1] > 0, t[-1], ca.mmax(ca.if_else(down, crossing, 0)))
    metrics = {**peaks,
               "tyre_load_rms_N": ca.sqrt(ca.mtimes(load**2, ca.DM(trapezoid)) / (t[-1] - t[0])),
               "contact_loss_s": contact_loss, "settling_time_s": settling}
    histories = {"xr": xr, "x1": x1, "x2": x2, "a1": a1, "tyre_load": load,
                 **{y: hist[y] for y in model.travel_outputs}}
    return t, histories, signals, {name: metrics[name] for name in metric_names(model)}


def metric_function(model: Model, event: RoadEvent, step_s: float | None = None) -> ca.Function:
    """The event's metrics as a CasADi Function of the parameter vector p
    (``model.symbols`` order, the normalised parameter included), one named
    scalar output per metric (``metric_names``); ``.jacobian()`` gives their
    exact derivatives."""
    p = ca.MX.sym("p", len(model.symbols))
    metrics = _histories_and_metrics(model, p, event, step_s or event.default_step_s)[3]
    return ca.Function(f"event_{event.name}", [p], list(metrics.values()), ["p"], list(metrics))


def peak_signal_function(model: Model, event: RoadEvent, metric: str, step_s: float | None = None) -> ca.Function:
    """The signal y of a peak metric (``peak_metrics``: the metric is max_k |y(t_k)|) as a CasADi
    Function of the parameter vector p (as ``metric_function``'s) to y at every sample of
    ``event.grid(step_s)`` (1 × samples, the metric's unit), from the same simulation."""
    p = ca.MX.sym("p", len(model.symbols))
    signal = _histories_and_metrics(model, p, event, step_s or event.default_step_s)[2][metric]
    return ca.Function(f"event_{event.name}_{metric}", [p], [signal], ["p"], ["y"])


@dataclass(kw_only=True)
class EventRun:
    """One event simulated at one design: histories at the sample times
    (m, m/s², N), the metrics, and each metric's change when re-simulated at
    half the step (metric at ``step_s`` − metric at ``step_s``/2)."""

    event: RoadEvent
    step_s: float
    #: sample times (s)
    t: np.ndarray
    #: "xr", "x1", "x2" (m), "a1" (m/s²), "tyre_load" (N) and each travel output (m)
    histories: dict[str, np.ndarray]
    metrics: dict[str, float]
    half_step_difference: dict[str, float] = field(default_factory=dict)


def _numbers(metrics: Mapping[str, Any]) -> dict[str, float]:
    return {k: float(v) for k, v in metrics.items()}


def simulate(model: Model, values: Mapping[str, float], event: RoadEvent, step_s: float | None = None,
             half_step: bool = True) -> EventRun:
    """The free quarter car with ``model`` at ``values`` (every symbol, the
    normalised parameter included) over ``event``; with ``half_step``, the
    metrics' differences at half the step too."""
    h = step_s or event.default_step_s
    p = parameter_vector(model, values)
    t, hist, _, metrics = _histories_and_metrics(model, p, event, h)
    run = EventRun(event=event, step_s=h, t=t, histories={k: np.array(v, dtype=float).ravel() for k, v in hist.items()},
                   metrics=_numbers(metrics))
    if run.metrics["settling_time_s"] >= t[-1]:
        log.warning("%s: the body acceleration has not settled within the %g s window", event.name, event.window_s)
    if half_step:
        fine = _numbers(_histories_and_metrics(model, p, event, h / 2)[3])
        run.half_step_difference = {k: run.metrics[k] - fine[k] for k in run.metrics}
    return run
