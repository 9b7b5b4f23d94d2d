"""Results folders owned by content (issue 18, items 1, 4 and 7): every
folder state a user can leave behind is refused as a target with one line,
exit 2, before any work and with the whole tree byte for byte as it was; the
data-destroying cases of the issue as regressions; a dampopt folder whose
files are intact is replaced, an interrupted sweep resumes in place; a full
disk and a file-size limit are one line with the previous folder kept.

The folders are made once, for real (an evaluate folder, a one-case sweep, a
campaign), and copied into each example."""

from __future__ import annotations

import errno
import json
import os
import resource
import shutil
import sqlite3
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from dampopt import cli
from dampopt.campaign import report as sweep_report, store as sweep_store
from dampopt.results import output
from dampopt.results.output import MANIFEST, TargetError, campaign_folder, check_target, replace_files
from refusal import run_cli, tree

ROOT = Path(__file__).resolve().parents[1]
MODEL_A = ROOT / "configs" / "modelA.yaml"
STUDY_COMMANDS = [["run"], ["evaluate", "--params", "thesis"], ["characterise"], ["sensitivity"]]


@pytest.fixture(scope="module")
def made(tmp_path_factory) -> Path:
    """A real evaluate folder (study/), a one-case evaluate sweep (sweep/, its
    file ev.yaml) and a campaign holding study/ as its study a (campaign/)."""
    base = tmp_path_factory.mktemp("made")
    assert cli.main(["evaluate", str(MODEL_A), "--params", "thesis", "--quiet", "--out", str(base / "study")]) == 0
    (base / "ev.yaml").write_text(f"sweep: ev\nbase: {MODEL_A}\nmode: evaluate\nparams: thesis\n"
                                  "axes:\n  - {key: fixed.m2, values: [24.0]}\n")
    assert cli.main(["sweep", str(base / "ev.yaml"), "--quiet", "--workers", "1", "--out", str(base / "sweep")]) == 0
    camp = campaign_folder(base / "campaign", ["a"])
    shutil.copytree(base / "study", camp / "a")
    replace_files(camp, lambda into: (into / "report.md").write_text("# campaign\n"))
    return base


def copy(made: Path, what: str, to: Path) -> Path:
    shutil.copytree(made / what, to)
    return to


def old_format(folder: Path) -> None:
    """The manifest as dampopt wrote it before checksums: a list of names."""
    data = json.loads((folder / MANIFEST).read_text())
    data = {"written_by": data["written_by"], "files": sorted(data["files"])}
    (folder / MANIFEST).write_text(json.dumps(data, indent=1) + "\n")


def _user_folder_with_copied_store(made: Path, out: Path) -> None:
    """Issue 18: a user's folder holding a copied sweep.db/sweep.json beside
    the user's own report.md and surface.png (no manifest)."""
    out.mkdir()
    for name in ("sweep.db", "sweep.json"):
        shutil.copy(made / "sweep" / name, out / name)
    (out / "report.md").write_text("# my own report\n")
    (out / "surface.png").write_bytes(b"\x89PNG my figure")


#: folder states, each made from the real folders into OUT: (make, what the one line says)
STATES = {
    "user file added": (lambda m, o: (copy(m, "study", o) / "notes.txt").write_text("mine"),
                        "holds notes.txt, which dampopt did not write"),
    "file edited": (lambda m, o: (copy(m, "study", o) / "result.json").write_text('{"edited": 1}'),
                    "result.json was changed since dampopt wrote it"),
    "file removed": (lambda m, o: (copy(m, "study", o) / "travel.png").unlink(),
                     "travel.png, which dampopt wrote there, is missing"),
    "empty user folder added": (lambda m, o: (copy(m, "study", o) / "mine").mkdir(),
                                "holds the folder mine/, which dampopt did not write"),
    "user file in a new sub-folder": (lambda m, o: ((copy(m, "study", o) / "a" / "b").mkdir(parents=True),
                                                    (o / "a" / "b" / "x.csv").write_text("1\n")),
                                      "holds the folder a/"),
    "nested sweep folder": (lambda m, o: copy(m, "sweep", copy(m, "study", o) / "old_sweep"),
                            "holds a sweep store (old_sweep/sweep.db)"),
    "nested campaign folder": (lambda m, o: copy(m, "campaign", copy(m, "study", o) / "thesis"),
                               "holds the folder thesis/, which dampopt did not write"),
    "a sweep folder": (lambda m, o: copy(m, "sweep", o), "holds a sweep store (sweep.db)"),
    "a campaign folder": (lambda m, o: copy(m, "campaign", o), "is a campaign folder"),
    "a tree of dampopt folders": (lambda m, o: (o.mkdir(), copy(m, "study", o / "x"), copy(m, "study", o / "y")),
                                  "is a folder dampopt did not write"),
    "copied sweep.db + user report.md": (_user_folder_with_copied_store, "is a folder dampopt did not write"),
    "old-format manifest": (lambda m, o: old_format(copy(m, "study", o)),
                            "is of the old format (file names, no checksums): if the folder is unchanged"),
    "a folder named like dampopt's staging": (
        lambda m, o: ((copy(m, "study", o) / ".dampopt-files.abcdefgh.partial").mkdir(),
                      (o / ".dampopt-files.abcdefgh.partial" / "mine.txt").write_text("mine")),
        "holds the folder .dampopt-files.abcdefgh.partial/"),
    "a file symlinked in": (lambda m, o: (copy(m, "study", o) / "link.json").symlink_to(o / "result.json"),
                            "holds link.json, which dampopt did not write"),
}


