"""The Python API (issue 13, item 1): a Study from YAML or a dict, validated
overrides, optimise/evaluate into a Result that saves, reads back and plots
itself; importing dampopt chooses no matplotlib backend; every committed
result.json satisfies the Result schema (the contract)."""

import json
import re
import os
import subprocess
import sys

import numpy as np
import pytest

from dampopt import ConfigError, OutputFolderError, Result, Study, Sweep
from dampopt.config.reference import result_json_schema

QUICK = {"multistart.starts": 2, "multistart.unscreened": 2, "multistart.tunnelling": 0}


@pytest.fixture(scope="module")
def modelA():
    from conftest import ROOT
    return Study.from_yaml(ROOT / "configs" / "modelA.yaml")


def test_from_yaml_and_from_dict_are_the_same_study(modelA, root):
    from dampopt.config import read_yaml_file

    raw = read_yaml_file(root / "configs" / "modelA.yaml")
    other = Study.from_dict(raw, base_dir=root / "configs")
    assert other.spec.values == modelA.spec.values and other.spec.tuned == modelA.spec.tuned
    assert other.canonical() == modelA.canonical()
    assert modelA.tuned["mL"] == (0.0, 0.5)


def test_overrides_are_validated_like_the_yaml(modelA):
    assert modelA.with_overrides({"tuned.mL.upper": 1.0}).tuned["mL"] == (0.0, 1.0)
    assert modelA.with_overrides({"grid": {"points": 50}}).spec.grid.points == 50
    assert modelA.spec.grid.points == 100  # the original is unchanged
    with pytest.raises(ConfigError, match=r"grid\.points: expected a value <= 20000"):
        modelA.with_overrides({"grid.points": 100000000})
    with pytest.raises(ConfigError, match="passes through"):
        modelA.with_overrides({"grid.points.x": 1})
    with pytest.raises(ConfigError, match=r"mL\.uper: unknown key \(did you mean 'upper'\?\)"):
        modelA.with_overrides({"tuned.mL.uper": 1.0})


@pytest.mark.slow
def test_evaluate_gives_a_typed_result_that_plots_onto_given_axes(modelA):
    from matplotlib.figure import Figure

    r = modelA.evaluate("thesis")
    assert r.mode == "evaluate" and r.fair and r.passive.passive
    assert r.objective.metric == "relative_position" and r.objective.value < r.objective.baseline_value
    assert r.improvement_pct["relative_position"] == pytest.approx(100 * (1 - r.objective.value
                                                                          / r.objective.baseline_value))
    ax = Figure().subplots()
    assert r.plot("relative_position", ax=ax) is ax and len(ax.lines) == 2
    assert r.plot("travel").get_ylabel().startswith("|XL")
    with pytest.raises(ValueError, match="no plot 'body_acceleration'"):
        r.plot("body_acceleration")  # a grounded study has no body
    same = modelA.evaluate({k: r.parameters[k] for k in r.tuned})
    assert same.objective.value == r.objective.value


@pytest.mark.slow
def test_optimise_save_load_round_trip(modelA, tmp_path):
    r = modelA.with_overrides(QUICK).optimise(workers=1)
    assert r.mode == "optimise" and r.verified and len(r.starts) == 4
    assert r.starts.columns[:3] == ["start", "status", "success"]
    assert r.basins_table[0]["converged_objective"] == pytest.approx(r.objective.value, rel=1e-12)
    folder = r.save(tmp_path / "res")
    names = {p.name for p in folder.iterdir()}
    assert {"result.json", "starts.csv", "relative_position.png", "travel.png", ".dampopt-manifest.json"} <= names
    back = Result.load(folder)
    assert back.to_dict() == r.to_dict() == json.loads((folder / "result.json").read_text())
    assert back.schema_version == 1
    # a loaded result plots: its recorded study re-evaluated at its design draws what the run drew
    for kind in r.plot_kinds:
        ran, loaded = r.plot(kind).lines, back.plot(kind).lines
        assert len(ran) == len(loaded) and all(np.array_equal(a.get_xydata(), b.get_xydata())
                                               for a, b in zip(ran, loaded)), kind
    assert back.plot_kinds == r.plot_kinds and back.starts == r.starts  # starts.csv read back
    (folder / "mine.txt").write_text("mine")
    with pytest.raises(OutputFolderError, match="did not write"):
        r.save(folder)  # dampopt never replaces what it did not write


