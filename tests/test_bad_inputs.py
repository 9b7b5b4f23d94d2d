"""Nothing lost, nothing bad accepted (issue 12): explicit regression cases.

Every bad input below is refused by the command line with exit status 2 and
exactly one line on stderr (``dampopt: FILE: KEY: ...``, at most 300
characters, no traceback), nothing on stdout, before any optimisation work
starts, and with every existing file left byte for byte as it was (no
results folder, no hidden ``.partial`` staging folder). Cases that could
exhaust memory or time run as a subprocess under a time limit (and, on
Linux, an address-space limit of 2 GiB).
"""

from __future__ import annotations

import json
import os
import random
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from dampopt import cli
from refusal import run_cli, tree
from dampopt.config.errors import KINDS
from dampopt.config.reader import load_study
from dampopt.config.yamlfile import load_yaml

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = ROOT / "configs"
MAX_LINE = 300
GIB = 1 << 30


# ----------------------------------------------------------------------------- helpers
def check_refusal(code, out: str, err: str, *needles: str) -> str:
    """Exit 2, one line on stderr ``dampopt: ...`` of at most 300 characters
    containing every needle, no traceback, nothing on stdout."""
    lines = err.strip().splitlines()
    assert "Traceback" not in err, f"exit {code}, traceback {lines[-1][:300]!r}"
    assert code == 2, f"exit {code}, {len(lines)} stderr lines: {err.strip()[:300]!r}"
    assert len(lines) == 1, f"{len(lines)} stderr lines: {err.strip()[:300]!r}"
    line = lines[0]
    assert line.startswith("dampopt: "), line[:300]
    assert len(line) <= MAX_LINE, f"line of {len(line)} characters: {line[:300]!r}..."
    assert out == "", f"stdout: {out[:300]!r}"
    missing = [n for n in needles if n not in (line if n.startswith("/") else words(line))]
    assert not missing, f"line does not name {missing}: {line!r}"
    return line


def words(line: str) -> str:
    """The line without its paths (tmp_path holds the test's name, which may hold a key's)."""
    return " ".join(w for w in line.split() if "/" not in w)


def refused(capsys, argv, *needles: str, seconds: float | None = None) -> str:
    """Run the CLI in-process and check the refusal (optionally within ``seconds``)."""
    t0 = time.perf_counter()
    try:
        code = run_cli(argv)
    except AssertionError:
        capsys.readouterr()
        raise
    elapsed = time.perf_counter() - t0
    out, err = capsys.readouterr()
    line = check_refusal(code, out, err, *needles)
    if seconds is not None:
        assert elapsed < seconds, f"refused after {elapsed:.1f} s (limit {seconds} s)"
    return line


def _limit_memory():  # pragma: no cover - runs in the child
    import resource
    resource.setrlimit(resource.RLIMIT_AS, (2 * GIB, 2 * GIB))


def dampopt(*args, cwd: Path, timeout: float) -> tuple[int, str, str]:
    """``python3 -m dampopt ARGS`` of this tree (not the installed one), under
    a time limit and, on Linux, a 2 GiB address-space limit; the whole
    process group is killed if the limit is reached."""
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src"), "OMP_NUM_THREADS": "1",
           "OPENBLAS_NUM_THREADS": "1", "MPLBACKEND": "Agg"}
    linux = sys.platform.startswith("linux")
    proc = subprocess.Popen([sys.executable, "-m", "dampopt", *map(str, args)], cwd=cwd, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, errors="replace",
                            start_new_session=True, preexec_fn=_limit_memory if linux else None)
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        raise AssertionError(f"not refused within {timeout} s") from None
    return proc.returncode, out, err


def refused_proc(tmp_path: Path, args, *needles: str, timeout: float) -> str:
    before = tree(tmp_path)
    code, out, err = dampopt(*args, cwd=tmp_path, timeout=timeout)
    line = check_refusal(code, out, err, *needles)
    assert tree(tmp_path) == before, "files changed"
    return line


def copy_config(tmp_path: Path, name: str = "modelA.yaml", to: str = "study.yaml") -> Path:
    dst = tmp_path / to
    shutil.copyfile(CONFIGS / name, dst)
    return dst


def mutate(path: Path, change) -> Path:
    """Load ``path``'s YAML, apply ``change(cfg)`` in place, write it back."""
    cfg = load_yaml(path.read_text())  # dampopt's reading: 4.0e8 is a number
    change(cfg)
    path.write_text(yaml.safe_dump(cfg, sort_keys=False))
    return path


