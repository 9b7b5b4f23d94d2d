"""Dask without a shared filesystem: a real scheduler and two worker
processes on 127.0.0.1, started here with their working folder elsewhere
than the sweep's, so a relative path that leaked to a worker would not
resolve. A sweep whose model file is given by a relative path runs on them;
a worker killed mid-sweep costs nothing (Dask reruns its case on the other,
the store records each case once); a scheduler that cannot be reached is one
line and exit 2 before anything is written. Evaluate mode, a few cases."""

from __future__ import annotations

import json
import os
import shutil
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow  # every test here takes seconds (docs/development.md)

ROOT = Path(__file__).resolve().parents[1]
ENV = {**os.environ, "PYTHONPATH": str(ROOT / "src"), "OMP_NUM_THREADS": "1", "MPLBACKEND": "Agg"}

pytest.importorskip("distributed")


def wait_for(predicate, timeout: float, what: str):
    deadline = time.time() + timeout
    while time.time() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.05)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


def start_cluster(home: Path, names: tuple[str, ...]) -> tuple[str, subprocess.Popen, dict]:
    """A scheduler and single-threaded workers (no nanny, so killing the
    worker's process kills the worker), each in a folder of its own under
    ``home``: the scheduler's address, its process and the workers' by name."""
    info = home / "scheduler.json"
    info.unlink(missing_ok=True)
    scheduler = subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
                                  "--port", "0", "--no-dashboard", "--scheduler-file", str(info)],
                                 cwd=home, env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    workers = {}
    try:
        wait_for(lambda: info.exists() and info.stat().st_size > 0 and json.loads(info.read_text()), 60,
                 "the scheduler")
        address = json.loads(info.read_text())["address"]
        for name in names:
            (home / name).mkdir(exist_ok=True)
            workers[name] = subprocess.Popen(
                [sys.executable, "-m", "distributed.cli.dask_worker", address, "--name", name, "--nthreads", "1",
                 "--nworkers", "1", "--no-nanny", "--no-dashboard", "--host", "127.0.0.1"],
                cwd=home / name, env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    except BaseException:
        stop(scheduler, *workers.values())
        raise
    return address, scheduler, workers


def stop(*procs: subprocess.Popen) -> None:
    for p in procs:
        p.kill()
        p.wait()


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """A scheduler and two workers, victim and survivor, on 127.0.0.1."""
    from distributed import Client

    home = tmp_path_factory.mktemp("cluster")
    address, scheduler, workers = start_cluster(home, ("victim", "survivor"))
    try:
        client = Client(address, timeout=30)
        client.wait_for_workers(2, timeout=60)
        yield {"address": address, "client": client, "workers": workers, "home": home}
        client.close()
    finally:
        stop(scheduler, *workers.values())


def evaluate_sweep(folder: Path, m2: list[float], base: str) -> Path:
    f = folder / "sweeps" / "s.yaml"
    f.parent.mkdir(parents=True, exist_ok=True)
    f.write_text(f"sweep: s\nbase: {base}\nmode: evaluate\nparams: thesis\n"
                 f"axes:\n  - {{key: fixed.m2, values: {m2}}}\n")
    return f


def stored(folder: Path) -> dict:
    with sqlite3.connect(folder / "sweep.db") as db:
        db.row_factory = sqlite3.Row
        return {r["key"]: dict(r) for r in db.execute("SELECT * FROM cases")}


def test_unreachable_or_malformed_scheduler_refused_before_anything_is_written(tmp_path):
    f = evaluate_sweep(tmp_path, [24.0, 30.0], str(ROOT / "configs/modelA.yaml"))
    before = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*"))
    for address in ("nonsense", "tcp://127.0.0.1:1"):
        t0 = time.perf_counter()
        r = subprocess.run([sys.executable, "-m", "dampopt", "sweep", f, "--out", "out", "--executor", "dask",
                            "--scheduler", address], cwd=tmp_path, env=ENV, capture_output=True, text=True,
                           timeout=60)
        lines = r.stderr.strip().splitlines()
        assert r.returncode == 2 and len(lines) == 1 and r.stdout == "", r.stderr
        assert lines[0].startswith("dampopt: --scheduler: ") and address in lines[0]
        # a closed port is known at once (one TCP connection), not after distributed's retries for 5 s
        assert address == "nonsense" or "(Connection refused)" in lines[0], lines[0]
        assert time.perf_counter() - t0 < 30
        assert sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*")) == before  # no out, no sweep.db


def test_relative_model_file_runs_on_workers_that_cannot_see_it(cluster, tmp_path):
    """The base config names its model by a path relative to itself; the
    client inlines it, the workers (whose folders hold no such file) run
    every case, with the numbers of a local evaluation."""
    (tmp_path / "models").mkdir()
    shutil.copy(ROOT / "configs/models/modelA.yaml", tmp_path / "models" / "modelA.yaml")
    shutil.copy(ROOT / "configs/modelA_declared.yaml", tmp_path / "study.yaml")
    evaluate_sweep(tmp_path, [24.0, 30.0, 36.0], "../study.yaml")
    r = subprocess.run([sys.executable, "-m", "dampopt", "sweep", "sweeps/s.yaml", "--out", "out", "--scheduler",
                        cluster["address"], "--quiet"], cwd=tmp_path, env=ENV, capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0, r.stderr
    assert "3 cases in out/ (3 computed now, 0 failed)" in r.stdout
    rows = stored(tmp_path / "out")
    assert len(rows) == 3 and all(row["status"] == "done" and row["attempts"] == 1 for row in rows.values())
    for name in ("victim", "survivor"):  # the workers' folders hold no model file, relative or not
        assert not list((cluster["home"] / name).rglob("*.yaml"))
    from dampopt.optimise import runner
    from dampopt import summarise
    from dampopt.config.reader import parse_study
    from dampopt.config.params import load_params

    row = next(iter(rows.values()))
    study = parse_study(json.loads(row["config"]), "local")
    local = summarise(runner.evaluate(study, load_params("thesis", study))).to_dict()
    remote = json.loads(row["result"])
    assert remote["model"] == "modelA_declared"
    for m, v in local["improvement_pct"].items():
        assert remote["improvement_pct"][m] == pytest.approx(v, rel=1e-9)


def test_the_api_runs_a_sweep_on_a_client_it_does_not_own(cluster, tmp_path):
    """``Sweep.run(executor=client)``: the cases run on the caller's Dask
    client, which is left open for its owner."""
    from dampopt import Sweep

    shutil.copy(ROOT / "configs/modelA.yaml", tmp_path / "study.yaml")
    sweep = Sweep.from_yaml(evaluate_sweep(tmp_path, [27.0, 33.0], "../study.yaml"))
    res = sweep.run(tmp_path / "out", executor=cluster["client"])
    assert [r["status"] for r in res.table] == ["done", "done"]
    assert cluster["client"].status == "running"


def test_a_worker_killed_mid_sweep_costs_nothing(cluster, tmp_path):
    client, victim = cluster["client"], cluster["workers"]["victim"]
    f = evaluate_sweep(tmp_path, [22.0, 25.0, 28.0, 31.0, 34.0, 37.0], str(ROOT / "configs/modelA.yaml"))
    p = subprocess.Popen([sys.executable, "-m", "dampopt", "sweep", f, "--out", tmp_path / "out", "--scheduler",
                          cluster["address"], "--quiet"], cwd=tmp_path, env=ENV, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)

    def victim_busy():
        info = client.scheduler_info()["workers"]
        addr = next((a for a, w in info.items() if w["name"] == "victim"), None)
        return addr is not None and client.processing(workers=[addr]).get(addr)

    wait_for(victim_busy, 60, "a case on the victim worker")
    victim.send_signal(signal.SIGKILL)  # mid-case: the scheduler hands it to the survivor
    victim.wait()
    out, err = p.communicate(timeout=120)
    assert p.returncode == 0, err
    assert "6 cases in" in out and "(6 computed now, 0 failed)" in out, out
    rows = stored(tmp_path / "out")
    assert len(rows) == 6
    assert all(r["status"] == "done" and r["attempts"] == 1 and r["computed"] == 1 for r in rows.values()), \
        [(r["status"], r["attempts"], r["computed"]) for r in rows.values()]
    assert [w["name"] for w in client.scheduler_info()["workers"].values()] == ["survivor"]


def test_a_scheduler_killed_mid_sweep_is_one_line_and_the_store_resumes(tmp_path):
    """Issue 18: the Dask scheduler killed mid-sweep gave 45 lines of
    traceback. Now: one line (ClusterLost, exit 3: not bad input; a rerun
    resumes), the finished cases kept, the cases in flight released, and a
    rerun on a new scheduler computes only the rest."""
    f = evaluate_sweep(tmp_path, [20.0, 22.0, 24.0, 26.0, 28.0, 30.0, 32.0, 34.0], str(ROOT / "configs/modelA.yaml"))
    out = tmp_path / "out"
    address, scheduler, workers = start_cluster(tmp_path, ("w",))
    try:
        p = subprocess.Popen([sys.executable, "-m", "dampopt", "sweep", f, "--out", out, "--scheduler", address,
                              "--quiet"], cwd=tmp_path, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             text=True)

        def done() -> int:
            try:  # read-only: never create the store before dampopt does
                with sqlite3.connect((out / "sweep.db").as_uri() + "?mode=ro", uri=True) as db:
                    return db.execute("SELECT COUNT(*) FROM cases WHERE status = 'done'").fetchone()[0] >= 2
            except sqlite3.Error:
                return False

        wait_for(done, 120, "two finished cases")
        stop(scheduler)
        so, err = p.communicate(timeout=120)
    finally:
        stop(scheduler, *workers.values())
    lines = err.strip().splitlines()
    assert p.returncode == 3 and so == "" and len(lines) == 1, err
    assert lines[0].startswith(f"dampopt: lost the Dask scheduler at {address} mid-sweep") and "rerun" in lines[0]
    rows = stored(out)
    kept = {k for k, r in rows.items() if r["status"] == "done"}
    assert 2 <= len(kept) < 8 and not [r for r in rows.values() if r["status"] == "failed"]
    assert all(r["lease_until"] == 0 for r in rows.values() if r["status"] == "claimed")  # free for the rerun
    address, scheduler, workers = start_cluster(tmp_path, ("w",))
    try:
        r = subprocess.run([sys.executable, "-m", "dampopt", "sweep", f, "--out", out, "--scheduler", address,
                            "--quiet"], cwd=tmp_path, env=ENV, capture_output=True, text=True, timeout=120)
    finally:
        stop(scheduler, *workers.values())
    assert r.returncode == 0, r.stderr
    assert f"8 cases in {out}/ ({8 - len(kept)} computed now, 0 failed)" in r.stdout, r.stdout
    rows = stored(out)
    assert all(r["status"] == "done" and r["computed"] == 1 for r in rows.values()) and len(rows) == 8
