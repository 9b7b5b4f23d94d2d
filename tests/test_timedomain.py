"""The dynamometer rig simulated in the time domain (BDF2 on the root
equations) agrees with the frequency response for linear models, within 1 %
(the issue's bound; measured ~1e-4)."""

import json

import numpy as np
import pytest

from dampopt import Study, load_study
from dampopt.physics.timedomain import Dyno, NoSteadyState, frequency_domain_fv

FREQS = np.array([1.0, 6.0, 12.7, 20.0, 32.0])


@pytest.mark.parametrize("config", ["modelA", "modelB", "embodiments/modelE", "external"])
def test_time_domain_fv_matches_frequency_domain(root, config):
    study = load_study(root / f"configs/{config}.yaml")
    values = {**study.values, **{q.name: q.default for q in study.model.parameters},
              **study.reference.get("optimum", {})}
    values = {k: float(v) for k, v in study.model.normalise(values).items()}
    for a in (0.005, 0.010):
        v, F_time = Dyno(study.model, values).force_at_peak_velocity(a, FREQS)
        v_f, F_freq = frequency_domain_fv(study.model, values, a, FREQS)
        np.testing.assert_allclose(v, v_f, rtol=1e-12)
        np.testing.assert_allclose(F_time, F_freq, rtol=0.01)


@pytest.mark.slow
def test_characterise_writes_table_and_plots(root, tmp_path):
    from matplotlib.figure import Figure

    c = Study.from_yaml(root / "configs/modelA.yaml").characterise("thesis", points=4, nonlinear_points=3)
    assert c.curves.max_relative_difference < 0.01 and len(c.fv) == 2 * 4 and len(c.fv_nonlinear) == 3
    ax = Figure().subplots()
    for kind in c.plot_kinds:  # each F–v plot onto a given Axes
        assert c.plot(kind, ax=ax) is ax and ax.lines
        ax.clear()
    c.save(tmp_path / "c")
    res = json.loads((tmp_path / "c" / "result.json").read_text())
    assert res["dynamometer"]["max_relative_difference_time_vs_frequency"] == c.curves.max_relative_difference
    assert "force_velocity.png" in res["plots"] and res["orifice"]["opening_velocity"] > 0
    rows = (tmp_path / "c" / "fv.csv").read_text().strip().splitlines()
    assert len(rows) == 1 + 2 * 4
    assert len((tmp_path / "c" / "fv_nonlinear.csv").read_text().strip().splitlines()) == 1 + 3
    for name in ("force_velocity.png", "dynamic_stiffness.png", "dynamic_damping.png", "travel.png", "result.json",
                 "force_velocity_nonlinear.png", "force_velocity_semi_active.png", "control_signal.png"):
        assert (tmp_path / "c" / name).exists()


def test_published_model_b_has_no_steady_state_on_the_rig(root):
    """The published equations deliver power: on the rig their internal
    dynamics grow without bound, which the frequency response cannot show."""
    study = load_study(root / "configs/modelB_published.yaml")
    values = {**study.values, **study.reference["optimum"]}
    values = {k: float(v) for k, v in study.model.normalise(values).items()}
    with pytest.raises(NoSteadyState, match="unstable"):
        Dyno(study.model, values).force_at_peak_velocity(0.005, np.array([1.0]))


def test_published_model_b_poles_are_unstable_corrected_stable(root):
    """Why: the rig's characteristic polynomial det A(s) has right-half-plane
    roots for the published equations, none for the corrected ones."""
    for config, unstable in (("modelB_published", True), ("modelB", False)):
        study = load_study(root / f"configs/{config}.yaml")
        values = {**study.values, **study.reference["optimum"]}
        values = {k: float(v) for k, v in study.model.normalise(values).items()}
        M, _ = study.model.transfer_polys(values)
        roots = np.roots([float(c) for c in M][::-1])
        assert (roots.real.max() > 0) == unstable


def test_periodic_state_is_where_stepping_from_rest_ends(root):
    """The linear rig's periodic state, solved for directly, is the state
    that stepping the same recurrence from rest settles to."""
    from dampopt.physics.timedomain import _BDF2
    study = load_study(root / "configs/modelA.yaml")
    values = {k: float(v) for k, v in study.model.normalise({**study.values, **study.reference["optimum"]}).items()}
    dyno = Dyno(study.model, values)
    steps, f = 200, 12.7
    h = 1 / (f * steps)
    t = (np.arange(steps) + 1) * h
    b = np.outer(0.005 * np.sin(2 * np.pi * f * t), dyno.m["B"][0][:, 1])  # the stroke's own term only
    bdf = _BDF2(dyno.m["A"], h)
    direct = bdf.periodic_state(b)
    state = np.zeros(4 * bdf.n)
    for _ in range(3000):
        start = state
        for bj in b:
            state = bdf.T @ state + bdf.E @ bj
        if np.max(np.abs(state - start)) <= 1e-13 * np.max(np.abs(state)):
            break
    np.testing.assert_allclose(direct, state, rtol=1e-8, atol=1e-12 * np.max(np.abs(state)))
