"""Embodiments C-I (thesis Sections 4.2, 4.6): each against an independent
first-principles NumPy solve, passive, with the baseline's quasi-static
damping, reducing to Model A in its limit, and optimisable."""

import numpy as np
import pytest
from independent import model_a_solve, monotube_solve, random_model_a

from dampopt.optimise.runner import optimise
from dampopt.models import MODELS
from dampopt.config.reader import parse_study
from dampopt.physics.response import port_response

pytestmark = pytest.mark.slow  # every test here takes seconds (docs/development.md)

FREQS = np.geomspace(0.01, 1e4, 300)
BOTTOM = ("bottom", "AL", "mL", "RL", "CL", None)
SECOND = ("bottom", "AL2", "mL2", "RL2", "CL2", None)

# model → (extra random parameters, layout of the independent solve)
EMBODIMENTS = {
    "modelA": (lambda r: {}, {}),
    "modelC": (lambda r: {}, {"lower_gas": False}),
    "modelD": (lambda r: {"Rk": 10 ** r.uniform(6, 12)}, {"decouplers": (BOTTOM[:5] + ("Rk",),)}),
    "modelE": (lambda r: {"mB": r.uniform(0, 1)}, {"mB": "mB"}),
    "modelF": (lambda r: {}, {"decouplers": (("top",) + BOTTOM[1:],)}),
    "modelG": (lambda r: {"kT": 10 ** r.uniform(1, 4)}, {"lower_gas": False, "upper_gas": True}),
    "modelH": (lambda r: {"AL2": 10 ** r.uniform(-3, -1), "mL2": r.uniform(0, 0.5),
                          "RL2": 10 ** r.uniform(3, 8), "CL2": 10 ** r.uniform(-9, -2)},
               {"decouplers": (BOTTOM, SECOND)}),
    "modelI": (lambda r: {"kT": 10 ** r.uniform(1, 4)}, {"upper_gas": True}),
}


def random_params(name, rng):
    extra, _ = EMBODIMENTS[name]
    model = MODELS[name]()
    while True:
        p = random_model_a(rng)
        p.update(extra(rng))
        p = {k: v for k, v in p.items() if k in {q.name for q in model.all_parameters} | set("m1 m2 k12 b12 k2r".split())}
        p = {k: float(v) for k, v in model.normalise({k: v for k, v in p.items() if k != "Rh"}).items()}
        if p["Rh"] > 0:
            return model, p


def independent(name, p, freqs, x1=0.0, x2=1.0):
    layout = dict(EMBODIMENTS[name][1])
    if layout.get("mB"):
        layout["mB"] = p["mB"]
    return monotube_solve(p, freqs, x1=x1, x2=x2, **layout)


@pytest.mark.parametrize("name", sorted(EMBODIMENTS))
def test_matches_independent_solve_is_passive_and_keeps_b12(name):
    rng = np.random.default_rng(sum(map(ord, name)))
    for _ in range(10):
        model, p = random_params(name, rng)
        Z, T = port_response(model, p, FREQS)
        cols = []
        for k, (x1, x2) in enumerate([(1.0, 0.0), (0.0, 1.0)]):
            F1, F2, XL = independent(name, p, FREQS, x1, x2)
            np.testing.assert_allclose(Z[0, k], F1, rtol=1e-9, atol=1e-9 * np.abs(F1).max())
            np.testing.assert_allclose(Z[1, k], F2, rtol=1e-9, atol=1e-9 * np.abs(F2).max())
            np.testing.assert_allclose(T[k], XL, rtol=1e-9, atol=1e-9 * np.abs(XL).max())
            cols.append((F1, F2))
        # two-port passivity from the independent solve: f = [−F1, F2] = G·[X1, X2]
        G = np.stack([np.stack([-cols[0][0], -cols[1][0]], -1), np.stack([cols[0][1], cols[1][1]], -1)], -2)
        lam = np.linalg.eigvalsh((G - np.conj(np.swapaxes(G, 1, 2))) / 2j)
        assert np.all(lam[:, 0] >= -1e-9 * np.abs(lam).max(axis=1)), f"{name} delivers power"
        _, F2, _ = independent(name, p, np.array([1e-6]))
        assert F2.imag[0] / (2 * np.pi * 1e-6) == pytest.approx(p["b12"], rel=1e-5)


