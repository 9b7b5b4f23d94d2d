"""The command line: good runs write the result contract atomically; bad input
gets one line on stderr naming the file and key, exit 2, and no results."""

import json
import subprocess
import sys
from pathlib import Path

import pytest
from refusal import small_study

GOOD = small_study("{starts: 2, seed: 3, screen_factor: 1, unscreened: 3, tunnelling: 4}")


def dampopt(*args, cwd):
    return subprocess.run([sys.executable, "-m", "dampopt", *map(str, args)], cwd=cwd,
                          capture_output=True, text=True, timeout=300)


def write(tmp_path: Path, text: str, name="study.yaml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


BAD = {
    "unknown model": (GOOD.replace("model: modelA", "model: modelZ"), "model", "unknown model"),
    "unknown key": (GOOD + "colour: blue\n", "colour", "unknown key"),
    "misspelt key": (GOOD.replace("objective:", "objectve:"), "objectve", "did you mean 'objective'"),
    "misspelt nested key": (GOOD.replace("band_hz", "band"), "objective.band", "unknown key"),
    "lower >= upper": (GOOD.replace("AL: [0.001, 0.1]", "AL: [0.1, 0.001]"), "tuned.AL.lower", "lower < upper"),
    "non-positive mass": (GOOD + "fixed: {m2: 0}\n", "fixed.m2", "must be > 0"),
    "non-positive area": (GOOD + "fixed: {Ap: -0.002}\n", "fixed.Ap", "must be > 0"),
    "zero area bound": (GOOD.replace("AL: [0.001, 0.1]", "AL: [0, 0.1]"), "tuned.AL.lower", "must be > 0"),
    "band outside grid": (GOOD.replace("[12, 16]", "[12, 40]"), "objective.band_hz", "outside"),
    "malformed YAML": (GOOD + "tuned: [unclosed\n", "", "malformed YAML"),
    "tuning rho": (GOOD.replace("mL: [0, 0.5]", "rho: [900, 1100]"), "tuned.rho", "fixed property"),
    "tuning Rh": (GOOD.replace("mL: [0, 0.5]", "Rh: [1, 1e9]"), "tuned.Rh", "quasi-static"),
    "unknown parameter": (GOOD.replace("mL: [0, 0.5]", "mLL: [0, 0.5]"), "tuned.mLL", "did you mean 'mL'"),
    "not a number": (GOOD.replace("limit: 2", "limit: two"), "constraints.travel_ratio.limit", "expected a number"),
    "zero batch": (GOOD.replace("tunnelling: 4}", "tunnelling: 4, batch: 0}"), "multistart.batch", ">= 1"),
    "variant without variants": (GOOD + "variant: published\n", "variant", "has no variants"),
    "unknown variant": (GOOD.replace("model: modelA", "model: modelB\nvariant: publised").replace("AL:", "kT: [10, 1e4]\n  AL:"),
                        "variant", "did you mean 'published'"),
    "negative harshness epsilon": (GOOD.replace("rod_area: {k: 0.625}}", "rod_area: {k: 0.625}, harshness: {epsilon: -1}}"),
                                   "constraints.harshness.epsilon", "> -1"),
    "harshness unknown key": (GOOD.replace("rod_area: {k: 0.625}}", "rod_area: {k: 0.625}, harshness: {eps: 0.1}}"),
                              "constraints.harshness.eps", "did you mean 'epsilon'"),
    "orifice unknown key": (GOOD + "orifice: {rebound: 2}\n", "orifice.rebound", "did you mean 'rebound_ratio'"),
    "bad road class": (GOOD + "road: {class: Z}\n", "road.class", "expected one of"),
    "missing model file": (GOOD.replace("model: modelA", "model: nowhere.yaml"), "", "no such model file"),
}


@pytest.mark.slow
@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_config_one_line_exit_2_nothing_written(tmp_path, case, capsys, monkeypatch):
    """``run`` in a process of its own (no traceback reaches the terminal); the
    other commands, which read the config the same way, through ``cli.main``."""
    from dampopt import cli

    text, key, message = BAD[case]
    cfg = write(tmp_path, text)
    monkeypatch.chdir(tmp_path)
    for cmd in (["run"], ["evaluate", "--params", "thesis"], ["sensitivity"], ["characterise"]):
        if cmd == ["run"]:
            r = dampopt(*cmd, cfg, cwd=tmp_path)
        else:
            code = cli.main([*cmd, str(cfg)])
            out = capsys.readouterr()
            r = subprocess.CompletedProcess(cmd, code, out.out, out.err)
        assert r.returncode == 2, r.stderr
        assert r.stdout == ""
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1, r.stderr
        assert "Traceback" not in r.stderr
        assert (str(cfg) in lines[0] or "nowhere.yaml" in lines[0]) and message in lines[0]
        if key:
            assert f": {key}:" in lines[0]
        assert not (tmp_path / "runs").exists()


def test_missing_file(tmp_path):
    r = dampopt("run", tmp_path / "nope.yaml", cwd=tmp_path)
    assert r.returncode == 2 and "nope.yaml: no such file" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and not (tmp_path / "runs").exists()


@pytest.mark.slow
def test_bad_params_file(tmp_path):
    cfg = write(tmp_path, GOOD)
    for content, message in [("{not json", "not JSON"), ('{"AL": 0.002}', "missing"),
                             ('{"AL": 0.002, "mL": 0.1, "kB": 3}', "not a tuned parameter"),
                             ('{"AL": -1, "mL": 0.1}', "must be > 0")]:
        pf = write(tmp_path, content, "p.json")
        r = dampopt("evaluate", cfg, "--params", pf, cwd=tmp_path)
        assert r.returncode == 2 and message in r.stderr and str(pf) in r.stderr, r.stderr
        assert len(r.stderr.strip().splitlines()) == 1
    r = dampopt("evaluate", cfg, "--params", "thesis", cwd=tmp_path)  # no reference.optimum
    assert r.returncode == 2 and "reference.optimum" in r.stderr


CONTRACT = {"study", "model", "parameters", "tuned", "objective", "improvement_pct", "constraints",
            "verification", "multistart", "reference", "versions"}


@pytest.mark.slow
def test_run_and_evaluate_write_the_result_contract(tmp_path):
    cfg = write(tmp_path, GOOD)
    r = dampopt("run", cfg, "--quiet", "--workers", "1", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    out = tmp_path / "runs" / "study"
    res = json.loads((out / "result.json").read_text())
    assert CONTRACT <= set(res)
    assert {"metric", "band_hz", "value", "baseline_value"} <= set(res["objective"])
    assert {"travel_ratio_max", "travel_ratio_limit", "rod_area_ratio", "rod_area_limit"} <= set(res["constraints"])
    assert {"starts", "converged", "at_best", "wall_s"} <= set(res["multistart"])
    assert res["verification"]["grid_points"] >= 10_000
    assert set(res["improvement_pct"]) == {"relative_position", "absolute_position", "absolute_acceleration"}
    assert "Rh" in res["parameters"] and "m2" in res["parameters"]
    rows = (out / "starts.csv").read_text().strip().splitlines()
    # 2 starts, 3 unscreened, then one tunnelling round of 4 (or more rounds if one found a better design)
    assert len(rows) == 1 + res["multistart"]["starts"] and rows[0].startswith("start,status")
    origins = [row.split(",")[-2] for row in rows[1:]]
    assert origins[:5] == ["unscreened"] * 5 and origins[5:9] == ["tunnelling"] * 4
    assert {"relative_position.png", "travel.png", "dynamic_stiffness.png"} <= {p.name for p in out.iterdir()}
    # evaluate the optimum just found, from its result.json, into --out
    r = dampopt("evaluate", cfg, "--params", out / "result.json", "--out", tmp_path / "ev", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    ev = json.loads((tmp_path / "ev" / "result.json").read_text())
    assert ev["mode"] == "evaluate"
    assert ev["improvement_pct"]["relative_position"] == pytest.approx(res["improvement_pct"]["relative_position"], abs=1e-9)
    assert not [p for p in tmp_path.rglob(".*partial")]


def test_failed_run_leaves_no_folder(tmp_path, monkeypatch):
    """A run that dies while writing leaves neither the folder nor a staging copy."""
    from dampopt import cli

    def boom(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr("dampopt.results.result.plot_jobs", boom)
    cfg = write(tmp_path, GOOD)
    monkeypatch.chdir(tmp_path)
    assert cli.main(["run", str(cfg), "--quiet", "--workers", "1"]) == 130
    assert not (tmp_path / "runs" / "study").exists()
    assert not list((tmp_path / "runs").glob(".*"))


@pytest.mark.parametrize("argv, flag", [
    (["run", "s.yaml", "--starts", "100000000"], "--starts"),  # issue 18: 2.4 GB, then a traceback
    (["run", "s.yaml", "--starts", "0"], "--starts"),
    (["run", "s.yaml", "--workers", "abc"], "--workers"),
    (["run", "s.yaml", "--workers", "-1"], "--workers"),
    (["sweep", "w.yaml", "--workers", "2.5"], "--workers"),
    ([], "command"),
    (["run"], "config"),
    (["schema", "bogus"], "kind"),
    (["evaluate", "s.yaml", "--params", "thesis", "--linear-solver", "mumps"], "--linear-solver"),
])
def test_flags_are_one_line_before_any_work(tmp_path, monkeypatch, capsys, no_work, argv, flag):
    """Argument errors (argparse's too) are one line naming the flag, exit 2, nothing created."""
    from refusal import run_cli, tree

    monkeypatch.chdir(tmp_path)
    (tmp_path / "s.yaml").write_text(small_study("{starts: 2}"))
    before = tree(tmp_path)
    assert run_cli(argv) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith("dampopt: ") and flag in err[0], err
    assert tree(tmp_path) == before


def test_version(capsys):
    from importlib import metadata

    from refusal import run_cli

    assert run_cli(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"dampopt {metadata.version('dampopt')}"
