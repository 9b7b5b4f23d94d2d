"""ISO 8608 road metrics: the frequency-domain RMS values agree with a
time-domain simulation of the free quarter car on a generated road of the same
class within 3 % (record: 40 s after 10 s of settling, 1200 samples a second,
a random-phase multisine every 0.025 Hz over 0.5-30 Hz, seed 0); and the
time domain, now the CasADi fold of ``timedomain.quarter_car_response``,
gives the numbers the NumPy BDF2 loop it replaced gave."""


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


#: time_domain_rms on class C at 20 m/s from the NumPy BDF2 loop (timedomain.simulate_linear, at 7743132)
NUMPY_BDF2 = {
    "baseline": (2.2505995486231556, 1063.4633551088189, 0.01825366184117296),
    "modelA": (2.251446382332679, 1042.2674339219586, 0.01821248439324669),
    "modelB": (3.13952292346876, 1683.976558265749, 0.025489963808899188),
    "external_fair": (1.9890577190766592, 1037.4479483345822, 0.018311654178597533),
}


@pytest.mark.slow
@pytest.mark.parametrize("config", list(NUMPY_BDF2))
def test_time_domain_rms_unchanged_by_the_casadi_fold(root, config):
    """One owner of the time domain: the road's RMS from the CasADi fold
    equals the replaced NumPy loop's to 1e-6 relative (measured ~1e-12)."""
    study = load_study(root / f"configs/{'modelA' if config == 'baseline' else config}.yaml")
    values = {**study.values, **{q.name: q.default for q in study.model.parameters},
              **study.reference.get("optimum", {})}
    values = {k: float(v) for k, v in study.model.normalise(values).items()}
    model, vals = (Baseline(), study.values) if config == "baseline" else (study.model, values)
    td = time_domain_rms(model, vals, Road("C", 20.0))
    assert tuple(td.values()) == pytest.approx(NUMPY_BDF2[config], rel=1e-6)


def test_road_objective_is_the_rms_it_reports(root):
    """objective.aggregate: road_rms minimises the RMS on the study's road: the
    committed optimum's verified value equals road.frequency_rms at its design
    and is no worse than the baseline (test_shipped.py optimises the study)."""
    from dampopt import Result

    study = load_study(root / "configs/modelA_road.yaml")
    r = Result.load(root / "results" / "modelA_road")
    assert r.verified
    rms = frequency_rms(study.model, r.parameters, study.road)["body_acceleration_rms_m_s2"]
    assert r.objective.value == pytest.approx(rms, rel=2e-3)
    assert r.objective.value <= r.objective.baseline_value