def declared(tmp_path: Path) -> tuple[Path, Path]:
    """modelA_declared.yaml and its model file models/modelA.yaml, copied."""
    cfg = copy_config(tmp_path, "modelA_declared.yaml")
    (tmp_path / "models").mkdir()
    model = tmp_path / "models" / "modelA.yaml"
    shutil.copyfile(CONFIGS / "models" / "modelA.yaml", model)
    return cfg, model


def replace_line(path: Path, pattern: str, new: str) -> Path:
    text, n = re.subn(pattern, new, path.read_text(), count=1, flags=re.M)
    assert n == 1, pattern
    path.write_text(text)
    return path


def sweep_file(tmp_path: Path, spec: dict, name: str = "sweep.yaml") -> Path:
    """A sweep file in tmp_path whose base is a copy of configs/modelA.yaml."""
    if not (tmp_path / "modelA.yaml").exists():
        copy_config(tmp_path, "modelA.yaml", "modelA.yaml")
    p = tmp_path / name
    p.write_text(yaml.safe_dump({"sweep": "s", "base": "modelA.yaml", **spec}, sort_keys=False))
    return p


@pytest.fixture
def here(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    return tmp_path


# ----------------------------------------------------------------------------- 1. alias bombs
def billion_laughs(levels: int = 9, width: int = 10) -> str:
    """One flow sequence whose last element expands to width**levels strings."""
    parts = ["&l0 [" + ", ".join(["lol"] * width) + "]"]
    parts += [f"&l{i} [" + ", ".join([f"*l{i - 1}"] * width) + "]" for i in range(1, levels)]
    return "[" + ", ".join(parts) + "]"


@pytest.mark.slow
@pytest.mark.parametrize("where,pattern,key", [
    ("description", r"^description: .*$", "description"),
    ("vehicle", r"^vehicle: .*$", "vehicle"),
    ("reference.source", r"^  source: .*$", "source"),
], ids=["description", "vehicle", "reference.source"])
def test_alias_bomb_refused_quickly(tmp_path, where, pattern, key):
    cfg = copy_config(tmp_path)
    indent = "  " if where == "reference.source" else ""
    replace_line(cfg, pattern, f"{indent}{key}: {billion_laughs()}")
    line = refused_proc(tmp_path, ["run", cfg, "--workers", "1", "--out", tmp_path / "out"], str(cfg), timeout=20)
    assert key in words(line) or "alias" in line.lower(), line


# ----------------------------------------------------------------------------- 2. caps on sizes
BIG = 100_000_000


@pytest.mark.parametrize("config,section,key", [
    ("modelA.yaml", "grid", "points"),
    ("modelA.yaml", "grid", "band_points"),
    ("modelA.yaml", "multistart", "starts"),
    ("modelA.yaml", "multistart", "unscreened"),
    ("modelA.yaml", "multistart", "batch"),
    ("modelA.yaml", "multistart", "tunnelling"),
    ("modelB.yaml", "constraints.harshness", "points"),
])
def test_huge_counts_refused_before_work(here, capsys, no_work, config, section, key):
    def change(c):
        node = c
        for k in section.split("."):
            node = node[k]
        node[key] = BIG
    cfg = mutate(copy_config(here, config), change)
    assert f"{key}: {BIG}" in cfg.read_text()  # an integer, not 1e8
    before = tree(here)
    refused(capsys, ["run", cfg, "--workers", "1", "--out", here / "out"], str(cfg), f"{section}.{key}", seconds=5)
    assert tree(here) == before


def test_sweep_axis_with_huge_grid_refused_quickly(tmp_path):
    sw = sweep_file(tmp_path, {"mode": "evaluate", "params": "thesis",
                               "axes": [{"key": "fixed.m2", "grid": {"from": 1, "to": 2, "points": BIG}}]})
    refused_proc(tmp_path, ["sweep", sw, "--workers", "1", "--out", tmp_path / "out"], str(sw), "points", timeout=30)


def test_sweep_of_a_billion_cases_refused_quickly(tmp_path):
    sw = sweep_file(tmp_path, {"mode": "evaluate", "params": "thesis", "axes": [
        {"key": "fixed.m2", "grid": {"from": 24, "to": 36, "points": 1000}},
        {"key": "fixed.k2r", "grid": {"from": 152000, "to": 228000, "points": 1000}},
        {"key": "constraints.travel_ratio.limit", "grid": {"from": 1, "to": 3, "points": 1000}}]})
    refused_proc(tmp_path, ["sweep", sw, "--workers", "1", "--out", tmp_path / "out"], str(sw), timeout=30)


# ----------------------------------------------------------------------------- 3. workers
@pytest.mark.parametrize("cmd", ["run", "sweep"])
def test_more_workers_than_cores_needs_oversubscribe(here, capsys, no_work, cmd):
    cfg = CONFIGS / ("modelA.yaml" if cmd == "run" else "sweeps/modelA_robustness.yaml")
    before = tree(here)
    refused(capsys, [cmd, cfg, "--workers", "1000", "--out", here / "out"], "--workers", "--oversubscribe")
    assert tree(here) == before


@pytest.mark.parametrize("cmd", ["run", "sweep"])
def test_zero_workers_refused(here, capsys, no_work, cmd):
    cfg = CONFIGS / ("modelA.yaml" if cmd == "run" else "sweeps/modelA_robustness.yaml")
    refused(capsys, [cmd, cfg, "--workers", "0", "--out", here / "out"], "--workers")
    assert tree(here) == {}


# ----------------------------------------------------------------------------- 4. non-finite --params
OPTIMUM = {"AL": 0.0015388, "Ap": 0.0023939, "Ar": 0.001, "CL": 0.0013102, "kB": 9882.7, "mL": 0.5, "RL": 6284800}


@pytest.mark.parametrize("value", ["Infinity", "NaN", "-Infinity"])
@pytest.mark.parametrize("cmd", ["evaluate", "characterise", "sensitivity"])
def test_result_json_params_with_non_finite_value_refused(here, capsys, no_work, cmd, value):
    pf = here / "result.json"
    doc = {"study": "modelA", "model": "modelA", "parameters": {**OPTIMUM, "m2": 30.0, "Rh": 1.0e7}}
    pf.write_text(json.dumps(doc, indent=1).replace("6284800", value))
    before = tree(here)
    refused(capsys, [cmd, CONFIGS / "modelA.yaml", "--params", pf, "--out", here / "out"], str(pf), "RL")
    assert tree(here) == before


def test_initial_point_result_json_with_infinity_refused(here, capsys, no_work):
    (here / "start.json").write_text(json.dumps({"parameters": OPTIMUM}).replace("6284800", "Infinity"))
    cfg = mutate(copy_config(here), lambda c: c["multistart"].update(initial_points=["start.json"]))
    before = tree(here)
    refused(capsys, ["run", cfg, "--workers", "1", "--out", here / "out"], str(cfg), "RL")
    assert tree(here) == before


# ----------------------------------------------------------------------------- 5. frequency range
@pytest.mark.parametrize("band", [[0.1, 1e12], [1e-5, 1e4]], ids=["1e12 Hz", "9 decades"])
def test_absurd_frequency_range_refused(here, capsys, no_work, band):
    cfg = mutate(copy_config(here), lambda c: c["grid"].update(range_hz=band))
    before = tree(here)
    refused(capsys, ["run", cfg, "--workers", "1", "--out", here / "out"], str(cfg), "grid.range_hz")
    assert tree(here) == before


def test_ordinary_frequency_range_accepted(tmp_path):
    cfg = mutate(copy_config(tmp_path), lambda c: c["grid"].update(range_hz=[0.1, 30]))
    assert load_study(cfg).grid.range_hz == (0.1, 30.0)


# ----------------------------------------------------------------------------- 6. division by zero
@pytest.mark.parametrize("division", ["/0", "/(Ap-Ap)"])
def test_model_equation_dividing_by_zero_refused(here, capsys, no_work, division):
    cfg, model = declared(here)
    replace_line(model, r"^  - Vh = \(Ap - Ar\)\*\(x2 - x1\)", f"  - Vh = (Ap - Ar)*(x2 - x1){division}")
    before = tree(here)
    refused(capsys, ["evaluate", cfg, "--params", "thesis", "--out", here / "out"], str(model), "equations")
    assert tree(here) == before


# ----------------------------------------------------------------------------- 7. tracebacks turned into one line
def test_model_given_as_a_list_refused(here, capsys, no_work):
    cfg = mutate(copy_config(here), lambda c: c.update(model=["modelA"]))
    refused(capsys, ["run", cfg, "--out", here / "out"], str(cfg), "model")


def test_absurd_tuned_upper_bound_refused(here, capsys, no_work):
    cfg = replace_line(copy_config(here), r"^  Ap: .*$", "  Ap: [7.0e-4, 1e300]")
    before = tree(here)
    refused(capsys, ["run", cfg, "--workers", "1", "--out", here / "out"], str(cfg), "tuned.Ap")
    assert tree(here) == before


def test_config_not_utf8_refused(here, capsys, no_work):
    cfg = here / "study.yaml"
    cfg.write_bytes(b"\xff\xfe" + (CONFIGS / "modelA.yaml").read_bytes() + b"\xc3\x28\n")
    refused(capsys, ["run", cfg, "--out", here / "out"], str(cfg))
    assert sorted(tree(here)) == ["study.yaml"]


def test_model_file_with_overflowing_constant_refused(here, capsys, no_work):
    cfg, model = declared(here)
    replace_line(model, r"^  - CL\*PL = VL", "  - CL*PL = VL + 0*10**400")
    refused(capsys, ["evaluate", cfg, "--params", "thesis", "--out", here / "out"], str(model), "equations")


def test_model_file_with_a_huge_expression_refused(tmp_path):
    """Run as a subprocess: a deep expression tree may blow the C stack."""
    cfg, model = declared(tmp_path)
    replace_line(model, r"^  - CL\*PL = VL", "  - CL*PL = VL + 0*(" + "+".join(["Ap"] * 20000) + ")")
    refused_proc(tmp_path, ["evaluate", cfg, "--params", "thesis", "--out", tmp_path / "out"], str(model),
                 "equations", timeout=60)


def test_sweep_axis_key_typo_refused(here, capsys, no_work):
    sw = sweep_file(here, {"axes": [{"key": "tuned.mL.uper", "values": [0.25, 0.5]}]})
    before = tree(here)
    refused(capsys, ["sweep", sw, "--out", here / "out"], str(sw), "uper")
    assert tree(here) == before


@pytest.mark.parametrize("key", ["vehicle.x", "grid.points.x", "objective.band_hz.x", "fixed.m2.x"])
def test_sweep_axis_key_through_a_scalar_refused(here, capsys, no_work, key):
    sw = sweep_file(here, {"set": {"fixed": {"m2": 30}}, "axes": [{"key": key, "values": [1, 2]}]})
    before = tree(here)
    refused(capsys, ["sweep", sw, "--out", here / "out"], str(sw), key)
    assert tree(here) == before


@pytest.mark.parametrize("base", ["model file", "list", "text"])
def test_sweep_base_not_a_study_refused(here, capsys, no_work, base):
    if base == "model file":
        target = here / "model.yaml"
        shutil.copyfile(CONFIGS / "models" / "modelA.yaml", target)
    else:
        target = here / "notastudy.yaml"
        target.write_text("- 1\n- 2\n" if base == "list" else "just some text\n")
    sw = here / "sweep.yaml"
    sw.write_text(yaml.safe_dump({"sweep": "s", "base": target.name,
                                  "axes": [{"key": "fixed.m2", "values": [25, 30]}]}))
    before = tree(here)
    line = refused(capsys, ["sweep", sw, "--out", here / "out"])
    assert (str(sw) in line and "base" in words(line)) or str(target) in line, line
    assert tree(here) == before


@pytest.mark.slow
def test_sweep_out_on_an_existing_file_refused(here, capsys, no_work):
    f = here / "file.txt"
    f.write_text("keep me")
    refused(capsys, ["sweep", CONFIGS / "sweeps" / "modelA_robustness.yaml", "--out", f], str(f))
    assert tree(here) == {"file.txt": b"keep me"}


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="/proc is Linux's")
def test_run_out_in_proc_refused(here, capsys, no_work):
    refused(capsys, ["run", CONFIGS / "modelA.yaml", "--out", "/proc/x"], "/proc/x")
    assert tree(here) == {}


