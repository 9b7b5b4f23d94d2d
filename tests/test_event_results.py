"""Road events in every free-vehicle result (results/events.py): result.json's
events section (each default event's definition, the design's and the
baseline's metrics with their half-step differences), the summary's line per
event, the time-history plots; none for a grounded study."""

from pathlib import Path

import pytest

from dampopt import Study
from dampopt.physics.events import DEFAULT_EVENTS

ROOT = Path(__file__).resolve().parents[1]
pytestmark = pytest.mark.slow  # an evaluation with eight event simulations, ~6 s


def test_a_free_result_reports_each_event_and_plots_it():
    r = Study.from_yaml(ROOT / "configs/modelA_working_space.yaml").evaluate("thesis")
    doc = r.to_dict()
    ev = doc["events"]
    assert ev["valid"] and [e["name"] for e in ev["list"]] == [e.name for e in DEFAULT_EVENTS]
    for e, event in zip(ev["list"], DEFAULT_EVENTS):
        assert (e["shape"], e["height_m"], e["length_m"], e["speed_m_s"]) == (
            event.shape.value, event.height_m, event.length_m, event.speed_m_s)
        assert "XL_peak_m" in e["modified"] and "XL_peak_m" not in e["baseline"]
        for side in ("modified", "baseline"):
            for k, v in e[side].items():  # the half-step difference is an error estimate: small
                assert abs(e["half_step_difference"][side][k]) <= 1e-3 * abs(v) + 1e-9, (e["name"], side, k)
    lines = [x for x in r.summary().splitlines() if x.startswith("  event ")]
    assert len(lines) == len(DEFAULT_EVENTS) and "XL" in lines[0]
    assert {f"event_{e.name}" for e in DEFAULT_EVENTS} <= set(r.plot_kinds)
    assert len(r.plot("event_bump")) == 3  # three stacked Axes


def test_a_grounded_result_has_no_events():
    doc = Study.from_yaml(ROOT / "configs/modelA.yaml").evaluate("thesis").to_dict()
    assert "events" not in doc
