"""Road events (physics/events.py) against an independent integration.

The reference is this file's own state space of the free quarter car, reduced
by hand from Model A's root equations (models/monotube.py, the default
layout: lower gas spring, massless dividing piston, one radial decoupler on
the bottom chamber), integrated by SciPy's ``solve_ivp`` (DOP853, rtol 1e-10,
atol 1e-13 of each state's scale), with its own metric code. With δ = x2 − x1:

    PB − PT = Rh·s·Vh            Ap·PB + kB·YB = 0            VL = AL·XL
    PB − PL = (IL·s² + RL·s)·VL  CL·PL = VL                   IL = mL/AL²
    (Ap − Ar)·δ = Vh             Ap·(δ + YB) = Vh + VL

so YB = −Ap·PB/kB, Vh = (Ap − Ar)·δ, and the bottom chamber gives
PB = kB·(Ar·δ − VL)/Ap²; PT = PB − Rh·(Ap − Ar)·δ'. The force on both ports,
F = Ap·PB − (Ap − Ar)·PT = Ar·PB + Rh·(Ap − Ar)²·δ' (resisting compression),
and the decoupler's fluid parcel IL·VL'' = PB − VL/CL − RL·VL'. The car:

    m1·x1'' = k12·(x2 − x1) + F
    m2·x2'' = k12·(x1 − x2) + k2r·(xr − x2) − F

states (x1, x1', x2, x2', VL, VL'), X_L = VL/AL. The baseline is F = b12·δ'.
"""

import json

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from dampopt import load_study
from dampopt.models import Baseline
from dampopt.physics import events
from dampopt.physics.timedomain import parameter_vector

G = 9.80665


def designs(root):
    """(name, model, values): Model A at its thesis design (Table 4-1) and at
    the road study's optimum (results/modelA_road), and the baseline."""
    study = load_study(root / "configs/modelA.yaml")
    thesis = {k: float(v) for k, v in study.model.normalise({**study.values, **study.reference["optimum"]}).items()}
    road = json.loads((root / "results/modelA_road/result.json").read_text())["parameters"]
    vehicle = {k: study.values[k] for k in ("m1", "m2", "k12", "b12", "k2r")}
    return [("thesis", study.model, thesis), ("road_optimum", study.model, road), ("baseline", Baseline(), vehicle)]


def force_and_decoupler(v, z):
    """The absorber's force F (N) and the parcel's IL·VL'' (N/m²) at state z
    (or at each column of a 6 × n array of states)."""
    x1, v1, x2, v2, VL, qL = z
    if "AL" not in v:  # the baseline
        return v["b12"] * (v2 - v1), 0.0
    Ap, Ar = v["Ap"], v["Ar"]
    PB = v["kB"] * (Ar * (x2 - x1) - VL) / Ap**2
    F = Ar * PB + v["Rh"] * (Ap - Ar) ** 2 * (v2 - v1)
    return F, PB - VL / v["CL"] - v["RL"] * qL


def reference(v, event, t):
    """States and body acceleration at times t, by solve_ivp from rest, in two
    pieces (the input's second derivative jumps where it ends)."""
    IL = v["mL"] / v["AL"] ** 2 if "AL" in v else 1.0

    def rhs(s, z):
        F, parcel = force_and_decoupler(v, z)
        x1, v1, x2, v2, VL, qL = z
        xr = float(event.xr(np.array(s)))
        return [v1, (v["k12"] * (x2 - x1) + F) / v["m1"],
                v2, (v["k12"] * (x1 - x2) + v["k2r"] * (xr - x2) - F) / v["m2"], qL, parcel / IL]

    scale = np.array([1e-2, 1e-1, 1e-2, 1.0, 1e-5, 1e-3]) * abs(event.height_m) / 0.05
    z, start = [], np.zeros(6)
    for lo, hi in ((0.0, event.input_s), (event.input_s, t[-1])):
        keep = (t >= lo) & (t < hi) if hi < t[-1] else (t >= lo)
        sol = solve_ivp(rhs, (lo, hi), start, method="DOP853", rtol=1e-10, atol=1e-13 * scale, dense_output=True)
        assert sol.success, sol.message
        z.append(sol.sol(t[keep]))
        start = sol.y[:, -1]
    Z = np.concatenate(z, axis=1)
    F = force_and_decoupler(v, Z)[0]
    a1 = (v["k12"] * (Z[2] - Z[0]) + F) / v["m1"]
    return Z, a1


