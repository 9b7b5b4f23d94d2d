"""Nothing lost, nothing bad accepted (issue 12, parts 2, 6 and 8): dampopt
replaces only folders it wrote (they carry a manifest) or empty ones, refuses
everything else with one line and exit 2 before any work, cleans the staging
leftovers of dead runs only, writes strict JSON and refuses non-finite
--params; every --help page renders."""

import hashlib
import json
import math
import os
import socket
import subprocess
import sys
from pathlib import Path

import pytest
from refusal import tree

from dampopt import cli
from dampopt.campaign.store import check_folder
from dampopt.results import output
from dampopt.results.output import MANIFEST, OWNER, TargetError, check_target, staged_folder, write_json

COMMANDS = ["run", "evaluate", "characterise", "sensitivity"]


@pytest.fixture
def modelA(root):
    return root / "configs" / "modelA.yaml"


def refused(capsys, argv, *needles):
    """Run the CLI in-process: exit 2, one line on stderr containing needles, nothing on stdout."""
    assert cli.main([str(a) for a in argv]) == 2
    out, err = capsys.readouterr()
    lines = err.strip().splitlines()
    assert out == "" and len(lines) == 1 and lines[0].startswith("dampopt: "), err
    assert all(n in lines[0] for n in needles), lines[0]
    return lines[0]


def snapshot(folder: Path) -> dict:
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


def params_args(cmd):
    return ["--params", "thesis"] if cmd == "evaluate" else []


@pytest.mark.slow
def test_folder_with_user_files_is_refused_and_untouched(tmp_path, monkeypatch, capsys, modelA, no_work):
    monkeypatch.chdir(tmp_path)
    mine = tmp_path / "mydata"
    (mine / "sub").mkdir(parents=True)
    (mine / "thesis.tex").write_text("years of work")
    (mine / "sub" / "data.csv").write_text("1,2\n")
    before = snapshot(mine)
    for cmd in COMMANDS:
        refused(capsys, [cmd, modelA, *params_args(cmd), "--out", mine], str(mine), "did not write", MANIFEST)
    refused(capsys, ["sweep", Path(modelA).parent / "sweeps" / "modelA_robustness.yaml", "--out", mine],
            str(mine), "did not write")
    assert snapshot(mine) == before and not list(tmp_path.glob(".*"))


def test_manifest_folder_with_an_added_user_file_is_refused(tmp_path, monkeypatch, capsys, modelA, no_work):
    monkeypatch.chdir(tmp_path)
    out = tmp_path / "res"
    out.mkdir()
    (out / "result.json").write_text("{}\n")
    output.write_manifest(out)
    (out / "notes.txt").write_text("mine")
    before = snapshot(out)
    refused(capsys, ["evaluate", modelA, "--params", "thesis", "--out", out], "notes.txt", "did not write")
    assert snapshot(out) == before


def test_file_target_is_refused_and_untouched(tmp_path, monkeypatch, capsys, modelA, no_work):
    monkeypatch.chdir(tmp_path)
    f = tmp_path / "file.txt"
    f.write_text("keep me")
    for cmd in COMMANDS:
        refused(capsys, [cmd, modelA, *params_args(cmd), "--out", f], str(f), "not a folder")
    assert f.read_text() == "keep me" and sorted(p.name for p in tmp_path.iterdir()) == ["file.txt"]


@pytest.mark.slow
@pytest.mark.parametrize("target,why", [("/", "not a folder dampopt can write"), (".", "not a folder dampopt can write"),
                                        ("..", "not a folder dampopt can write"), ("", "empty path"),
                                        ("/proc/x", "cannot be created")])
def test_bad_out_targets(tmp_path, monkeypatch, capsys, modelA, no_work, target, why):
    monkeypatch.chdir(tmp_path)
    refused(capsys, ["evaluate", modelA, "--params", "thesis", "--out", target], why)
    assert list(tmp_path.iterdir()) == []