# ----------------------------------------------------------------------------- 8. duplicate keys, empty sections
def test_duplicate_top_level_key_refused(here, capsys, no_work):
    cfg = copy_config(here)
    cfg.write_text(cfg.read_text() + "objective:\n  metric: relative_position\n  band_hz: [13, 15]\n")
    before = tree(here)
    refused(capsys, ["run", cfg, "--out", here / "out"], str(cfg), "objective")
    assert tree(here) == before


@pytest.mark.parametrize("where", ["parameters.AL", "travel"])
def test_duplicate_key_in_model_file_refused(here, capsys, no_work, where):
    cfg, model = declared(here)
    if where == "travel":
        model.write_text(model.read_text() + "travel: [XL]\n")
    else:
        replace_line(model, r"^(  AL: .*)$", r"\1\n  AL:  {unit: m^2, default: 0.002, description: again}")
    before = tree(here)
    refused(capsys, ["evaluate", cfg, "--params", "thesis", "--out", here / "out"], str(model),
            where.split(".")[-1])
    assert tree(here) == before


@pytest.mark.parametrize("text", ["fixed: []\n", "fixed: {}\n", "fixed:\n"], ids=["list", "empty", "null"])
def test_empty_fixed_refused(here, capsys, no_work, text):
    cfg = copy_config(here)
    cfg.write_text(cfg.read_text() + text)
    before = tree(here)
    refused(capsys, ["run", cfg, "--out", here / "out"], str(cfg), "fixed")
    assert tree(here) == before


