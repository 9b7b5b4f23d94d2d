"""Sensitivities (thesis Eq. 2.5) from exact derivatives agree with central
differences of the same responses, Rh re-derived at every perturbed point."""

import json
import subprocess
import sys

import numpy as np
import pytest

from dampopt import load_study
from dampopt.physics.sensitivity import SensitivityFunctions

pytestmark = pytest.mark.slow  # every test here takes seconds (docs/development.md)


@pytest.mark.parametrize("config", ["modelA", "modelB", "embodiments/modelH"])
def test_ad_matches_central_differences(root, config):
    study = load_study(root / f"configs/{config}.yaml")
    fns = SensitivityFunctions(study)
    x = np.array([study.reference.get("optimum", {}).get(n, study.values[n]) for n in fns.names])
    x = np.where(x > 0, x, 0.3)  # mL = 0 has no elasticity to check
    f = np.linspace(0.5, 30, 60)
    sens = fns.evaluate(x, f)
    h = 1e-5
    for i in range(len(x)):
        up, dn = x.copy(), x.copy()
        up[i] *= 1 + h
        dn[i] *= 1 - h
        fd = (np.log(fns.magnitudes(up, f)) - np.log(fns.magnitudes(dn, f))) / (
            np.log(1 + h) - np.log(1 - h))
        np.testing.assert_allclose(sens.values["F"][i], fd[0], rtol=1e-4, atol=1e-7)
        if "XL" in sens.values and fns.n_travel == 1:
            np.testing.assert_allclose(sens.values["XL"][i], fd[1], rtol=1e-4, atol=1e-7)


def test_model_a_summary_against_section_5_3_2(root, tmp_path):
    """Among the decoupler parameters (AL, CL, mL, RL), decoupler area and mass
    move F and XL most (the thesis' finding); the command writes its outputs."""
    r = subprocess.run([sys.executable, "-m", "dampopt", "sensitivity", root / "configs/modelA.yaml",
                        "--out", tmp_path / "s"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    summary = json.loads((tmp_path / "s" / "summary.json").read_text())["summary"]
    for q in ("F", "XL"):
        size = {n: max(abs(summary[q][n]["min"]), abs(summary[q][n]["max"])) for n in ("AL", "CL", "mL", "RL")}
        assert sorted(size, key=size.get)[-2:] in (["mL", "AL"], ["AL", "mL"])
    assert (tmp_path / "s" / "summary_F.png").exists() and (tmp_path / "s" / "sensitivity.csv").exists()


def test_the_api_gives_what_the_command_writes(root, tmp_path):
    """``Study.sensitivity`` computes first; its summary is the command's
    summary.json, and it plots onto a given Axes."""
    from matplotlib.figure import Figure

    from dampopt import Study

    sens = Study.from_yaml(root / "configs/modelA.yaml").sensitivity("thesis", points=50)
    assert len(sens.table) == 50 and sens.quantities == ["F", "F/s", "XL"]
    ax = Figure().subplots()
    assert sens.plot("XL", ax=ax) is ax and len(ax.lines) == len(sens.parameters)
    with pytest.raises(ValueError, match="no quantity"):
        sens.plot("G")
    sens.save(tmp_path / "s")
    written = json.loads((tmp_path / "s" / "summary.json").read_text())
    assert written["summary"] == json.loads(json.dumps(sens.to_dict()["summary"]))
    assert len((tmp_path / "s" / "sensitivity.csv").read_text().splitlines()) == 51
