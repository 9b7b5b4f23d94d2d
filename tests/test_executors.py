"""Issue 19, item 6: state passed, not shared, one executor.

The multistart's workers get their NLPs from the pool's initialiser (no
module global), so the results are the same whichever way the workers are
started (fork, forkserver, spawn) and two optimisations in two threads of one
process do not interfere; ``executors.choose`` is the one place an executor
is made, for the multistart and for sweeps."""

import json
import threading
from pathlib import Path

import pytest

from dampopt import Study, executors
from dampopt.optimise import multistart
from test_determinism import starts_rows, without_run

ROOT = Path(__file__).resolve().parents[1]
#: screening (one group), unscreened and tunnelling starts on 2 workers: ~2 s a run under fork
SMALL = {"multistart.starts": 16, "multistart.unscreened": 4, "multistart.tunnelling": 4, "multistart.seed": 5}


def _study(config: str = "configs/modelA.yaml", **overrides) -> Study:
    return Study.from_yaml(ROOT / config).with_overrides({**SMALL, **overrides})


@pytest.mark.slow
def test_fork_forkserver_and_spawn_give_the_same_results(tmp_path):
    """result.json (without the fields docs/results.md lists as recording
    the run) and starts.csv (without its time column) are the same whichever
    way the two workers were started, and as on one worker in this process."""
    study = _study()
    methods = {"one": None, **{m: m for m in executors.available_start_methods()}}
    assert {"fork", "spawn"} <= set(methods)
    for name, method in methods.items():
        study.run(tmp_path / name, workers=1 if name == "one" else 2, start_method=method)
    docs = {name: json.loads((tmp_path / name / "result.json").read_text()) for name in methods}
    one = docs["one"]
    assert one["multistart"]["tunnelling_starts"] and one["multistart"]["unscreened_starts"]
    assert [d["multistart"]["workers"] for d in docs.values()] == [1] + [2] * (len(methods) - 1)
    for name in methods:
        assert without_run(docs[name]) == without_run(one), name
        assert starts_rows(tmp_path / name) == starts_rows(tmp_path / "one"), name
    assert not executors._WORKER, "a pool's state was set in the process that made it"


@pytest.mark.slow
def test_two_optimisations_in_two_threads_give_what_each_gives_alone():
    """Nothing is shared between calls: two studies optimised at once in two
    threads (one in this process, one on a pool of spawned workers) give
    the results each gives run alone."""
    a = _study()
    b = _study("configs/modelB_relaxed.yaml", **{"multistart.seed": 3})
    alone = {"a": without_run(a.optimise(workers=1).to_dict()),
             "b": without_run(b.optimise(workers=1).to_dict())}
    together: dict[str, dict] = {}
    errors: list[BaseException] = []

    def run(name: str, study: Study, **kw) -> None:
        try:
            together[name] = without_run(study.optimise(**kw).to_dict())
        except BaseException as err:  # noqa: BLE001 — reported below, in the test's thread
            errors.append(err)

    threads = [threading.Thread(target=run, args=("a", a), kwargs={"workers": 1}),
               threading.Thread(target=run, args=("b", b), kwargs={"workers": 2, "start_method": "spawn"})]
    for t in threads:
        t.start()
    for t in threads:
        t.join(300)
    assert not errors, errors
    assert together == alone
    assert alone["a"]["objective"] != alone["b"]["objective"]  # two different problems


def test_the_multistart_keeps_no_state_in_its_module():
    assert not hasattr(multistart, "_NLPS")
    # no module-level slot a multistart could set (None) or fill (a container)
    slots = [n for n, v in vars(multistart).items() if not n.startswith("__")
             and (v is None or isinstance(v, (list, dict, set, tuple)))]
    assert slots == [], slots


def _add(state, job):
    return state["base"] + job


def _twice(job):
    return 2 * job