CONSTRAINTS = r"^constraints:\n  travel_ratio: .*\n  rod_area: .*$"


@pytest.mark.parametrize("text,key", [
    ("constraints:\n  travel_ratio: null\n  rod_area: {k: 0.625}", "constraints.travel_ratio"),
    ("constraints: {}", "constraints"),
], ids=["travel_ratio null", "empty"])
def test_null_or_empty_constraints_refused(here, capsys, no_work, text, key):
    cfg = replace_line(copy_config(here), CONSTRAINTS, text)
    before = tree(here)
    refused(capsys, ["run", cfg, "--out", here / "out"], str(cfg), key)
    assert tree(here) == before


def test_travel_ratio_off_accepted(tmp_path):
    cfg = replace_line(copy_config(tmp_path), CONSTRAINTS,
                       "constraints:\n  travel_ratio: off\n  rod_area: {k: 0.625}")
    study = load_study(cfg)
    assert [(c.quantity.key, c.limit) for c in study.constraints] == [("rod_area", 0.625)]


# ----------------------------------------------------------------------------- 9. broken sweep stores
def broken_store(tmp_path: Path, how: str) -> Path:
    folder = tmp_path / "store"
    shutil.copytree(ROOT / "results" / "sweeps" / "modelA_robustness", folder)
    db = folder / "sweep.db"
    if how == "empty":
        db.write_bytes(b"")
    elif how == "corrupt":
        db.write_bytes(random.Random(12).randbytes(8192))
    else:
        db.unlink()
    return folder


