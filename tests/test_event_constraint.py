"""The road-event constraint (constraints/event.py): refused off the free
vehicle, for a metric that is no peak and for an unknown metric or event, in
one line naming the key; verified at the default step over the whole window
with the half-step margin (bound = value + margin ≤ limit), the value that of
an independent re-simulation; an optimum under it meets it with the margin,
the limit active."""

from pathlib import Path

import numpy as np
import pytest

from dampopt import Result, Study
from dampopt.config.errors import ConfigError
from dampopt.constraints import event as kind
from dampopt.physics import events
from dampopt.physics.timedomain import parameter_vector

ROOT = Path(__file__).resolve().parents[1]
BASE = Study.from_yaml(ROOT / "configs/modelA_bump_travel.yaml").config
#: the Table 4-1 optimum (a grounded-chassis design), on the free vehicle here
THESIS = {"AL": 0.0015388, "Ap": 0.0023939, "Ar": 0.0010000, "CL": 0.0013102, "kB": 9882.7, "mL": 0.5, "RL": 6284800}


def _with(event: dict | str, vehicle: str = "free", **more) -> Study:
    return Study.from_dict({**BASE, "vehicle": vehicle, "constraints": {**BASE["constraints"], "event": event},
                            **more})


@pytest.mark.parametrize("event, vehicle, match", [
    ({"event": "bump", "metric": "XL_peak_m", "limit": 0.07}, "grounded", r"constraints\.event\b.*needs vehicle: free"),
    ({"event": "bump", "metric": "settling_time_s", "limit": 1.0}, "free", r"constraints\.event\.metric.*not a peak"),
    ({"event": "bump", "metric": "contact_loss_s", "limit": 1.0}, "free", r"constraints\.event\.metric.*not a peak"),
    ({"event": "bump", "metric": "tyre_load_rms_N", "limit": 1.0}, "free", r"constraints\.event\.metric.*not a peak"),
    ({"event": "bump", "metric": "XL2_peak_m", "limit": 1.0}, "free", r"constraints\.event\.metric.*not a peak metric"),
    ({"event": "hill", "metric": "XL_peak_m", "limit": 1.0}, "free", r"constraints\.event\.event"),
])
def test_bad_event_constraints_are_refused_in_one_line_naming_the_key(event, vehicle, match):
    with pytest.raises(ConfigError, match=match) as err:
        _with(event, vehicle)
    assert "\n" not in str(err.value).strip()


def test_every_metric_is_a_peak_or_refused_with_a_reason():
    model = Study.from_dict(BASE).spec.model
    peaks = set(events.peak_metrics(model))
    assert peaks | set(kind.NOT_CONSTRAINABLE) == set(events.metric_names(model))
    assert not peaks & set(kind.NOT_CONSTRAINABLE)


def test_the_rows_signal_is_the_simulations_own():
    """The NLP's rows are the samples of the verification's simulation over the NLP's window, bit for bit."""
    spec = Study.from_dict(BASE).spec
    values = spec.resolved({**spec.values, **THESIS})
    run = events.simulate(spec.model, values, events.DEFAULT_EVENTS[0], half_step=False)
    y = np.array(kind._rows_signal(spec.model, "bump", "XL_peak_m")(parameter_vector(spec.model, values))).ravel()
    assert np.array_equal(y, run.histories["XL"][:y.size])
    assert run.t[y.size - 1] >= kind.NLP_WINDOW_S - 1e-12


@pytest.mark.parametrize("slack, holds", [(1.001, True), (1.00001, False)])
def test_the_verified_value_is_a_resimulation_and_holds_only_with_its_margin(slack, holds):
    """At the Table 4-1 design: the value is ``events.simulate``'s; a limit 0.1 % above it holds (the
    margin is 2.2e-4 relative), one 1e-5 above it does not (the margin is ≥ 1e-4)."""
    spec = Study.from_dict(BASE).spec
    run = events.simulate(spec.model, spec.resolved({**spec.values, **THESIS}), events.DEFAULT_EVENTS[0])
    value, diff = run.metrics["XL_peak_m"], run.half_step_difference["XL_peak_m"]
    r = _with({"event": "bump", "metric": "XL_peak_m", "limit": value * slack}).evaluate(THESIS)
    e = r.constraints.event
    assert e.value == value and e.half_step_difference == diff
    assert e.margin == max(2 * abs(diff), 1e-4 * value) and e.bound == value + e.margin
    assert e.nlp_value == value  # its peak lies within the NLP's window
    # (the Table 4-1 design breaks the travel ratio on the free vehicle: only the event's verdict counts)
    assert any(v.startswith("road event") for v in r.constraints.violations) is not holds


#: the optimum of configs/modelA_bump_travel.yaml (objective 3.99386, XL_peak_m 0.069944 m)
#: the committed optimum (``dampopt run configs/modelA_bump_travel.yaml``, results/modelA_bump_travel)
COMMITTED = Result.load(ROOT / "results/modelA_bump_travel")
OPTIMUM = {name: COMMITTED.parameters[name] for name in COMMITTED.tuned}


def test_the_committed_optimum_is_verified_the_limit_active_its_value_a_resimulation():
    e = COMMITTED.constraints.event
    assert COMMITTED.verified and COMMITTED.constraints.satisfied
    assert e.value + e.margin <= e.limit and abs(e.value / e.limit - 1) <= 1e-3
    values = {**COMMITTED.parameters}
    run = events.simulate(Study.from_yaml(ROOT / "configs/modelA_bump_travel.yaml").spec.model, values,
                          next(ev for ev in events.DEFAULT_EVENTS if ev.name == "bump"))
    assert run.metrics["XL_peak_m"] == pytest.approx(e.value, rel=1e-9)


def test_an_optimum_meets_the_limit_with_its_margin_the_limit_active():
    """IPOPT from the study's optimum (the one given start): verified, value + margin ≤ limit, value within
    1e-3 of the limit (the NLP's level is the limit less 8e-4)."""
    r = _with({"event": "bump", "metric": "XL_peak_m", "limit": 0.07},
              multistart={"starts": 1, "screen_factor": 1, "unscreened": 0, "tunnelling": 0,
                          "initial_points": [OPTIMUM]}).optimise(workers=1)
    e = r.constraints.event
    assert not r.constraints.violations
    assert e.value + e.margin <= e.limit and e.bound == e.value + e.margin
    assert abs(e.value / e.limit - 1) <= 1e-3