def refused(capsys, where: Path, argv: list, needle: str) -> str:
    """``dampopt ARGV`` in ``where``: exit 2, one line with ``needle``, no
    traceback, nothing on stdout, and the whole tree as it was."""
    before = tree(where)
    cwd = os.getcwd()
    os.chdir(where)
    try:
        code = run_cli(argv, needle)
    finally:
        os.chdir(cwd)
    out, err = capsys.readouterr()
    lines = err.strip().splitlines()
    assert code == 2 and out == "" and len(lines) == 1 and lines[0].startswith("dampopt: "), (code, err)
    assert needle in lines[0], lines[0]
    assert tree(where) == before, f"changed by {argv}"
    return lines[0]


@pytest.mark.slow
@pytest.mark.parametrize("state", STATES)
def test_every_folder_state_is_refused_as_a_study_target(made, tmp_path, capsys, no_work, state):
    make, needle = STATES[state]
    make(made, tmp_path / "out")
    for cmd in STUDY_COMMANDS:
        refused(capsys, tmp_path, [cmd[0], MODEL_A, *cmd[1:], "--out", "out"], needle)
    with pytest.raises(TargetError, match="out"):  # the API's save goes through the same check
        output.save_folder(tmp_path / "out", lambda stage: (stage / "x").write_text("x"))
    assert not list(tmp_path.glob(".*"))


SWEEP_STATES = {
    "user file added": (lambda m, o: (copy(m, "sweep", o) / "notes.txt").write_text("mine"),
                        "holds notes.txt, which dampopt did not write"),
    "report edited": (lambda m, o: (copy(m, "sweep", o) / "report.md").write_text("# my edits\n"),
                      "report.md was changed since dampopt wrote it"),
    "report removed": (lambda m, o: (copy(m, "sweep", o) / "report.md").unlink(),
                       "report.md, which dampopt wrote there, is missing"),
    "empty user folder added": (lambda m, o: (copy(m, "sweep", o) / "mine").mkdir(), "holds the folder mine/"),
    "copied sweep.db + user report.md": (_user_folder_with_copied_store, "is a folder dampopt did not write"),
    "a study folder": (lambda m, o: copy(m, "study", o), "is a results folder of run, evaluate"),
    "a campaign folder": (lambda m, o: copy(m, "campaign", o), "is a campaign folder"),
    "old-format manifest": (lambda m, o: old_format(copy(m, "sweep", o)), "upgrade_manifests.py"),
}


@pytest.mark.slow
@pytest.mark.parametrize("state", SWEEP_STATES)
def test_every_folder_state_is_refused_by_sweep_and_report(made, tmp_path, capsys, no_work, state):
    """``dampopt sweep --out`` resumes only a sweep folder dampopt wrote with
    its report files unchanged; ``dampopt report`` writes only there (issue
    18: it replaced a user's report.md and surface.png beside a copied store)."""
    make, needle = SWEEP_STATES[state]
    make(made, tmp_path / "out")
    refused(capsys, tmp_path, ["sweep", made / "ev.yaml", "--out", "out"], needle)
    if (tmp_path / "out" / "sweep.db").exists():
        refused(capsys, tmp_path, ["report", "out"], needle)
    else:
        refused(capsys, tmp_path, ["report", "out"], "sweep.db is missing")