@pytest.mark.parametrize("how", ["empty", "corrupt", "missing"])
def test_report_on_a_broken_store_refused(here, capsys, no_work, how):
    folder = broken_store(here, how)
    before = tree(here)
    refused(capsys, ["report", folder], str(folder), "sweep.db")
    assert tree(here) == before


@pytest.mark.slow
@pytest.mark.parametrize("how", ["empty", "corrupt", "missing"])
def test_sweep_onto_a_broken_store_refused(here, capsys, no_work, how):
    folder = broken_store(here, how)
    before = tree(here)
    refused(capsys, ["sweep", CONFIGS / "sweeps" / "modelA_robustness.yaml", "--out", folder],
            str(folder), "sweep.db")
    assert tree(here) == before


# ----------------------------------------------------------------------------- issue 18: inputs and models
def refused_untouched(here: Path, capsys, argv, *needles: str) -> str:
    """``refused``, and every file under ``here`` byte for byte as it was (no results folder)."""
    before = tree(here)
    line = refused(capsys, argv, *needles)
    assert tree(here) == before, f"files changed: {sorted(set(tree(here)) ^ set(before))[:5]}"
    return line


def evaluate_declared(here: Path, capsys, pattern: str, new: str, *needles: str) -> str:
    """modelA_declared.yaml with one line of its model file replaced, evaluated at the thesis point."""
    cfg, model = declared(here)
    replace_line(model, pattern, new)
    return refused_untouched(here, capsys, ["evaluate", cfg, "--params", "thesis", "--out", here / "out"],
                             str(model), *needles)


@pytest.mark.parametrize("line,key", [
    ("  XL: XL/(Ap - Ap)", "outputs.XL"),            # CasADi folded it: travel 0, "constraints satisfied"
    ("  XL: XL*(Ap - 1)**0.5", "outputs.XL"),        # NaN in CasADi, complex in Python
    ("  XL: XL*Ap**-1000", "outputs.XL"),            # overflows
], ids=["division by zero", "power of a negative number", "overflow"])
def test_declared_output_not_finite_refused(here, capsys, no_work, line, key):
    evaluate_declared(here, capsys, r"^  XL: XL\b.*$", line, key)


def test_declared_force_output_dividing_by_zero_refused(here, capsys, no_work):
    evaluate_declared(here, capsys, r"^  F1: .*$", "  F1: Ap*PB - (Ap - Ar)*PT + 1/(Ap - Ap)", "outputs.F1")