def test_out_holding_the_current_folder_is_refused(tmp_path, monkeypatch):
    (tmp_path / "work").mkdir()
    monkeypatch.chdir(tmp_path / "work")
    with pytest.raises(TargetError, match="holds the current folder"):
        check_target(tmp_path)


@pytest.mark.parametrize("name", [".", "..", "", "a/b"])
def test_bad_study_names(tmp_path, monkeypatch, capsys, modelA, no_work, name):
    monkeypatch.chdir(tmp_path)
    cfg = tmp_path / "s.yaml"
    cfg.write_text(modelA.read_text().replace("study: modelA\n", f"study: {json.dumps(name)}\n"))
    for cmd in COMMANDS:
        refused(capsys, [cmd, cfg, *params_args(cmd)], f"{cfg}: study:", "expected a folder name")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.yaml"]


@pytest.mark.slow
def test_evaluate_default_folder_then_replaced_only_as_dampopt_s(tmp_path, monkeypatch, capsys, modelA):
    """evaluate writes runs/<study>_evaluate (not committed, not run's
    folder), with the umask's permissions; a rerun replaces it while every
    file has the checksum its manifest records, and refuses it, untouched,
    once a file is edited (issue 18: a hand-edited result.json was replaced)."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "runs" / "modelA").mkdir(parents=True)
    (tmp_path / "runs" / "modelA" / "result.json").write_text("run's")
    old_mask = os.umask(0o027)
    try:
        assert cli.main(["evaluate", str(modelA), "--params", "thesis", "--quiet"]) == 0
    finally:
        os.umask(old_mask)
    out = tmp_path / "runs" / "modelA_evaluate"
    assert f"results in {Path('runs') / 'modelA_evaluate'}/" in capsys.readouterr().out
    assert (out.stat().st_mode & 0o777) == 0o750 and not (tmp_path / "results").exists()
    assert (tmp_path / "runs" / "modelA" / "result.json").read_text() == "run's"
    manifest = json.loads((out / MANIFEST).read_text())
    assert manifest["written_by"]["program"] == "dampopt" and "evaluate" in manifest["written_by"]["command"]
    assert manifest["kind"] == "study" and set(manifest["files"]) == set(snapshot(out)) - {MANIFEST}
    assert manifest["files"]["result.json"] == hashlib.sha256((out / "result.json").read_bytes()).hexdigest()
    first = (out / "result.json").stat().st_ino
    assert cli.main(["evaluate", str(modelA), "--params", "thesis", "--quiet"]) == 0  # intact: replaced
    capsys.readouterr()
    assert (out / "result.json").stat().st_ino != first
    (out / "result.json").write_text(json.dumps({"mode": "evaluate", "edited": "by hand"}))
    before = tree(tmp_path)
    refused(capsys, ["evaluate", modelA, "--params", "thesis", "--quiet"], "runs/modelA_evaluate: result.json "
            "was changed since dampopt wrote it")
    assert tree(tmp_path) == before


def test_empty_folder_accepted_and_help_names_the_defaults(tmp_path, capsys):
    (tmp_path / "empty").mkdir()
    assert check_target(tmp_path / "empty") == tmp_path / "empty"
    assert check_target(tmp_path / "new" / "deeper") == tmp_path / "new" / "deeper"
    assert not (tmp_path / "new").exists()  # checking creates nothing
    for cmd, default in [("evaluate", "runs/<study>_evaluate"), ("characterise", "runs/<study>_characterise"),
                         ("sensitivity", "runs/<study>_sensitivity"), ("run", "runs/<study>)"),
                         ("sweep", "runs/sweeps/<sweep>)")]:
        with pytest.raises(SystemExit) as e:
            cli.main([cmd, "--help"])
        assert e.value.code == 0 and default in " ".join(capsys.readouterr().out.split())


@pytest.mark.slow
def test_every_help_page_renders(capsys):
    for argv in [["--help"]] + [[c, "--help"] for c in COMMANDS + ["sweep", "report"]]:
        with pytest.raises(SystemExit) as e:
            cli.main(argv)
        out = capsys.readouterr().out
        assert e.value.code == 0 and out.startswith("usage: dampopt"), argv
    r = subprocess.run([sys.executable, "-m", "dampopt", "--help"], capture_output=True, text=True)
    assert r.returncode == 0 and "sensitivity" in r.stdout and r.stderr == ""


def _stage(parent: Path, name: str, rand: str, pid: int, host: str) -> Path:
    stage = parent / f".{name}.{rand}.partial"
    stage.mkdir()
    (stage / "result.json").write_text("half")
    (stage / OWNER).write_text(json.dumps({"pid": pid, "host": host}))
    return stage


def _dead_pid() -> int:
    p = subprocess.Popen([sys.executable, "-c", ""])
    p.wait()
    return p.pid


def test_leftover_stages_removed_only_when_their_owner_is_gone(tmp_path):
    host = socket.gethostname()
    dead = _stage(tmp_path, "res", "dead1", _dead_pid(), host)
    live = _stage(tmp_path, "res", "live1", os.getpid(), host)
    remote = _stage(tmp_path, "res", "far1", _dead_pid(), "another-host")
    ownerless = tmp_path / ".res.nobody.partial"
    ownerless.mkdir()
    other_target = _stage(tmp_path, "res.x", "dead2", _dead_pid(), host)  # a stage of res.x, not of res
    with staged_folder(tmp_path / "res") as stage:
        (stage / "result.json").write_text("{}")
    assert not dead.exists()
    assert live.exists() and remote.exists() and ownerless.exists() and other_target.exists()
    assert list(json.loads((tmp_path / "res" / MANIFEST).read_text())["files"]) == ["result.json"]
    assert not (tmp_path / "res" / OWNER).exists()


def test_a_run_killed_mid_replacement_loses_nothing(tmp_path):
    """Killed after moving the old folder aside and before renaming the new
    one in: the next run into the same place puts the old one back first."""
    final = tmp_path / "res"
    final.mkdir()
    (final / "result.json").write_text("old")
    output.write_manifest(final)
    stage = _stage(tmp_path, "res", "k1", _dead_pid(), socket.gethostname())
    final.rename(tmp_path / ".res.k1.old")
    output.remove_leftovers(final)
    assert (final / "result.json").read_text() == "old" and sorted(p.name for p in tmp_path.iterdir()) == ["res"]
    assert not stage.exists()


def test_a_failed_run_keeps_the_previous_folder(tmp_path):
    final = tmp_path / "res"
    with staged_folder(final) as stage:
        (stage / "result.json").write_text("first")
    with pytest.raises(KeyboardInterrupt):
        with staged_folder(final) as stage:
            (stage / "result.json").write_text("second")
            raise KeyboardInterrupt
    assert (final / "result.json").read_text() == "first" and sorted(p.name for p in tmp_path.iterdir()) == ["res"]


def test_target_changed_during_the_run_is_not_replaced(tmp_path):
    final = tmp_path / "res"
    with pytest.raises(TargetError, match="did not write"):
        with staged_folder(final) as stage:
            (stage / "result.json").write_text("new")
            final.mkdir()
            (final / "mine.txt").write_text("mine")
    assert snapshot(final) == {"mine.txt": b"mine"} and sorted(p.name for p in tmp_path.iterdir()) == ["res"]


@pytest.mark.parametrize("value,shown", [("Infinity", "inf"), ("-Infinity", "-inf"), ("NaN", "nan"),
                                         ("1e400", "inf"), ("1" + "0" * 400, "an integer of 401 digits")])
def test_non_finite_params_refused(tmp_path, monkeypatch, capsys, modelA, no_work, value, shown):
    monkeypatch.chdir(tmp_path)
    opt = {"AL": 0.0015388, "Ap": 0.0023939, "Ar": 0.001, "CL": 0.0013102, "kB": 9882.7, "mL": 0.5, "RL": 6284800}
    pf = tmp_path / "p.json"
    pf.write_text(json.dumps(opt).replace("6284800", value))
    for cmd in ("evaluate", "characterise", "sensitivity"):
        refused(capsys, [cmd, modelA, "--params", pf], f"{pf}: RL:", "expected a finite number", shown)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.json"]


@pytest.mark.slow
def test_params_outside_bounds_flagged_and_json_strict(tmp_path, monkeypatch, capsys, modelA):
    monkeypatch.chdir(tmp_path)
    opt = {"AL": 0.0015388, "Ap": 0.0023939, "Ar": 0.001, "CL": 0.0013102, "kB": 9882.7, "mL": 0.6, "RL": 6284800}
    pf = tmp_path / "p.json"
    pf.write_text(json.dumps(opt))
    assert cli.main(["evaluate", str(modelA), "--params", str(pf), "--out", "ev"]) == 0
    assert "outside the tuned bounds: mL (given by --params)" in capsys.readouterr().out

    def strict(c):
        raise ValueError(f"non-strict JSON constant {c}")
    res = json.loads((tmp_path / "ev" / "result.json").read_text(), parse_constant=strict)
    assert res["params_outside_bounds"] == ["mL"]


def test_write_json_refuses_non_finite(tmp_path):
    with pytest.raises(ValueError):
        write_json(tmp_path / "x.json", {"value": math.nan})


def test_shipped_results_folders_carry_their_manifest(root):
    """Every shipped results folder carries a manifest of the new format with
    the checksum of every file it holds (upgraded once by
    studies/upgrade_manifests.py), so studies/regenerate_results.py may
    rewrite it, each with the check of its kind; nothing else is a target."""
    folders = {p.parent for p in (root / "results").rglob("*") if p.is_file()}
    assert len(folders) > 40
    kinds = {}
    for folder in folders:
        manifest = output.read_manifest(folder)
        assert manifest is not None and manifest["format"] == 2, folder
        kinds[folder.name] = manifest["kind"]
        if manifest["kind"] == "sweep":
            check_folder(folder)
        else:
            assert check_target(folder, manifest["kind"]) == folder
    assert kinds["thesis"] == kinds["embodiments"] == "campaign" and kinds["modelA_robustness"] == "sweep"
    for folder in (root / "results", root / "results" / "sweeps", root / "results" / "thesis"):
        with pytest.raises(TargetError):
            check_target(folder)  # neither the trees holding them nor a campaign is a study's target


def test_a_rewrite_removes_the_files_its_set_no_longer_has_but_not_a_changed_one(tmp_path):
    """replace_files with ``owns``: a sweep report drew pareto_mass.png, the
    next draws pareto_mL.png instead: the stale plot goes (it is as dampopt
    wrote it), a plot changed by hand since stays, still refused as changed."""
    from dampopt.results.output import TargetError, check_owned, read_manifest, replace_files, write_manifest

    folder = tmp_path / "sweep"
    folder.mkdir()
    write_manifest(folder, [], "test", kind="sweep")

    def draw(*names):
        return lambda into: [(into / n).write_text(n) for n in names]
    replace_files(folder, draw("report.md", "pareto_mass.png", "extra.png"))
    (folder / "extra.png").write_text("changed by hand")
    replace_files(folder, draw("report.md", "pareto_mL.png"), owns=lambda name: name.endswith(".png"))
    files = read_manifest(folder)["files"]
    assert not (folder / "pareto_mass.png").exists() and "pareto_mass.png" not in files
    assert (folder / "pareto_mL.png").read_text() == "pareto_mL.png" and "pareto_mL.png" in files
    assert (folder / "extra.png").read_text() == "changed by hand" and "extra.png" in files
    with pytest.raises(TargetError, match="extra.png was changed"):
        check_owned(folder, "sweep")
