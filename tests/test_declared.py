"""User-defined models: Model A, corrected Model B and embodiment C declared
in YAML equal the built-in models; a declared study runs end to end; bad
model files get one line naming the model file and key."""

import json
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest
from independent import random_model_a, random_model_b

from dampopt import load_study
from dampopt.optimise.runner import optimise
from dampopt.models import ModelA, ModelB, ModelC
from dampopt.config.reader import load_model_file
from dampopt.physics.response import port_response

pytestmark = pytest.mark.slow  # every test here takes seconds (docs/development.md)

FREQS = np.geomspace(0.01, 1000.0, 300)
CASES = [("modelA", ModelA, random_model_a), ("modelB_corrected", lambda: ModelB("corrected"), random_model_b),
         ("modelC", ModelC, random_model_a)]


@pytest.mark.parametrize("file,builtin,sampler", CASES)
def test_declared_equals_builtin(root, file, builtin, sampler):
    declared = load_model_file(root / f"configs/models/{file}.yaml")()
    ref = builtin()
    names = {q.name for q in declared.all_parameters} | {"m1", "m2", "k12", "b12", "k2r"}
    rng = np.random.default_rng(11)
    for _ in range(10):
        p = {k: v for k, v in sampler(rng).items() if k in names and k != "Rh"}
        p = {k: float(v) for k, v in ref.normalise(p).items()}
        assert float(declared.normalise(p)["Rh"]) == pytest.approx(p["Rh"], rel=1e-9)
        Z, T = port_response(declared, p, FREQS)
        Zb, Tb = port_response(ref, p, FREQS)
        np.testing.assert_allclose(Z, Zb, rtol=1e-9, atol=0)
        np.testing.assert_allclose(T, Tb, rtol=1e-9, atol=0)


def test_declared_model_a_study_gives_the_builtin_result(root):
    quick = {"unscreened": 4, "tunnelling": 8}  # the same search for both
    declared = optimise(load_study(root / "configs/modelA_declared.yaml").searching(**quick), workers=1)
    builtin = optimise(load_study(root / "configs/modelA.yaml").searching(**quick), workers=1)
    for m, x in builtin.verification.improvement_pct.items():
        assert declared.verification.improvement_pct[m] == pytest.approx(x, abs=1e-4)
    assert (declared.verification.measured["travel_ratio"].value
            == pytest.approx(builtin.verification.measured["travel_ratio"].value, rel=1e-6))


GOOD = (
    "name: tiny\nparameters:\n  c: {unit: N·s/m, default: 100}\nnormalised: none\nunknowns: [F]\n"
    "equations:\n  - F = c*s*(x2 - x1)\noutputs: {F1: F, F2: F}\n"
)
BAD = {
    "unknown name": (GOOD.replace("c*s*", "cc*s*"), "equations[0]", "unknown name 'cc'"),
    "not square": (GOOD.replace("unknowns: [F]", "unknowns: [F, G]"), "equations", "not square"),
    "nonlinear": (GOOD.replace("F = c*s*(x2 - x1)", "F*F = c*s*(x2 - x1)"), "equations", "not linear"),
    "not passive": (GOOD.replace("default: 100", "default: 100, sign: any").replace("F = c*s", "F = -c*s"),
                    "equations", "not passive"),
    "misspelt key": (GOOD.replace("unknowns:", "unkowns:"), "unkowns", "did you mean 'unknowns'"),
    "missing output": (GOOD.replace("{F1: F, F2: F}", "{F1: F}"), "outputs.F2", "missing"),
    # a model must say which parameter the quasi-static damping rule fixes, or that none does
    "no normalised": (GOOD.replace("normalised: none\n", ""), "normalised", "missing (required)"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_model_file(tmp_path, case):
    text, key, message = BAD[case]
    (tmp_path / "m.yaml").write_text(text)
    (tmp_path / "s.yaml").write_text("model: m.yaml\ntuned: {c: [10, 1000]}\n"
                                     "objective: {metric: relative_position, band_hz: [12, 16]}\n")
    r = subprocess.run([sys.executable, "-m", "dampopt", "run", "s.yaml"], cwd=tmp_path,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in r.stderr
    assert "m.yaml" in lines[0] and f": {key}:" in lines[0] and message in lines[0], lines[0]
    assert not (tmp_path / "runs").exists()


def test_dashpot_tuned_away_from_b12_is_flagged_not_fair(tmp_path):
    """A plain dashpot c·s declared with ``normalised: none`` escapes the
    quasi-static damping rule; tuned over [10, 1000] its damping moves away
    from b12 (damping buys wheel control) and the result says it is not fair."""
    (tmp_path / "m.yaml").write_text(GOOD)
    (tmp_path / "s.yaml").write_text("model: m.yaml\ntuned: {c: [10, 1000]}\n"
                                     "multistart: {starts: 2, unscreened: 2, tunnelling: 2}\n"
                                     "objective: {metric: relative_position, band_hz: [12, 16]}\n")
    r = subprocess.run([sys.executable, "-m", "dampopt", "run", "s.yaml", "--quiet"], cwd=tmp_path,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    res = json.loads((tmp_path / "runs" / "s" / "result.json").read_text())
    c = res["parameters"]["c"]
    assert res["quasi_static_damping_Ns_per_m"] == pytest.approx(c, rel=1e-9)  # the dashpot is the absorber
    assert abs(c - 500.0) > 1.0
    assert res["fair"] is False and "quasi-static damping" in res["fairness"]["reasons"][0]
    assert "fair: NO" in r.stdout