def test_declared_validity_dividing_by_zero_refused(here, capsys, no_work):
    evaluate_declared(here, capsys, r"^  Ar < Ap: .*$", "  Ar < Ap: 1/(Ap - Ap)", "validity.Ar < Ap")


@pytest.mark.parametrize("pattern,line,key", [
    (r"^  XL: XL\b.*$", "  XL: XL + (-8)**(1/3)", "outputs.XL"),
    (r"^  - VL = AL\*XL.*$", "  - VL = AL*XL*(-8)**(1/3)", "equations[6]"),
], ids=["output", "equation"])
def test_complex_constant_in_a_model_refused(here, capsys, no_work, pattern, line, key):
    assert "real number" in evaluate_declared(here, capsys, pattern, line, key)


@pytest.mark.parametrize("name", ["s", "x1", "x2", "w", "lambda"])
def test_model_parameter_named_like_a_reserved_symbol_refused(here, capsys, no_work, name):
    evaluate_declared(here, capsys, r"^  rho: .*$", f"  rho: {{unit: kg/m^3, default: 1000}}\n  {name}: "
                      "{unit: '-', default: 1.0}", f"parameters.{name}")


def test_model_unknown_named_w_refused(here, capsys, no_work):
    evaluate_declared(here, capsys, r"^unknowns: .*$", "unknowns: [w, PT, PB, YB, VL, PL, XL]", "unknowns[0]")


@pytest.mark.parametrize("band", [[1e-300, 1e-295], [1e-7, 1.0]], ids=["1e-300 Hz", "1e-7 Hz"])
def test_frequency_below_a_microhertz_refused(here, capsys, no_work, band):
    cfg = mutate(copy_config(here), lambda c: c["grid"].update(range_hz=band, points=10))
    assert ">= 1e-06" in refused_untouched(here, capsys, ["evaluate", cfg, "--params", "thesis", "--out",
                                                            here / "out"], str(cfg), "grid.range_hz")


@pytest.mark.parametrize("change,keys", [
    ({"CL": 1e-300}, ["CL"]),
    ({"Ar": 0.0023939}, ["Ar"]),                     # Ar = Ap
    ({k: 1e15 for k in ("AL", "Ap", "Ar", "CL", "kB", "mL", "RL")}, ["AL", "RL"]),
], ids=["CL 1e-300", "Ar = Ap", "all 1e15"])
@pytest.mark.parametrize("cmd", ["evaluate", "characterise", "sensitivity"])
def test_params_outside_the_bounds_where_the_model_fails_refused(here, capsys, no_work, change, keys, cmd):
    """They failed after the work with a NaN/inf JSON error: probed first, refused naming them."""
    cfg = copy_config(here)
    params = here / "params.json"
    params.write_text(json.dumps({**load_study(cfg).reference["optimum"], **change}))
    line = refused_untouched(here, capsys, [cmd, cfg, "--params", params, "--out", here / "out"], str(params), *keys)
    assert "not finite" in line, line


def test_params_outside_the_bounds_with_a_finite_response_accepted(tmp_path):
    from dampopt.config.params import load_params

    study = load_study(copy_config(tmp_path))
    values = {**study.reference["optimum"], "mL": 2.0}   # above its bound 0.5, the model holds
    assert load_params(values, study)["mL"] == 2.0


def test_verify_refuses_a_design_whose_response_is_not_finite(tmp_path):
    """The last guard behind the --params probe: never "satisfied", never NaN in result.json."""
    from dampopt.errors import InputError, NonFiniteDesign
    from dampopt.optimise import runner
    from dampopt.optimise.problem import StudyFunctions
    from dampopt.optimise.verify import verify

    study = load_study(copy_config(tmp_path))
    fns = StudyFunctions(study)
    values = {**study.reference["optimum"], "CL": 1e-300}
    x = np.array([values[n] for n in fns.names])
    # inside a search: no feasible design (exit 1), never bad input
    with pytest.raises(NonFiniteDesign, match="not finite at .*CL = 1e-300") as found:
        verify(fns, x, 100)
    assert not isinstance(found.value, InputError) and found.value.exit_code == 1
    # given by the user (evaluate): bad input naming the values (exit 2)
    with pytest.raises(InputError, match="tuned values: .*not finite at .*CL = 1e-300"):
        runner.evaluate(study, values)


def test_duplicate_key_in_params_json_refused(here, capsys, no_work):
    cfg = copy_config(here)
    params = here / "params.json"
    params.write_text('{"AL": 0.0015388, "AL": 0.002, "Ap": 0.0023939, "Ar": 0.001, "CL": 0.0013102, '
                      '"kB": 9882.7, "mL": 0.5, "RL": 6284800}')
    assert "twice" in refused_untouched(here, capsys, ["evaluate", cfg, "--params", params, "--out", here / "out"],
                                        str(params), "AL")