def reference_metrics(v, event, t):
    """This file's own metrics of the reference on the samples t: peaks over
    samples, the RMS by the trapezoidal rule, contact loss and settling time
    from crossings interpolated linearly between samples."""
    Z, a1 = reference(v, event, t)
    xr = event.xr(t)
    load = v["k2r"] * (xr - Z[2])
    force = (v["m1"] + v["m2"]) * G + load
    a, b, dt = force[:-1], force[1:], np.diff(t)
    with np.errstate(divide="ignore", invalid="ignore"):  # a = b where neither crosses: not selected
        share = np.select([(a <= 0) & (b <= 0), (a <= 0) & (0 < b), (b <= 0) & (0 < a)],
                          [dt, dt * a / (a - b), dt * b / (b - a)], 0.0)
    lost = np.cumsum(share)[-1]  # summed in order, as a loop would
    peak = np.max(np.abs(a1))
    above = np.nonzero(np.abs(a1) > 0.02 * peak)[0]
    j = above[-1]
    g = np.abs(a1) - 0.02 * peak
    settling = t[j] + (t[j + 1] - t[j]) * g[j] / (g[j] - g[j + 1])
    out = {"body_acceleration_peak_m_s2": peak, "tyre_load_peak_N": np.max(np.abs(load)),
           "tyre_load_rms_N": np.sqrt(np.trapezoid(load**2, t) / (t[-1] - t[0])), "contact_loss_s": lost,
           "suspension_travel_peak_m": np.max(np.abs(Z[2] - Z[0])), "settling_time_s": settling}
    if "AL" in v:
        out["XL_peak_m"] = np.max(np.abs(Z[4] / v["AL"]))
    return out


def test_profiles_and_their_rates():
    """The documented defaults; xr continuous with its analytic rate (against
    a central difference), 0 before the event, H (step) or 0 after it."""
    by = {e.name: e for e in events.DEFAULT_EVENTS}
    assert [(e.height_m, e.length_m, e.speed_m_s) for e in by.values()] == [
        (0.05, 0.5, 10.0), (-0.05, 0.5, 10.0), (0.02, 0.1, 10.0), (0.01, 0.05, 10.0)]
    for e in by.values():
        dt = 1e-7
        t = np.linspace(-0.01, 2 * e.input_s, 2001)
        t = t[(np.abs(t) > 2 * dt) & (np.abs(t - e.input_s) > 2 * dt)]  # not across the corners of xr''
        assert np.allclose(e.xr_rate(t), (e.xr(t + dt) - e.xr(t - dt)) / (2 * dt), rtol=1e-5,
                           atol=1e-6 * abs(e.height_m) / e.input_s)
        assert e.xr(np.array([-1.0]))[0] == 0.0
        assert e.xr(np.array([e.input_s + 1]))[0] == (e.height_m if e.shape is events.Shape.STEP else 0.0)
    assert np.max(by["bump"].xr(np.linspace(0, 0.05, 1001))) == pytest.approx(0.05)
    assert np.min(by["pothole"].xr(np.linspace(0, 0.05, 1001))) == pytest.approx(-0.05)


def test_grid_halves_with_the_step():
    """The free steps are a fixed multiple of the input's, so that halving
    the step halves them all; the samples span the window."""
    e = events.DEFAULT_EVENTS[3]
    (h1, _), (H1, _) = e.grid(e.default_step_s)[0]
    (h2, _), (H2, _) = e.grid(e.default_step_s / 2)[0]
    assert (h2, H2) == pytest.approx((h1 / 2, H1 / 2)) and H1 == pytest.approx(events.FREE_STEP_S)
    t = e.grid(e.default_step_s)[1]
    assert t[0] == 0 and e.window_s <= t[-1] < e.window_s + H1 and np.all(np.diff(t) > 0)