@pytest.mark.slow
@pytest.mark.parametrize("method", executors.available_start_methods())
def test_a_local_pool_gives_every_worker_its_state(method):
    """Under each start method a pool's jobs get fn(state, job), the state
    from the initialiser (pickled once for forkserver and spawn)."""
    with executors.choose("local", 2, state={"base": 10}, stateful=True, method=method) as ex:
        assert isinstance(ex, executors.LocalPool) and ex.shares_memory == (method == "fork")
        futures = [ex.submit(_add, k) for k in range(6)]
        assert sorted(f.result(timeout=120) for f in futures) == list(range(10, 16))
    with executors.choose("local", 1, method=method) as ex:  # a sweep's pool: stateless, a process even for one
        assert isinstance(ex, executors.LocalPool)
        [(_, result, died)] = ex.wait([ex.submit(_twice, 21)], 120)
        assert (result, died) == (42, None)


def test_choose_is_the_one_place_an_executor_is_made():
    one = executors.choose("local", 1, state={"base": 1}, stateful=True, in_process=True)
    other = executors.choose("local", 1, state={"base": 2}, stateful=True, in_process=True)
    assert isinstance(one, executors.InProcess) and one.shares_memory
    assert (one.submit(_add, 1).result(), other.submit(_add, 1).result()) == (2, 3)  # each its own state
    assert isinstance(executors.choose("local", 2, in_process=True), executors.LocalPool)

    class Client:  # what a distributed.Client looks like to the executor
        def submit(self, fn, job, pure):
            return fn(job)

    dask = executors.choose(Client(), kept="finished cases are kept")
    assert isinstance(dask, executors.DaskCluster) and not dask.owned and dask.submit(_twice, 2) == 4
    with pytest.raises(ValueError, match="without state"):
        executors.choose(Client(), state={}, stateful=True)
    with pytest.raises(ValueError, match="start method 'threads'"):
        executors.choose("local", 2, method="threads")
    assert executors.DEFAULT_START_METHOD in executors.available_start_methods()


def _in_worker_only(parent: int) -> str:
    """A job whose worker dies (as a killed painter's would); run in ``parent`` itself, it returns."""
    import os

    if os.getpid() != parent:
        os._exit(1)
    return "here"


def _stateful_in_worker_only(parent: int, job: str) -> str:
    """``_in_worker_only`` for a stateful pool, whose state is the parent's pid."""
    return f"{job} {_in_worker_only(parent)}"


def test_run_all_gives_the_results_in_order_and_runs_here_what_a_dead_worker_left():
    """``executors.run_all``, the one submit-or-draw-here path of a run's
    plots: results in job order; a pool whose worker died, or none, runs the jobs here."""
    import os

    with executors.choose("local", 1) as ex:
        assert executors.run_all([(_twice, 3), (_twice, 4)], ex)() == [6, 8]
        assert executors.run_all([(_in_worker_only, os.getpid())] * 2, ex)() == ["here", "here"]
    with executors.choose("local", 1, state=os.getpid(), stateful=True) as ex:  # run here with the pool's state
        assert executors.run_all([(_stateful_in_worker_only, "x")] * 2, ex)() == ["x here", "x here"]
    assert executors.run_all([(_twice, 5)], None)() == [10]


def _pid(job) -> int:
    import os
    import time

    time.sleep(0.05)  # long enough for both drawers to take a job
    return os.getpid()


def _painter_draws(n: int) -> tuple[int, list[int]]:
    """In a pool worker (a painter): its pid and the pids ``plots.write_all`` drew n jobs in."""
    import os

    from dampopt.results import plots

    return os.getpid(), plots.write_all([(_pid, None)] * n)


@pytest.mark.skipif(executors.DEFAULT_START_METHOD != "fork", reason="drawers are forked where fork is the default")
def test_a_painter_forks_its_drawers_and_a_callers_process_is_never_forked():
    """A run's painter imports matplotlib once, then forks ``plots.PAINTERS``
    processes that draw side by side; ``write_all`` in any other process
    (``Result.save`` in a user's session) draws there, forking nothing."""
    import os

    from dampopt.results import plots

    with executors.choose("local", 1) as painter:
        pid, drawn = painter.submit(_painter_draws, 6).result(timeout=120)
    assert pid not in drawn and len(set(drawn)) == plots.PAINTERS == 2
    assert plots.write_all([(_pid, None)] * 3) == [os.getpid()] * 3