# whole files of every kind: (what the file holds, needle of the refusal)
SHAPES = {
    "empty": ("", "empty"),
    "comments only": ("# nothing but a comment\n\n# and another\n", "empty"),
    "a list": ("- a\n- b\n", "a list"),
    "a list of pairs": ("- [model, modelA]\n- [tuned, {AL: [0.001, 0.1]}]\n", "a list"),
    "- ab": ("- ab\n", "a list"),                     # read as {"a": "b"}: "a: unknown key"
    "a scalar": ("42\n", "single value"),
    "binary": (b"\x7fELF\x02\x01\x01\x00\xff\xfe\x00\x00", "UTF-8"),
}


def whole_file(here: Path, kind: str, shape: str) -> tuple[list, Path]:
    """The argv that reads a file of ``kind`` (study, model, sweep, params) holding ``shape`` (a FIFO
    for ``fifo``), and that file."""
    cfg = copy_config(here)
    target = {"study": cfg, "model": here / "models" / "m.yaml", "sweep": here / "sweep.yaml",
              "params": here / "params.json"}[kind]
    if kind == "model":
        target.parent.mkdir()
        mutate(cfg, lambda c: c.update(model="models/m.yaml"))
    if kind == "sweep":
        shutil.copyfile(cfg, here / "modelA.yaml")
    if shape == "fifo":
        target.unlink(missing_ok=True)
        os.mkfifo(target)
    else:
        data = SHAPES[shape][0]
        target.write_bytes(data if isinstance(data, bytes) else data.encode())
    argv = {"sweep": ["sweep", target, "--workers", "1"], "params": ["evaluate", cfg, "--params", target]}.get(
        kind, ["evaluate", cfg, "--params", "thesis"])
    return argv + ["--out", here / "out"], target


@pytest.mark.parametrize("shape", sorted(SHAPES))
@pytest.mark.parametrize("kind", ["study", "model", "sweep", "params"])
def test_whole_file_shapes_refused(here, capsys, no_work, kind, shape):
    """api.py:58 dict(config) gave a traceback for an empty, list or scalar study, and ran 112 starts
    for a list of pairs; `- ab` read as "a: unknown key"."""
    argv, target = whole_file(here, kind, shape)
    line = refused_untouched(here, capsys, argv, str(target))
    yaml_only = shape in ("comments only", "a list", "a list of pairs", "- ab")  # not JSON text
    needle = "not JSON" if kind == "params" and yaml_only else SHAPES[shape][1]
    assert needle in line, line


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["study", "model", "sweep", "params"])
def test_fifo_refused_not_waited_on(tmp_path, kind):
    """Opening a FIFO waits for a writer for ever: checked before it is opened (a subprocess, under a timeout)."""
    argv, target = whole_file(tmp_path, kind, "fifo")
    assert "not a regular file" in refused_proc(tmp_path, argv, str(target), timeout=60)


@pytest.mark.parametrize("kind,other,given", [
    ("study", "model", "models/modelA.yaml"),
    ("study", "sweep", "sweeps/modelA_robustness.yaml"),
    ("study", "related", "related.yaml"),
    ("model", "study", "modelA.yaml"),
    ("sweep", "study", "modelA.yaml"),
])
def test_valid_file_of_another_kind_refused(here, capsys, no_work, kind, other, given):
    argv, target = whole_file(here, kind, "empty")
    target.write_text((CONFIGS / given).read_text())
    line = refused_untouched(here, capsys, argv, str(target))
    assert f"this is {KINDS[other]}; expected {KINDS[kind]}" in line, line


@pytest.mark.parametrize("shape", sorted(SHAPES))
def test_relations_file_shapes_refused(tmp_path, shape):
    from dampopt.campaign.related import load_relations
    from dampopt.config.errors import ConfigError

    path = tmp_path / "related.yaml"
    data = SHAPES[shape][0]
    path.write_bytes(data if isinstance(data, bytes) else data.encode())
    with pytest.raises(ConfigError, match=SHAPES[shape][1]) as err:
        load_relations(path)
    assert str(err.value).startswith(f"{path}: ")


def test_seed_cap_printed_as_an_integer(here, capsys, no_work):
    cfg = mutate(copy_config(here), lambda c: c["multistart"].update(seed=2**40))
    line = refused_untouched(here, capsys, ["run", cfg, "--workers", "1", "--out", here / "out"], str(cfg),
                             "multistart.seed")
    assert "<= 4294967295" in line and "e+09" not in line, line


