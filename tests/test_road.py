"""ISO 8608 road metrics: the frequency-domain RMS values agree with a
time-domain simulation of the free quarter car on a generated road of the same
class within 3 % (record: 40 s after 10 s of settling, 1200 samples a second,
a random-phase multisine every 0.025 Hz over 0.5-30 Hz, seed 0)."""

from dataclasses import replace

import numpy as np
import pytest

from dampopt import load_study
from dampopt.models import Baseline
from dampopt.physics.road import Road, frequency_rms, time_domain_rms


def test_psd_class_means():
    # ISO 8608 geometric means Gd(n0) (1e-6 m^3): A 16, B 64, C 256, ..., H 262144
    assert [Road(c).Gd_n0 / 1e-6 for c in "ABCDEFGH"] == pytest.approx([16 * 4**k for k in range(8)])
    r = Road("C", 20.0)
    # G(f) = Gd(n0)·n0²·V/f²: at f = n0·V = 2 Hz it is Gd(n0)/V
    assert r.psd(np.array([2.0]))[0] == pytest.approx(256e-6 / 20.0)


@pytest.mark.slow
@pytest.mark.parametrize("config", ["modelA", "modelB", "external_fair"])
def test_rms_time_domain_matches_frequency_domain(root, config):
    study = load_study(root / f"configs/{config}.yaml")
    values = {**study.values, **{q.name: q.default for q in study.model.parameters},
              **study.reference.get("optimum", {})}
    values = {k: float(v) for k, v in study.model.normalise(values).items()}
    road = Road("C", 20.0)
    for model, vals in ((Baseline(), study.values), (study.model, values)):
        fr, td = frequency_rms(model, vals, road), time_domain_rms(model, vals, road)
        for k in fr:
            assert td[k] == pytest.approx(fr[k], rel=0.03), (model.name, k)


@pytest.mark.slow
def test_road_objective_optimises_the_rms_it_reports(root):
    """objective.aggregate: road_rms minimises the RMS on the study's road; the
    verified value equals road.frequency_rms and is no worse than the baseline."""
    from dampopt.optimise.runner import optimise

    study = load_study(root / "configs/modelA_road.yaml")
    out = optimise(replace(study, unscreened_starts=4), workers=2, starts=4)
    v = out.verification
    assert v.feasible, v.violations
    values = {**study.values, **dict(zip([t.name for t in study.tuned], out.x)), "Rh": v.derived["Rh"]}
    rms = frequency_rms(study.model, values, study.road)["body_acceleration_rms_m_s2"]
    assert v.objective_value == pytest.approx(rms, rel=2e-3)
    assert v.objective_value <= v.baseline_value