def test_the_start_method_is_an_argument_checked_by_name(tmp_path):
    from dampopt.errors import InputError

    with pytest.raises(InputError, match=r"^Study\.optimise: start_method: expected one of 'fork'"):
        _study().optimise(start_method="thread")
    with pytest.raises(InputError, match=r"^Study\.run: start_method: expected one of"):
        _study().run(tmp_path / "out", start_method=3)
    assert not (tmp_path / "out").exists()


@pytest.mark.slow
def test_a_sweep_gives_the_same_cases_under_fork_and_spawn(tmp_path):
    """``dampopt sweep`` (through ``api.Sweep.run``) on a pool started by
    fork and by spawn: the same cases, the same stored results."""
    import sqlite3
    import subprocess
    import sys

    from test_dask_sweep import ENV, evaluate_sweep

    f = evaluate_sweep(tmp_path, [24.0, 30.0, 36.0], str(ROOT / "configs/modelA.yaml"))
    stored = {}
    for method in ("fork", "spawn"):
        r = subprocess.run([sys.executable, "-m", "dampopt", "sweep", f, "--out", method, "--workers", "2",
                            "--start-method", method, "--quiet"], cwd=tmp_path, env=ENV, capture_output=True,
                           text=True, timeout=300)
        assert r.returncode == 0 and r.stderr == "", r.stderr
        assert r.stdout.startswith(f"s: 3 cases in {method}/ (3 computed now, 0 failed)"), r.stdout
        with sqlite3.connect(tmp_path / method / "sweep.db") as db:
            stored[method] = {k: (s, without_run(json.loads(res))) for k, s, res in
                              db.execute("SELECT key, status, result FROM cases")}
    assert len(stored["fork"]) == 3 and {s for s, _ in stored["fork"].values()} == {"done"}
    assert stored["spawn"] == stored["fork"]


def _children(pid: int) -> list[int]:
    """The processes whose parent is ``pid`` (Linux /proc)."""
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            out.append(int(stat.parent.name))
    return out


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs Linux /proc to find the pool's workers")
def test_a_killed_multistart_worker_is_one_line_and_nothing_is_written(tmp_path):
    """SIGKILL of a pool worker mid-run (as the OOM killer would): one line,
    WorkerLost's exit status 3, no traceback, no results folder."""
    import os
    import signal
    import subprocess
    import sys
    import time

    cfg = tmp_path / "s.yaml"
    cfg.write_text("model: modelA\ntuned:\n  AL: [0.001, 0.1]\n  mL: [0, 0.5]\n  CL: [1.0e-11, 1.0e-7]\n"
                   "objective: {metric: relative_position, band_hz: [12, 16]}\n"
                   "constraints: {travel_ratio: {limit: 2}, rod_area: {k: 0.625}}\n"
                   "multistart: {starts: 400, unscreened: 200, tunnelling: 200}\n")
    proc = subprocess.Popen([sys.executable, "-m", "dampopt", "run", str(cfg), "--workers", "2", "--quiet",
                             "--out", str(tmp_path / "out"), "--start-method", "fork"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=tmp_path)
    deadline = time.monotonic() + 60
    # the run's painter process starts first, then the multistart's two workers
    while len(workers := _children(proc.pid)) < 3 and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    assert len(workers) == 3, "the run started no pool"
    os.kill(max(workers), signal.SIGKILL)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 3, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("dampopt: a worker process died"), err
    assert not (tmp_path / "out").exists()


@pytest.mark.slow
def test_a_killed_painter_costs_nothing_but_its_plots_drawn_here(tmp_path):
    """SIGKILL of a painter process (``results.jobs.run_to_folder``) while the
    search runs: the run completes and writes every plot itself."""
    import os
    import signal
    import subprocess
    import sys
    import time

    proc = subprocess.Popen([sys.executable, "-m", "dampopt", "run", str(ROOT / "configs/modelA.yaml"), "--workers",
                             "1", "--quiet", "--starts", "16", "--out", str(tmp_path / "out")],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=tmp_path)
    deadline = time.monotonic() + 60
    while not (painters := _children(proc.pid)) and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.01)
    assert painters, "the run started no painter"
    os.kill(min(painters), signal.SIGKILL)
    out, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    plots = json.loads((tmp_path / "out" / "result.json").read_text())["plots"]
    assert len(plots) == 6 and all((tmp_path / "out" / p).stat().st_size > 1000 for p in plots)