def test_metric_function_equals_the_simulation(root):
    """The symbolic Function and the numeric simulation are one code path
    (a short window and a coarse step, to keep it fast)."""
    _, model, values = designs(root)[0]
    e = events.RoadEvent(name="short", shape=events.Shape.BUMP, height_m=0.05, length_m=0.5, window_s=0.5)
    run = events.simulate(model, values, e, step_s=5e-4, half_step=False)
    F = events.metric_function(model, e, step_s=5e-4)
    out = F(p=parameter_vector(model, values))
    assert F.name_out() == list(events.metric_names(model)) == list(run.metrics)
    for k, v in run.metrics.items():
        assert float(out[k]) == pytest.approx(v, rel=1e-12, abs=1e-15)


@pytest.mark.slow
@pytest.mark.parametrize("event", events.DEFAULT_EVENTS, ids=lambda e: e.name)
def test_event_metrics_match_an_independent_integration(root, event):
    """Every metric agrees with the reference to 1e-4 relative at a quarter
    of the default step (the BDF2 error falls as h²; at the default step it
    is below 5e-4)."""
    for name, model, values in designs(root):
        run = events.simulate(model, values, event, step_s=event.default_step_s / 4, half_step=False)
        ref = reference_metrics(values, event, run.t)
        assert set(ref) == set(run.metrics)
        for k in ref:
            assert run.metrics[k] == pytest.approx(ref[k], rel=1e-4, abs=1e-12), (name, k)


@pytest.mark.slow
def test_half_step_difference_is_small(root):
    """At the default step each metric moves by under 1e-3 relative when the
    step is halved (measured ≤ 3.7e-4), and is within 1e-3 of the reference
    (measured ≤ 4.3e-4). The difference is ≈ 3/4 of the BDF2 error for most
    metrics (the error falls as h²); it is no bound: where a peak falls on the
    free-vibration samples the sampling and integration errors can cancel
    (the step's peak suspension travel: error 1.7e-5, difference 7.6e-8)."""
    for name, model, values in designs(root)[::2]:
        for event in events.DEFAULT_EVENTS:
            run = events.simulate(model, values, event)
            ref = reference_metrics(values, event, run.t)
            for k, v in run.metrics.items():
                assert abs(run.half_step_difference[k]) <= 1e-3 * abs(v), (name, event.name, k)
                assert abs(v - ref[k]) <= 1e-3 * abs(v), (name, event.name, k)


@pytest.mark.slow
def test_exact_derivatives_match_finite_differences(root):
    """The metric Function's Jacobian against central differences in the
    vehicle and absorber parameters (bump, a 4 s window)."""
    _, model, values = designs(root)[0]
    e = events.RoadEvent(name="bump4", shape=events.Shape.BUMP, height_m=0.05, length_m=0.5, window_s=4.0)
    F = events.metric_function(model, e)
    p0 = np.array(parameter_vector(model, values)).ravel()
    J = F.jacobian()
    jac = np.vstack([np.array(block) for block in J(p0, *F(p0))])
    names = list(model.symbols)
    metrics = np.array([float(v) for v in F(p0)])

    def central(i, rel):
        up, down = p0.copy(), p0.copy()
        up[i] += rel * p0[i]
        down[i] -= rel * p0[i]
        return (np.array([float(v) for v in F(up)]) - np.array([float(v) for v in F(down)])) / (2 * rel * p0[i])

    for name in ("m1", "k2r", "Ap", "kB", "RL", "Rh"):
        i = names.index(name)
        # two steps: at 1e-5 the weakest sensitivities meet the simulation's
        # rounding; at 1e-4 the settling time's interpolated crossing can pass
        # a sample, where its derivative jumps (it is piecewise smooth)
        fds = [central(i, 1e-4), central(i, 1e-5)]
        for k in range(len(metrics)):
            exact, s = jac[k, i], 1e-6 * abs(metrics[k] / p0[i])  # s: each metric per unit parameter
            assert any(exact == pytest.approx(fd[k], rel=1e-4, abs=s) for fd in fds), (name, F.name_out(k), exact, fds)