# model → (parameter changes that take it to Model A, with Rh given explicitly)
LIMITS = {
    "modelC": lambda p: ({}, {"kB": 1e15}),                 # A with a rigid gas spring is C
    # no leakage: Rk a million times the parcel's impedance at the top test frequency
    "modelD": lambda p: ({"Rk": 1e6 * (p["mL"] / p["AL"] ** 2 * 2 * np.pi * 1000 + p["RL"])}, {}),
    "modelE": lambda p: ({"mB": 0.0}, {}),                  # massless dividing piston
    "modelF": lambda p: ({"Rh": 0.0}, {"Rh": 0.0}),         # open orifice: one chamber, location irrelevant
    "modelG": lambda p: ({"Rh": 0.0, "kT": p["kB"] * (p["Ap"] - p["Ar"]) ** 2 / p["Ap"] ** 2}, {"Rh": 0.0}),
    "modelH": lambda p: ({"AL2": 1e-9}, {}),                 # second decoupler area → 0
    "modelI": lambda p: ({"kT": 1e15}, {}),                  # rigid upper gas spring
}


@pytest.mark.parametrize("name", sorted(LIMITS))
def test_reduces_to_model_a_in_its_limit(name):
    rng = np.random.default_rng(7)
    f = np.geomspace(0.1, 1000, 200)
    for _ in range(5):
        model, p = random_params(name, rng)
        p.setdefault("kB", 9882.7)
        p.setdefault("kT", 5000.0)
        change, change_a = LIMITS[name](p)
        q = {**p, **change}
        pa = {**{k: v for k, v in p.items() if k in {x.name for x in MODELS["modelA"]().all_parameters}
                 or k in ("m1", "m2", "k12", "b12", "k2r")}, **change_a}
        Z, _ = port_response(model, q, f)
        D_a, _ = model_a_solve(pa, f)
        np.testing.assert_allclose(Z[1, 1], D_a, rtol=1e-5)


@pytest.mark.parametrize("name", ["modelC", "modelD", "modelE", "modelF", "modelG", "modelH", "modelI"])
def test_optimisable_like_model_a(name):
    model = MODELS[name]()
    tuned = {k: v for k, v in {"AL": [0.001, 0.1], "Ap": [7e-4, 0.004], "Ar": [2e-5, 0.001],
                                "CL": [2e-10, 0.02], "mL": [0, 0.5], "RL": [150, 4e8],
                                "kB": [10, 10000], "kT": [10, 10000]}.items()
             if k in {q.name for q in model.parameters}}
    study = parse_study({"model": name, "tuned": tuned,
                         "objective": {"metric": "relative_position", "band_hz": [12, 16]},
                         "constraints": {"travel_ratio": {"limit": 2}, "rod_area": {"k": 0.625}},
                         "multistart": {"starts": 4, "seed": 1, "unscreened": 4, "tunnelling": 8}})
    out = optimise(study, workers=2)
    v = out.verification
    assert v.feasible, v.violations
    assert v.passive["passive"]
    # the reported improvement, recomputed from the independent solve on a denser grid
    p = {**study.values, **dict(zip([t.name for t in study.tuned], out.x)), "Rh": v.derived["Rh"],
         "k12": v.derived["coil_spring"]}  # the coil spring of the static-stiffness rule
    f = np.linspace(12, 16, 4001)
    _, D, _ = independent(name, p, f)
    s = 2j * np.pi * f
    H = lambda D: np.abs(p["k2r"] / (p["m2"] * s**2 + p["k12"] + p["k2r"] + D) - 1)
    ours = 100 * (1 - H(D).max() / H(p["b12"] * s).max())
    assert v.improvement_pct["relative_position"] == pytest.approx(ours, abs=0.02)
