"""Sweeps: cases from axes, validated up front; a sweep killed with SIGKILL
part-way resumes to the same final table; dampopt report renders it."""

import json
import os
import signal
import sqlite3
import subprocess
import sys
import time

import pytest

SWEEP = """
sweep: tiny
base: {base}
mode: optimise
set: {{multistart: {{starts: 2, screen_factor: 1, unscreened: 2, tunnelling: 4}}}}
axes:
  - {{key: tuned.mL.upper, values: [0.3, 0.5]}}
  - {{key: constraints.travel_ratio.limit, values: [2, 3]}}
"""


def dampopt(*args, cwd, **kw):
    return subprocess.Popen([sys.executable, "-m", "dampopt", *map(str, args)], cwd=cwd,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)


def table(folder):
    with sqlite3.connect(folder / "sweep.db") as db:
        rows = db.execute("SELECT id, label, result FROM cases ORDER BY id").fetchall()
    return [(i, lab, json.loads(res)["improvement_pct"], json.loads(res)["parameters"]) for i, lab, res in rows]


def test_sigkill_then_resume_gives_the_same_table(root, tmp_path):
    f = tmp_path / "tiny.yaml"
    f.write_text(SWEEP.format(base=root / "configs/modelA.yaml"))
    ref = dampopt("sweep", f, "--out", tmp_path / "ref", "--workers", "1", "--quiet", cwd=tmp_path)
    assert ref.wait(timeout=300) == 0, ref.stderr.read()
    p = dampopt("sweep", f, "--out", tmp_path / "k", "--workers", "1", "--quiet", cwd=tmp_path)
    db = tmp_path / "k" / "sweep.db"
    deadline = time.time() + 120
    while time.time() < deadline:  # kill once at least one case is durable, before all are
        if db.exists():
            with sqlite3.connect(db) as c:
                try:
                    n = c.execute("SELECT COUNT(*) FROM cases").fetchone()[0]
                except sqlite3.OperationalError:
                    n = 0
            if n >= 1:
                break
        time.sleep(0.05)
    os.kill(p.pid, signal.SIGKILL)
    p.wait()
    partial = table(tmp_path / "k")
    assert 1 <= len(partial) < 4
    r = dampopt("sweep", f, "--out", tmp_path / "k", "--workers", "2", "--quiet", cwd=tmp_path)
    assert r.wait(timeout=300) == 0, r.stderr.read()
    assert table(tmp_path / "k") == table(tmp_path / "ref")
    assert partial == table(tmp_path / "k")[:len(partial)] or all(row in table(tmp_path / "k") for row in partial)
    rep = subprocess.run([sys.executable, "-m", "dampopt", "report", tmp_path / "k"], capture_output=True, text=True)
    assert rep.returncode == 0
    text = (tmp_path / "k" / "report.md").read_text()
    assert "| 3 |" in text and (tmp_path / "k" / "surface.png").exists() and (tmp_path / "k" / "pareto_harshness.png").exists()


@pytest.mark.parametrize("change,key,message", [
    (lambda s: s + "colour: red\n", "colour", "unknown key"),
    (lambda s: s.replace("tuned.mL.upper, values: [0.3, 0.5]", "tuned.mL.upper, values: [0.3, -1]"),
     "case 2", "lower < upper"),
    (lambda s: s.replace("base: ", "base: nowhere/"), "base", "no such study config"),
    (lambda s: s + "axes: [unclosed\n", "bad.yaml", "malformed YAML"),
    (lambda s: s.replace("values: [2, 3]", "grid: {{from: 0, to: 3, scale: log}}"), "axes[1].grid.scale",
     "log needs from and to > 0"),
    (lambda s: s.replace("base: {base}", "base: broken.yaml"), "broken.yaml", "malformed YAML"),
])
def test_bad_sweep_file(root, tmp_path, change, key, message):
    f = tmp_path / "bad.yaml"
    (tmp_path / "broken.yaml").write_text("tuned: [unclosed\n")
    f.write_text(change(SWEEP).format(base=root / "configs/modelA.yaml"))
    r = subprocess.run([sys.executable, "-m", "dampopt", "sweep", f, "--out", tmp_path / "o"], cwd=tmp_path,
                       capture_output=True, text=True)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and key in lines[0] and message in lines[0] and "Traceback" not in r.stderr, r.stderr
    assert not (tmp_path / "o").exists()


def test_dask_executor_matches_local(root, tmp_path):
    """The same sweep on a Dask LocalCluster (loopback) and on the local pool:
    same cases, objectives equal to 1e-8 relative."""
    from distributed import LocalCluster

    f = tmp_path / "tiny.yaml"
    f.write_text(SWEEP.format(base=root / "configs/modelA.yaml"))
    local = dampopt("sweep", f, "--out", tmp_path / "local", "--workers", "2", "--quiet", cwd=tmp_path)
    assert local.wait(timeout=300) == 0, local.stderr.read()
    with LocalCluster(n_workers=2, threads_per_worker=1, host="127.0.0.1", dashboard_address=None,
                      processes=True) as cluster:
        r = dampopt("sweep", f, "--out", tmp_path / "dask", "--executor", "dask", "--scheduler",
                    cluster.scheduler_address, "--quiet", cwd=tmp_path)
        assert r.wait(timeout=300) == 0, r.stderr.read()
    a, b = table(tmp_path / "local"), table(tmp_path / "dask")
    assert [row[:2] for row in a] == [row[:2] for row in b]
    for (_, _, ia, _), (_, _, ib, _) in zip(a, b):
        for m in ia:
            assert ib[m] == pytest.approx(ia[m], rel=1e-8, abs=1e-10)