def test_every_committed_result_json_satisfies_the_result_schema(root):
    import jsonschema

    validator = jsonschema.Draft202012Validator(result_json_schema())
    files = sorted(root.glob("results/**/result.json"))
    assert len(files) >= 30
    for f in files:
        doc = json.loads(f.read_text())
        typed = Result.of(doc)  # the typed form reads every section, to the bottom, and writes it back unchanged
        assert typed.to_dict() == doc, f
        validator.validate(doc)
        assert isinstance(typed.verification.validity, dict) and all(isinstance(b.starts, int) for b in typed.basins)


def test_a_committed_result_loads_and_plots(root):
    back = Result.load(root / "results" / "modelB_relaxed")
    assert back.study_config is not None and "dynamic_stiffness" in back.plot_kinds
    from matplotlib.figure import Figure  # (no backend chosen: see the test below)

    ax = back.plot("relative_position", ax=Figure().subplots())
    assert len(ax.lines) == 2  # the design and the baseline
    assert back.verification.exchange is not None and back.verification.exchange.converged
    assert len(back.starts) == back.multistart.starts


@pytest.mark.slow
def test_importing_dampopt_chooses_no_matplotlib_backend():
    code = ("import pkgutil, importlib, sys, matplotlib, dampopt\n"
            "for m in pkgutil.walk_packages(dampopt.__path__, 'dampopt.'):\n"
            "    if not m.name.rsplit('.', 1)[-1].startswith(('_', 'lib')): importlib.import_module(m.name)  # lib*: the KKT solver, not Python\n"
            "assert 'matplotlib.pyplot' not in sys.modules, 'pyplot imported'\n"
            "assert matplotlib.rcParams._get_backend_or_none() is None, matplotlib.rcParams['backend']\n")
    env = {k: v for k, v in os.environ.items() if k != "MPLBACKEND"}
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stderr[-500:]


@pytest.mark.slow
def test_the_example_runs(root, tmp_path):
    """examples/thesis_workflow.py, the Python workflow the README shows, runs as written."""
    r = subprocess.run([sys.executable, str(root / "examples" / "thesis_workflow.py"), str(tmp_path), "--quick"],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-800:]
    assert "dampopt" in r.stdout and (tmp_path / "comparison.png").stat().st_size > 10_000
    assert (tmp_path / "modelA" / "result.json").exists()


@pytest.mark.slow
def test_sweep_runs_and_reads_back_from_python(root, tmp_path):
    import shutil

    shutil.copy(root / "configs" / "modelA.yaml", tmp_path / "modelA.yaml")
    (tmp_path / "s.yaml").write_text("sweep: small\nbase: modelA.yaml\nmode: evaluate\n"
                                     "axes:\n  - {key: fixed.m2, values: [27, 30, 33]}\n")
    sweep = Sweep.from_yaml(tmp_path / "s.yaml")
    assert sweep.name == "small" and len(sweep) == 3
    res = sweep.run(tmp_path / "out", workers=1)
    table = res.table
    assert [r["fixed.m2"] for r in table] == [27, 30, 33] and all(r["status"] == "done" for r in table)
    thesis = Study.from_yaml(root / "configs" / "modelA.yaml").evaluate("thesis")
    assert table[1]["objective"] == pytest.approx(thesis.objective.value, rel=1e-12)  # m2 = 30 is the base
    assert res.results()[1].parameters["m2"] == 30
    assert res.plot_improvement("fixed.m2").get_xlabel() == "fixed.m2"
    again = Sweep.load(tmp_path / "out")
    assert again.table == table


@pytest.mark.parametrize("call, message", [
    (lambda s: s.characterise(points=1), "points: expected an integer from 2 to 20000, got int 1"),
    (lambda s: s.characterise(amplitudes_m=(0.005, -0.01)), "amplitudes_m[1]: expected a finite number > 0"),
    (lambda s: s.characterise(freq_range_hz=(10.0, 1.0)), "freq_range_hz: expected [low, high] with low < high"),
    (lambda s: s.sensitivity(points=10**6), "points: expected an integer from 2 to 20000"),
])
def test_analyses_refuse_bad_arguments_before_any_work(modelA, call, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        call(modelA)


def test_a_sweep_refuses_an_executor_it_cannot_use(root, tmp_path):
    sweep = Sweep.from_yaml(root / "configs/sweeps/modelA_mass_travel.yaml")
    with pytest.raises(TypeError, match="Sweep.run: executor: expected .local."):
        sweep.run(tmp_path / "out", executor=5)
    assert not (tmp_path / "out").exists()