@settings(max_examples=40, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_any_change_to_a_dampopt_folder_makes_it_refused(made, tmp_path, data):
    """Hypothesis over changes to a real results folder (a file added at any
    depth, any listed file edited by any bytes or removed, an empty folder
    added): always refused, naming the file, the tree untouched."""
    out = tmp_path / f"ex{len(list(tmp_path.iterdir()))}"
    copy(made, "study", out)
    listed = sorted(json.loads((out / MANIFEST).read_text())["files"])
    name = st.text("abcXYZ019_-", min_size=1, max_size=8).filter(lambda n: not (out / n).exists())
    change = data.draw(st.sampled_from(["add", "edit", "remove", "folder"]))
    if change == "add":
        parts = data.draw(st.lists(name, min_size=1, max_size=3))
        (out / Path(*parts)).parent.mkdir(parents=True, exist_ok=True)
        (out / Path(*parts)).write_bytes(data.draw(st.binary(max_size=20)))
        shown = parts[0]
    elif change == "edit":
        shown = data.draw(st.sampled_from(listed))
        old = (out / shown).read_bytes()
        new = data.draw(st.binary(max_size=30).filter(lambda b: b != old))
        (out / shown).write_bytes(new)
    elif change == "remove":
        shown = data.draw(st.sampled_from(listed))
        (out / shown).unlink()
    else:
        shown = data.draw(name)
        (out / shown).mkdir()
    before = tree(out)
    with pytest.raises(TargetError) as e:
        check_target(out)
    assert shown in str(e.value) and "\n" not in str(e.value)
    assert tree(out) == before


# ----------------------------------------------------------------------------- the cases
@pytest.mark.slow
def test_out_results_thesis_is_refused_and_nothing_changes(root, tmp_path, capsys, no_work):
    """Issue 18: ``--out results/thesis`` (the committed campaign) deleted 21
    study folders, each answering for itself; now the campaign folder is no
    target of run, evaluate, characterise or sensitivity, nor is results/."""
    before = tree(root / "results")
    for target in ("results/thesis", "results", "results/sweeps", "results/sweeps/modelA_robustness"):
        for cmd in STUDY_COMMANDS:
            refused(capsys, tmp_path, [cmd[0], MODEL_A, *cmd[1:], "--out", root / target], target)
    assert tree(root / "results") == before


def test_a_running_sweep_folder_is_no_target(made, tmp_path, capsys, no_work):
    """Issue 18: ``run --out <a sweep folder>`` deleted sweep.db while the
    sweep ran; a store mid-write (its SQLite companions present) is refused."""
    out = copy(made, "sweep", tmp_path / "out")
    (out / "sweep.db-wal").write_bytes(b"")
    (out / "sweep.db-shm").write_bytes(b"")
    refused(capsys, tmp_path, ["run", MODEL_A, "--out", "out"], "holds a sweep store (sweep.db)")


def test_an_intact_dampopt_folder_is_replaced(made, tmp_path):
    """The positive case: every file with its recorded checksum, the folder is
    replaced whole (staged, renamed in), its staging leftovers gone."""
    out = copy(made, "study", tmp_path / "out")
    with output.staged_folder(out) as stage:
        (stage / "result.json").write_text('{"new": 1}\n')
    assert sorted(p.name for p in out.iterdir()) == [MANIFEST, "result.json"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]
    assert check_target(out) == out


@pytest.mark.slow
def test_an_interrupted_sweep_resumes_in_place(made, tmp_path, capsys):
    """A sweep killed mid-case leaves its case claimed by a dead process and
    the store's companions beside it: not checksummed, identified by the
    store's format, so the rerun resumes in place and report re-renders."""
    out = copy(made, "sweep", tmp_path / "out")
    with sqlite3.connect(out / "sweep.db") as db:
        db.execute("UPDATE cases SET status = 'claimed', result = NULL, pid = 999999999, host = ?",
                   (sweep_store.HOST,))
    (out / "sweep.db-journal").write_bytes(b"")
    report = (out / "report.md").read_bytes()
    assert cli.main(["sweep", str(made / "ev.yaml"), "--quiet", "--workers", "1", "--out", str(out)]) == 0
    assert "1 computed now" in capsys.readouterr().out
    assert (out / "report.md").read_bytes() != report and check_target(out, "sweep") == out
    assert cli.main(["report", str(out)]) == 0
    assert sweep_store.read_listing(out).cases and not list(out.glob(".*partial"))


def test_a_report_killed_while_replacing_files_loses_nothing(made, tmp_path, capsys):
    """Killed inside replace_files: after the manifest accepted the new
    checksums and before the files moved in (the old report.md on disk, a
    dead process's stage beside it), the folder is still the sweep's: the
    stage is removed and the report rendered again."""
    out = copy(made, "sweep", tmp_path / "out")
    data = output.read_manifest(out)
    data["replacing"] = {"report.md": data["files"]["report.md"]}
    data["files"]["report.md"] = "0" * 64
    (out / MANIFEST).write_text(json.dumps(data))
    stage = out / ".dampopt-files.abcdefgh.partial"
    stage.mkdir()
    (stage / "report.md").write_text("half")
    (stage / output.OWNER).write_text(json.dumps({"pid": 999999999, "host": sweep_store.HOST}))
    assert check_target(out, "sweep") == out
    assert cli.main(["report", str(out)]) == 0
    data = output.read_manifest(out)
    assert "replacing" not in data and not stage.exists() and check_target(out, "sweep") == out
    assert data["files"]["report.md"] == output.sha256(out / "report.md")


def test_a_report_killed_before_its_new_file_moved_in_loses_nothing(made, tmp_path):
    """Killed inside replace_files after the manifest named a NEW file (a
    first report.md, say) and before it moved in: the folder is still the
    sweep's (the file may be absent), and the next report settles the manifest."""
    out = copy(made, "sweep", tmp_path / "out")
    data = output.read_manifest(out)
    data["replacing"] = {"report.md": data["files"]["report.md"], "extra.png": None}
    data["files"]["extra.png"] = "0" * 64  # named by the manifest, never moved in
    (out / MANIFEST).write_text(json.dumps(data))
    assert check_target(out, "sweep") == out
    assert cli.main(["report", str(out)]) == 0
    data = output.read_manifest(out)
    assert "replacing" not in data and "extra.png" not in data["files"] and check_target(out, "sweep") == out


def test_campaign_refreshes_only_its_own_studies(made, tmp_path):
    """A campaign folder: refused if a study inside changed or a folder not
    one of its studies was added; its manifest keeps the studies it named."""
    camp = copy(made, "campaign", tmp_path / "camp")
    assert campaign_folder(camp, ["a", "b"]) == camp
    assert output.read_manifest(camp)["studies"] == ["a", "b"]
    for change, needle in ((lambda: (camp / "a" / "notes.txt").write_text("x"), "camp/a: holds notes.txt"),
                           (lambda: (camp / "mine").mkdir(), "holds the folder mine/"),
                           (lambda: (camp / "report.md").write_text("mine"), "report.md was changed")):
        shutil.rmtree(camp)
        copy(made, "campaign", camp)
        change()
        before = tree(camp)
        with pytest.raises(TargetError, match=needle):
            campaign_folder(camp, ["a"])
        assert tree(camp) == before
    with pytest.raises(TargetError, match="is a results folder of run"):
        campaign_folder(made / "study", ["a"])


def test_bad_related_yaml_is_refused_before_the_campaign_writes(tmp_path):
    """Issue 18: studies/reproduce_thesis.py with a bad configs/related.yaml
    wrote its manifest and then a traceback; now one line, exit 2, nothing."""
    (tmp_path / "studies").mkdir()
    for name in ("reproduce_thesis.py", "script.py"):
        shutil.copy(ROOT / "studies" / name, tmp_path / "studies" / name)
    shutil.copytree(ROOT / "configs", tmp_path / "configs")
    (tmp_path / "configs" / "related.yaml").write_text("pairs:\n  - {strict: modelA, relaxd: modelA_mass}\n")
    r = subprocess.run([sys.executable, "studies/reproduce_thesis.py", "--out", "results/thesis"], cwd=tmp_path,
                       capture_output=True, text=True, timeout=120)
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1 and "related.yaml" in lines[0] and "relaxd" in lines[0], r.stderr
    assert not (tmp_path / "results").exists()


@pytest.mark.slow
def test_old_format_manifests_upgrade_once_and_only_when_intact(made, tmp_path):
    """studies/upgrade_manifests.py checksums what an old manifest names; a
    folder with a file it does not name is refused and left as it was."""
    good, bad = copy(made, "study", tmp_path / "good"), copy(made, "study", tmp_path / "bad")
    for folder in (good, bad):
        old_format(folder)
    (bad / "notes.txt").write_text("mine")
    before = tree(bad)
    r = subprocess.run([sys.executable, str(ROOT / "studies" / "upgrade_manifests.py"), str(good), str(bad)],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 1 and "bad: holds notes.txt" in r.stderr and "good: upgraded (study)" in r.stdout
    assert check_target(good) == good and tree(bad) == before
    assert json.loads((good / MANIFEST).read_text())["files"] == json.loads(
        (made / "study" / MANIFEST).read_text())["files"]
    upgraded = tree(good)  # once: a rerun leaves an upgraded folder as it is, and succeeds
    r = subprocess.run([sys.executable, str(ROOT / "studies" / "upgrade_manifests.py"), str(good)],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and "good: already upgraded" in r.stdout and tree(good) == upgraded


# ----------------------------------------------------------------------------- faults while writing
def _limited(limit: int):
    def preexec():
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
    return preexec


@pytest.mark.slow
@pytest.mark.parametrize("argv", [["evaluate", MODEL_A, "--params", "thesis", "--quiet", "--out", "out"],
                                  ["report", "out"]], ids=["evaluate", "sweep report"])
def test_a_file_size_limit_is_one_line_and_keeps_the_previous_folder(made, tmp_path, argv):
    """``ulimit -f`` for real (RLIMIT_FSIZE; Python ignores SIGXFSZ, so a
    write gets EFBIG): one line, exit 2, the previous folder as it was."""
    copy(made, "study" if argv[0] == "evaluate" else "sweep", tmp_path / "out")
    before = tree(tmp_path)
    r = subprocess.run([sys.executable, "-m", "dampopt", *map(str, argv)], cwd=tmp_path, capture_output=True,
                       text=True, timeout=120, preexec_fn=_limited(4096), env={**os.environ, "MPLBACKEND": "Agg"})
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1 and "Traceback" not in r.stderr, r.stderr
    assert "out: could not be written (File too large); the previous folder is kept" in lines[0]
    assert tree(tmp_path) == before


@pytest.mark.slow
def test_a_full_disk_is_one_line_and_keeps_the_previous_folder(made, tmp_path, capsys, monkeypatch):
    """ENOSPC while the plots are written (evaluate) or the report is
    rendered (sweep report): one line, exit 2, the previous folder kept."""
    def full(*a, **k):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
    copy(made, "study", tmp_path / "out")
    copy(made, "sweep", tmp_path / "sw")
    monkeypatch.setattr("dampopt.results.result.plot_jobs", full)
    monkeypatch.setattr(sweep_report, "_pareto_plot", full)
    for argv in (["evaluate", MODEL_A, "--params", "thesis", "--quiet", "--out", "out"], ["report", "sw"]):
        refused(capsys, tmp_path, argv, "could not be written (No space left on device); the previous folder")


def test_a_name_too_long_is_refused_before_any_work(tmp_path, capsys, no_work):
    """Issue 18: a 300-character --out name was a traceback after the work."""
    for name in ("x" * 300, "x" * 250, f"{'y' * 300}/res"):
        line = refused(capsys, tmp_path, ["evaluate", MODEL_A, "--params", "thesis", "--out", name], "bytes long")
        assert "this filesystem allows" in line
    assert list(tmp_path.iterdir()) == []


def test_the_default_folder_is_ignored_by_git(root, tmp_path, capsys, monkeypatch, no_work):
    """The quick start writes into runs/, which git ignores, so git status
    stays clean; the committed results/ are written only with --out."""
    if not (root / ".git").exists() or shutil.which("git") is None:
        pytest.skip("not a git checkout")
    paths = ["runs/modelA/result.json", "runs/sweeps/x/sweep.db"]
    r = subprocess.run(["git", "check-ignore", *paths], cwd=root, capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and r.stdout.split() == paths
    from dampopt.api import Study

    def interrupted(*a, **k):  # the work is where the default folder is known and nothing is written yet
        raise KeyboardInterrupt
    monkeypatch.setattr(Study, "evaluate", interrupted)
    monkeypatch.chdir(tmp_path)
    assert run_cli(["evaluate", MODEL_A, "--params", "thesis"]) == 130
    assert "runs/modelA_evaluate left as it was" in capsys.readouterr().err