def test_long_expression_reported_in_characters(here, capsys, no_work):
    expression = "XL" + "+0*Ap" * 423                # 2117 characters
    line = evaluate_declared(here, capsys, r"^  XL: XL\b.*$", f"  XL: {expression}", "outputs.XL")
    assert "longer than 2000 characters" in line and "entries" not in line, line


@pytest.mark.parametrize("where", ["top", "tuned", "params"])
def test_control_characters_in_a_key_shown_escaped(here, capsys, no_work, where):
    key = "\x1b[31mred\x1b[0m"
    cfg = copy_config(here)
    argv = ["evaluate", cfg, "--params", "thesis", "--out", here / "out"]
    if where == "params":
        params = here / "params.json"
        params.write_text(json.dumps({**load_study(cfg).reference["optimum"], key: 1.0}))
        argv[3] = params
    else:
        mutate(cfg, lambda c: (c if where == "top" else c["tuned"]).update({key: [1, 2]}))
    line = refused_untouched(here, capsys, argv)
    assert "\x1b" not in line and "\\x1b[31mred" in line, repr(line)


def chain(n: int, dense: bool = False) -> str:
    """A model file of n massless nodes joined by springs k and ending in the
    orifice Rh (each equation couples two neighbours), or with every equation
    coupling every unknown (``dense``)."""
    ys = [f"y{i}" for i in range(1, n + 1)]
    node = ["x1"] + ys
    if dense:
        eqs = [" + ".join(f"{3 if j == i else 0.1}*k*{y}" for j, y in enumerate(ys))
               + (" = Rh*s*(x2 - x1)" if i == 0 else " = k*(x2 - x1)") for i in range(n)]
    else:
        eqs = [f"k*({node[i]} - {node[i - 1]}) = k*({node[i + 1]} - {node[i]})" for i in range(1, n)]
        eqs.append(f"k*({node[n]} - {node[n - 1]}) = Rh*s*(x2 - {node[n]})")
    return yaml.safe_dump({"name": "chain", "parameters": {"k": {"unit": "N/m", "default": 3.0}},
                           "normalised": {"name": "Rh", "unit": "N·s/m"}, "unknowns": ys, "equations": eqs,
                           "outputs": {"F1": f"k*({node[1]} - x1)", "F2": f"k*({node[1]} - x1)"},
                           "expect_passive": not dense}, sort_keys=False)


def chain_study(tmp_path: Path, n: int, dense: bool = False) -> Path:
    (tmp_path / "chain.yaml").write_text(chain(n, dense))
    cfg = tmp_path / "study.yaml"
    cfg.write_text("model: chain.yaml\ntuned: {k: [1, 10]}\nobjective: {metric: relative_position, "
                   "band_hz: [12, 16]}\nreference: {optimum: {k: 3.0}}\n")
    return cfg


@pytest.mark.slow
def test_chain_of_forty_unknowns_eliminated_in_seconds(tmp_path):
    """Every column subset was enumerated: 18 unknowns took 68 s and 0.9 GB, 20 took 339 s and 3.4 GB
    (4 s here, in a subprocess under a 2 GiB limit and a generous hang timeout)."""
    cfg = chain_study(tmp_path, 40)
    script = ("import sys; from dampopt.config.reader import load_study; "
              f"s = load_study({str(cfg)!r}); print(len(s.model.root_equations().unknowns))")
    proc = subprocess.run([sys.executable, "-c", script], cwd=tmp_path, capture_output=True, text=True, timeout=60,
                          env={**os.environ, "PYTHONPATH": str(ROOT / "src")},
                          preexec_fn=_limit_memory if sys.platform.startswith("linux") else None)
    assert proc.returncode == 0 and proc.stdout.strip() == "40", proc.stderr[-300:]


@pytest.mark.slow
def test_dense_coupling_beyond_the_cap_refused(tmp_path):
    cfg = chain_study(tmp_path, 20, dense=True)
    line = refused_proc(tmp_path, ["evaluate", cfg, "--params", "thesis", "--out", tmp_path / "out"],
                        str(tmp_path / "chain.yaml"), "equations", timeout=60)
    assert "20000 polynomial products" in line, line


def test_more_than_a_hundred_unknowns_refused(here, capsys, no_work):
    cfg = chain_study(here, 101)
    refused_untouched(here, capsys, ["evaluate", cfg, "--params", "thesis", "--out", here / "out"],
                      str(here / "chain.yaml"), "unknowns")
