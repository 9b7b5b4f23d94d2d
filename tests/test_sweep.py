"""Sweeps: cases from axes, validated up front; a store keyed by each case's
content: a sweep killed with SIGKILL part-way resumes to the same final
table, edited axes recompute only the new cases and never show old ones,
failed cases are retried (or kept with --no-retry), two processes on one
folder compute every case once, an old or broken store is refused;
dampopt report renders the current sweep. Issue 18: a killed worker's row is
complete, a corrupt row is named, a bad value is refused before expansion
(composed cases equal cases built one by one), a file-size limit is one line."""

import json
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest

from dampopt import cli
from dampopt.campaign import cases as sweep_cases, compute as sweep_compute, store as sweep_store
from dampopt.results import output

ROOT = Path(__file__).resolve().parents[1]
ENV = {**os.environ, "PYTHONPATH": str(ROOT / "src"), "OMP_NUM_THREADS": "1", "MPLBACKEND": "Agg"}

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
    return subprocess.Popen([sys.executable, "-m", "dampopt", *map(str, args)], cwd=cwd, env=ENV,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)


def rows(folder):
    """The store's rows by key (done or not), results parsed."""
    with sqlite3.connect(folder / "sweep.db") as db:
        db.row_factory = sqlite3.Row
        out = {r["key"]: dict(r) for r in db.execute("SELECT * FROM cases")}
    for r in out.values():
        r["result"] = json.loads(r["result"]) if r["result"] else None
        r["label"] = json.loads(r["label"])
    return out


def table(folder):
    """What a finished case is: its label, improvements and parameters, by key."""
    return {k: (r["label"], r["result"]["improvement_pct"], r["result"]["parameters"])
            for k, r in rows(folder).items() if r["status"] == "done"}


def tree(folder):
    return {p.relative_to(folder).as_posix(): p.read_bytes() if p.is_file() else None
            for p in sorted(folder.rglob("*"))}


def evaluate_sweep(folder, m2, name="ev", extra=""):
    """A fast evaluate-mode sweep (about a second a case) over fixed.m2."""
    f = folder / f"{name}.yaml"
    f.write_text(f"sweep: {name}\nbase: {ROOT / 'configs/modelA.yaml'}\nmode: evaluate\nparams: thesis\n{extra}"
                 f"axes:\n  - {{key: fixed.m2, values: {list(m2)}}}\n")
    return f


def children(pid):
    """The pids of ``pid``'s child processes (Linux /proc; none elsewhere)."""
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            if int(stat.read_text().rsplit(")", 1)[1].split()[1]) == pid:
                out.append(int(stat.parent.name))
        except (OSError, ValueError, IndexError):
            pass
    return out


def sweep_cli(capsys, *argv):
    code = cli.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.slow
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
                    n = c.execute("SELECT COUNT(*) FROM cases WHERE status = 'done'").fetchone()[0]
                except sqlite3.OperationalError:
                    n = 0
            if n >= 1:
                break
        time.sleep(0.05)
    workers = children(p.pid)
    assert workers or not sys.platform.startswith("linux")  # its pool is running a case
    os.kill(p.pid, signal.SIGKILL)
    p.wait()
    deadline = time.time() + 15  # its pool workers notice and end, rather than wait on its queue forever
    while any(Path(f"/proc/{w}").exists() for w in workers) and time.time() < deadline:
        time.sleep(0.1)
    assert not [w for w in workers if Path(f"/proc/{w}").exists()], "orphaned pool workers left running"
    partial = table(tmp_path / "k")
    assert 1 <= len(partial) < 4
    claimed = [r for r in rows(tmp_path / "k").values() if r["status"] == "claimed"]
    assert all(r["pid"] == p.pid for r in claimed)  # the killed process's claim is left behind ...
    t0 = time.perf_counter()
    r = dampopt("sweep", f, "--out", tmp_path / "k", "--workers", "2", "--quiet", cwd=tmp_path)
    out, err = r.communicate(timeout=300)
    assert r.returncode == 0, err
    assert time.perf_counter() - t0 < sweep_store.LEASE_S  # ... and taken back at once: its owner is dead
    final = table(tmp_path / "k")
    assert final == table(tmp_path / "ref") and len(final) == 4
    assert all(final[k] == v for k, v in partial.items())  # finished cases were not recomputed ...
    assert f"({4 - len(partial)} computed now, 0 failed)" in out
    assert all(rows(tmp_path / "k")[k]["computed"] == 1 for k in partial)  # ... nor recorded twice
    rep = subprocess.run([sys.executable, "-m", "dampopt", "report", tmp_path / "k"], capture_output=True, text=True,
                         env=ENV)
    assert rep.returncode == 0, rep.stderr
    text = (tmp_path / "k" / "report.md").read_text()
    assert "| 3 |" in text and "4 of 4 cases finished, 0 failed" in text
    assert (tmp_path / "k" / "surface.png").exists() and (tmp_path / "k" / "pareto_harshness.png").exists()


@pytest.mark.slow
def test_case_key_is_content_not_name_or_file(tmp_path, monkeypatch):
    """The key ignores the per-case name, where the model file lives and its
    comments; it follows the model's content, the mode, the parameter values
    and the results version."""
    from dampopt.config import read_yaml_file
    from dampopt.config.reader import canonical_study

    base = read_yaml_file(ROOT / "configs/modelA_declared.yaml")
    text = (ROOT / "configs/models/modelA.yaml").read_text()
    for d, model in (("a", text), ("b", "# another comment\n" + text), ("c", text.replace(
            "title: Model A (declared in YAML)", "title: Model A (edited)"))):
        (tmp_path / d / "models").mkdir(parents=True)
        (tmp_path / d / "models" / "modelA.yaml").write_text(model)

    def key(d, mode="evaluate", params=None, **override):
        return sweep_cases.case_key(canonical_study({**base, **override}, tmp_path / d / "s.yaml"), mode,
                                  {"AL": 0.0015} if params is None and mode == "evaluate" else params)

    assert key("a") == key("b", study="sweep_3") == key("a", study="other")
    assert key("c") != key("a")
    assert key("a", params={"AL": 0.0016}) != key("a")
    assert key("a", "optimise") != key("a")
    assert key("a", fixed={"m2": 30.0}) != key("a") and key("a", fixed={"m2": 30}) == key("a", fixed={"m2": 30.0})
    before = key("a")
    monkeypatch.setattr(sweep_cases, "RESULTS_VERSION", sweep_cases.RESULTS_VERSION + ".1")
    assert key("a") != before


@pytest.mark.slow
def test_edited_axes_resume_by_key_and_never_show_old_values(tmp_path, capsys):
    out = tmp_path / "out"
    code, so, _ = sweep_cli(capsys, "sweep", evaluate_sweep(tmp_path, [24.0, 30.0]), "--out", out, "--workers", "1",
                            "--quiet")
    assert code == 0 and "(2 computed now, 0 failed)" in so
    first = table(out)
    # new values, one old one, in another order: only 36 is computed; 24 stays in the store, unseen
    code, so, _ = sweep_cli(capsys, "sweep", evaluate_sweep(tmp_path, [36.0, 30.0]), "--out", out, "--workers", "1",
                            "--quiet")
    assert code == 0 and "(1 computed now, 0 failed)" in so, so
    stored = rows(out)
    assert sorted(r["label"]["fixed.m2"] for r in stored.values()) == [24.0, 30.0, 36.0]
    assert all(r["attempts"] == 1 and r["computed"] == 1 for r in stored.values())
    kept = next(k for k, v in first.items() if v[0]["fixed.m2"] == 30.0)
    assert table(out)[kept] == first[kept]
    listing = json.loads((out / "sweep.json").read_text())
    assert [c["label"]["fixed.m2"] for c in listing["cases"]] == [36.0, 30.0]
    assert listing["cases"][1]["key"] == kept
    text = (out / "report.md").read_text()
    assert "2 of 2 cases finished, 0 failed. 1 stored case is not in this sweep (edited axes); kept in " \
           "`sweep.db`." in text
    table_lines = [line for line in text.splitlines() if line.startswith("| ") and line[2].isdigit()]
    assert [line.split(" | ")[1] for line in table_lines] == ["36", "30"]  # 24 is not shown
    # back to the first axis: nothing to compute, the report follows
    code, so, err = sweep_cli(capsys, "sweep", evaluate_sweep(tmp_path, [24.0, 30.0]), "--out", out)
    assert code == 0 and "all 2 cases already in the store; nothing to compute" in so and "ETA" not in err
    text = (out / "report.md").read_text()
    table_lines = [line for line in text.splitlines() if line.startswith("| ") and line[2].isdigit()]
    # the case table, not the whole text: the report's store-state hash may hold the digits "36"
    assert "| 0 | 24 |" in text and [line.split(" | ")[1] for line in table_lines] == ["24", "30"]


@pytest.mark.slow
def test_rerun_of_a_finished_sweep_changes_nothing(tmp_path):
    f = evaluate_sweep(tmp_path, [24.0, 36.0])
    first = subprocess.run([sys.executable, "-m", "dampopt", "sweep", f, "--out", "out", "--workers", "2"],
                           cwd=tmp_path, env=ENV, capture_output=True, text=True)
    assert first.returncode == 0, first.stderr
    assert "ETA" in first.stderr and "[2/2] cases, 0 failed" in first.stderr
    before = tree(tmp_path / "out")
    again = subprocess.run([sys.executable, "-m", "dampopt", "sweep", f, "--out", "out"], cwd=tmp_path, env=ENV,
                           capture_output=True, text=True)
    assert again.returncode == 0, again.stderr
    assert again.stdout.startswith("ev: all 2 cases already in the store; nothing to compute")
    assert again.stderr == ""  # no progress line, no "ETA ?"
    assert tree(tmp_path / "out") == before  # byte for byte: store, listing, report, manifest


@pytest.fixture
def failing_m2(monkeypatch):
    """runner.evaluate raises for the cases whose m2 is in the returned set
    (the pool forks, so its workers see the patch)."""
    from dampopt.optimise import runner

    bad: set[float] = set()
    real = runner.evaluate

    def evaluate(study, values):
        if study.values["m2"] in bad:
            raise RuntimeError(f"made to fail at m2 = {study.values['m2']}")
        return real(study, values)

    monkeypatch.setattr(runner, "evaluate", evaluate)
    return bad


@pytest.mark.slow
def test_failed_cases_are_retried_unless_no_retry(tmp_path, capsys, failing_m2):
    out = tmp_path / "out"
    f = evaluate_sweep(tmp_path, [24.0, 30.0])
    failing_m2.add(30.0)
    code, so, err = sweep_cli(capsys, "sweep", f, "--out", out, "--workers", "2", "--quiet")
    assert code == 0 and "(2 computed now, 1 failed)" in so, (so, err)  # a partial failure exits 0, says so
    bad = next(r for r in rows(out).values() if r["label"]["fixed.m2"] == 30.0)
    assert bad["status"] == "failed" and "made to fail at m2 = 30" in bad["error"]
    assert "failed: RuntimeError: made to fail at m2 = 30" in (out / "report.md").read_text()
    failing_m2.clear()
    code, so, _ = sweep_cli(capsys, "sweep", f, "--out", out, "--no-retry", "--quiet")
    assert code == 0, so
    assert "all 2 cases already in the store (1 failed, kept: --no-retry); nothing to compute" in so
    assert rows(out)[bad["key"]]["status"] == "failed" and rows(out)[bad["key"]]["attempts"] == 1
    code, so, _ = sweep_cli(capsys, "sweep", f, "--out", out, "--quiet")
    assert code == 0 and "(1 computed now, 0 failed)" in so, so
    again = rows(out)[bad["key"]]
    assert again["status"] == "done" and again["error"] is None and again["attempts"] == 2
    assert all(r["status"] == "done" for r in rows(out).values())
    assert "2 of 2 cases finished, 0 failed" in (out / "report.md").read_text()


@pytest.mark.slow
def test_a_sweep_whose_every_case_fails_exits_1(tmp_path, capsys, failing_m2):
    failing_m2.update({24.0, 30.0})
    out = tmp_path / "out"
    code, so, err = sweep_cli(capsys, "sweep", evaluate_sweep(tmp_path, [24.0, 30.0]), "--out", out, "--quiet")
    assert code == 1 and so == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("dampopt: ev: all 2 cases failed (first: RuntimeError: made "
                                                   "to fail at m2 = "), err
    assert "0 of 2" not in (out / "report.md").read_text() and "2 failed" in (out / "report.md").read_text()


@pytest.mark.slow
def test_two_processes_on_one_folder_compute_every_case_once(tmp_path):
    """Two real dampopt sweep processes started together on one (absent)
    folder: every case done, each claimed and computed exactly once, both
    exit 0, and the last report is the whole sweep."""
    m2 = [22.0 + 2 * i for i in range(8)]
    f = evaluate_sweep(tmp_path, m2)
    procs = [dampopt("sweep", f, "--out", "shared", "--workers", "1", "--quiet", cwd=tmp_path) for _ in range(2)]
    outs = [p.communicate(timeout=240) for p in procs]
    for p, (so, err) in zip(procs, outs):
        assert p.returncode == 0, err
    stored = rows(tmp_path / "shared")
    assert len(stored) == 8 and all(r["status"] == "done" for r in stored.values())
    assert all(r["attempts"] == 1 and r["computed"] == 1 for r in stored.values()), \
        [(r["attempts"], r["computed"]) for r in stored.values()]
    by = {p.pid: sum(1 for r in stored.values() if r["pid"] == p.pid) for p in procs}
    assert sum(by.values()) == 8, by
    now = [int(so.split("(")[1].split(" computed now")[0]) if "computed now" in so else 0 for so, _ in outs]
    assert sorted(now) == sorted(by.values()), (now, by)
    print(f"two processes divided 8 cases as {sorted(by.values())}")
    assert "8 of 8 cases finished, 0 failed" in (tmp_path / "shared" / "report.md").read_text()


@pytest.mark.slow
def test_the_owner_renews_its_leases_while_cases_run(tmp_path, capsys, monkeypatch):
    """With a lease of 0.5 s renewed every 0.1 s, a case that runs 1.5 s
    still holds a live lease at its end (the worker itself checks)."""
    from dampopt.optimise import runner

    monkeypatch.setattr(sweep_store, "LEASE_S", 0.5)
    monkeypatch.setattr(sweep_store, "RENEW_S", 0.1)
    out = tmp_path / "out"
    real = runner.evaluate

    def slow(study, values):
        t0 = time.time()
        time.sleep(1.5)
        with sqlite3.connect(out / "sweep.db") as db:
            leases = [r[0] for r in db.execute("SELECT lease_until FROM cases WHERE status = 'claimed'")]
        if not leases or min(leases) < time.time() or min(leases) < t0 + 1.0:
            raise RuntimeError(f"lease not renewed: {leases} at {time.time()}")
        return real(study, values)

    monkeypatch.setattr(runner, "evaluate", slow)
    code, so, err = sweep_cli(capsys, "sweep", evaluate_sweep(tmp_path, [24.0, 30.0]), "--out", out, "--workers",
                              "2", "--quiet")
    assert code == 0 and "(2 computed now, 0 failed)" in so, (so, err, [r["error"] for r in rows(out).values()])


def test_claims_of_dead_or_stale_owners_are_taken_back(tmp_path):
    """Store.claim takes a case whose owner is a dead process on this host, or
    whose lease expired long ago (any host); not one a live process (here, or
    elsewhere with a fresh lease) holds; a case that failed before this run
    began is retried, one that failed during it (by a peer) is not."""
    out = tmp_path / "out"
    out.mkdir()
    sweep_store._create_store(out / "sweep.db")
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    live = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    now = time.time()
    owners = {"dead here": (sweep_store.HOST, dead.pid, now + 50, None, "claimed"),
              "live here, lease over": (sweep_store.HOST, live.pid, now - 100, None, "claimed"),
              "elsewhere, lease fresh": ("elsewhere", 1, now + 50, None, "claimed"),
              "elsewhere, lease over a while": ("elsewhere", 1, now - 100, None, "claimed"),
              "elsewhere, lease over long ago": ("elsewhere", 1, now - sweep_store.STALE_S - 1, None, "claimed"),
              "failed before": ("elsewhere", 1, None, now - 10, "failed"),
              "failed during": ("elsewhere", 1, None, now + 5, "failed"),
              "done": ("elsewhere", 1, None, now - 10, "done")}
    try:
        store = sweep_store.Store(out / "sweep.db")
        for key, (host, pid, lease, finished, status) in owners.items():
            store.db.execute("INSERT INTO cases (key, label, config, status, host, pid, lease_until, attempts, "
                             "finished_at) VALUES (?, '{}', '{}', ?, ?, ?, ?, 1, ?)",
                             (key, status, host, pid, lease, finished))
        cases = {k: sweep_cases.Case(id=i, key=k, label={}, config={}, params=None) for i, k in enumerate(owners)}
        picked, settled = store.claim(list(owners), 100, now, True, cases)
        assert picked == ["dead here", "elsewhere, lease over long ago", "failed before"]
        assert settled == {"failed during": "failed", "done": "done"}
        assert {k: r.attempts for k, r in store.rows(picked).items()} == {k: 2 for k in picked}
        assert all(r.pid == os.getpid() and r.status == "claimed" for r in store.rows(picked).values())
        # no retry: a failed case is settled however old; a second claim finds nothing new
        picked2, settled2 = store.claim(["failed before", "failed during", "live here, lease over"], 100, now,
                                        False, cases)
        assert picked2 == [] and settled2 == {"failed during": "failed"}
        store.release()
        picked3, _ = sweep_store.Store(out / "sweep.db").claim(["dead here"], 1, now, True, cases)
        assert picked3 == ["dead here"]  # released (lease 0): free at once, even though its owner lives
        store.close()
    finally:
        live.kill()
        live.wait()


def test_old_format_store_is_refused_in_one_line(tmp_path, capsys):
    """A store of the dampopt before keys (cases by number, no meta table) is
    refused by sweep and report alike, and left as it was."""
    out = tmp_path / "old"
    out.mkdir()
    with sqlite3.connect(out / "sweep.db") as db:
        db.execute("CREATE TABLE cases (id INTEGER PRIMARY KEY, label TEXT, result TEXT, error TEXT, seconds REAL)")
        db.execute("INSERT INTO cases VALUES (0, '{\"fixed.m2\": 24.0}', '{}', NULL, 1.0)")
    (out / "sweep.json").write_text(json.dumps({"name": "ev", "cases": [{"id": 0, "label": {"fixed.m2": 24.0}}]}))
    (out / "report.md").write_text("# old\n")
    output.write_manifest(out)
    before = tree(out)
    for argv in (["sweep", evaluate_sweep(tmp_path, [24.0]), "--out", out], ["report", out]):
        code, so, err = sweep_cli(capsys, *argv)
        assert code == 2 and so == ""
        assert err == (f"dampopt: {out}: sweep.db was written by an older dampopt (cases keyed by number); "
                       "move it away or delete it, then rerun to recompute\n")
    assert tree(out) == before


@pytest.mark.slow
def test_report_refuses_a_listing_that_is_missing_or_not_json(tmp_path, capsys):
    out = tmp_path / "out"
    assert sweep_cli(capsys, "sweep", evaluate_sweep(tmp_path, [24.0]), "--out", out, "--quiet")[0] == 0
    for broken, needle in ((lambda p: p.unlink(), "sweep.json is missing"),
                           (lambda p: p.write_text("{not json"), "sweep.json is not JSON")):
        broken(out / "sweep.json")
        before = tree(out)
        code, so, err = sweep_cli(capsys, "report", out)
        assert code == 2 and so == "" and len(err.strip().splitlines()) == 1 and needle in err, err
        assert tree(out) == before
    code, so, err = sweep_cli(capsys, "sweep", evaluate_sweep(tmp_path, [24.0]), "--out", out)
    assert code == 2 and "sweep.json is not JSON" in err


@pytest.mark.slow
@pytest.mark.parametrize("change,key,message", [
    (lambda s: s + "colour: red\n", "colour", "unknown key"),
    (lambda s: s.replace("tuned.mL.upper, values: [0.3, 0.5]", "tuned.mL.upper, values: [0.3, -1]"),
     "axes[0] tuned.mL.upper = -1: tuned.mL.lower", "lower < upper"),
    # values fine one by one, not together: the axes that interact are validated over their product
    (lambda s: s.replace("constraints.travel_ratio.limit, values: [2, 3]", "tuned.mL.lower, values: [0, 0.4]"),
     "axes[0] tuned.mL.upper = 0.3 with axes[1] tuned.mL.lower = 0.4: tuned.mL.lower", "lower < upper"),
    (lambda s: s.replace("constraints.travel_ratio.limit, values: [2, 3]", "objective.band_hz, values: [[12, 16], "
                         "[20, 40]]}}\n  - {{key: grid.range_hz, values: [[0.1, 50], [0.1, 30]]"),
     "axes[1] objective.band_hz = [20, 40] with axes[2] grid.range_hz = [0.1, 30]: objective.band_hz",
     "outside the frequency grid"),
    (lambda s: s.replace("base: ", "base: nowhere/"), "base", "no such study config"),
    (lambda s: s + "axes: [unclosed\n", "bad.yaml", "malformed YAML"),
    (lambda s: s.replace("values: [2, 3]", "grid: {{from: 0, to: 3, scale: log}}"), "axes[1].grid.scale",
     "log needs from and to > 0"),
    (lambda s: s.replace("base: {base}", "base: broken.yaml"), "broken.yaml", "malformed YAML"),
    (lambda s: s.replace("mode: optimise", "mode: evaluate\nparams: nowhere.json"), "params", "nowhere.json"),
    # issue 18: two axes on one key (the first was ignored), an axis keyed study, a key no study has
    (lambda s: s.replace("constraints.travel_ratio.limit, values: [2, 3]", "tuned.mL.upper, values: [0.4]"),
     "axes[1].key", "'tuned.mL.upper' is the key of axes[0]"),
    (lambda s: s.replace("constraints.travel_ratio.limit, values: [2, 3]", "tuned.mL, values: [[0, 1]]"),
     "axes[1].key", "'tuned.mL' overlaps 'tuned.mL.upper' of axes[0]"),
    (lambda s: s.replace("constraints.travel_ratio.limit", "study"), "axes[1].key", "an axis cannot set study"),
    (lambda s: s.replace("constraints.travel_ratio.limit", "constraint.travel_ratio.limit"), "axes[1].key",
     "'constraint' is not a key of a study config (did you mean 'constraints'?)"),
    (lambda s: s.replace("set: {{", "set: {{study: renamed, "), "set.study", "set cannot name the study"),
])
def test_bad_sweep_file(root, tmp_path, change, key, message):
    f = tmp_path / "bad.yaml"
    (tmp_path / "broken.yaml").write_text("tuned: [unclosed\n")
    f.write_text(change(SWEEP).format(base=root / "configs/modelA.yaml"))
    r = subprocess.run([sys.executable, "-m", "dampopt", "sweep", f, "--out", tmp_path / "o"], cwd=tmp_path,
                       capture_output=True, text=True, env=ENV)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and key in lines[0] and message in lines[0] and "Traceback" not in r.stderr, r.stderr
    assert not (tmp_path / "o").exists()


@pytest.mark.slow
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
    assert sorted(a) == sorted(b) and len(a) == 4
    for k in a:
        assert a[k][0] == b[k][0]
        for m in a[k][1]:
            assert b[k][1][m] == pytest.approx(a[k][1][m], rel=1e-8, abs=1e-10)


def one_line_refusal(capsys, argv, folder, *needles):
    """``dampopt ARGV`` refuses in one line (exit 2) naming ``needles``, and leaves ``folder`` as it was."""
    before = tree(folder)
    code, so, err = sweep_cli(capsys, *argv)
    lines = err.strip().splitlines()
    assert code == 2 and so == "" and len(lines) == 1, (code, so, err)
    assert all(n in lines[0] for n in needles), (needles, lines[0])
    assert tree(folder) == before


@pytest.mark.slow
def test_a_killed_worker_leaves_a_complete_row_and_stores_without_seconds_still_read(tmp_path, capsys,
                                                                                    monkeypatch):
    """Issue 18: a pool worker killed mid-case (SIGKILL, as the OOM killer
    does) left its case failed with seconds NULL, after which report and every
    sweep --no-retry crashed formatting None. Its row is now complete (timed
    by the client); a store an older dampopt left so still reports ("–")."""
    from dampopt.optimise import runner

    real = runner.evaluate

    def evaluate(study, values):
        if study.values["m2"] == 30.0:
            os.kill(os.getpid(), signal.SIGKILL)
        return real(study, values)

    monkeypatch.setattr(runner, "evaluate", evaluate)
    out = tmp_path / "out"
    f = evaluate_sweep(tmp_path, [24.0, 30.0])
    code, so, err = sweep_cli(capsys, "sweep", f, "--out", out, "--workers", "1", "--quiet")
    assert code == 0 and "1 failed" in so, (so, err)
    killed = next(r for r in rows(out).values() if r["label"]["fixed.m2"] == 30.0)
    assert killed["status"] == "failed" and "worker process died" in killed["error"]
    assert isinstance(killed["seconds"], float) and killed["seconds"] >= 0
    with sqlite3.connect(out / "sweep.db") as db:  # the row as the dampopt of issue 18 wrote it
        db.execute("UPDATE cases SET seconds = NULL WHERE key = ?", (killed["key"],))
    for argv in (["report", out], ["sweep", f, "--out", out, "--no-retry", "--quiet"]):
        code, so, err = sweep_cli(capsys, *argv)
        assert code == 0 and err == "", err
    line = next(x for x in (out / "report.md").read_text().splitlines() if x.startswith("| 1 | 30 |"))
    assert "failed: a worker process died" in line and line.endswith("| – |")


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """A finished two-case evaluate sweep (its file and folder), copied by each test that corrupts it."""
    home = tmp_path_factory.mktemp("finished")
    f = evaluate_sweep(home, [24.0, 30.0])
    r = subprocess.run([sys.executable, "-m", "dampopt", "sweep", f, "--out", home / "out", "--workers", "1",
                        "--quiet"], env=ENV, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    return f, home / "out"


def _flip(db: Path, find: bytes, to: bytes) -> None:
    """Change bytes of the file itself (SQLite's page checksums are off: quick_check still passes)."""
    data = db.read_bytes()
    assert data.count(find) >= 1
    db.write_bytes(data.replace(find, to, 1))
    with sqlite3.connect(db) as con:
        assert con.execute("PRAGMA quick_check").fetchone()[0] == "ok"


def _first_key(out: Path) -> str:
    return json.loads((out / "sweep.json").read_text())["cases"][0]["key"]


@pytest.mark.slow
@pytest.mark.parametrize("corrupt,column,why", [
    (lambda out: _flip(out / "sweep.db", b'"verification": {', b'"verification"; {'), "result", "not JSON"),
    (lambda out: _flip(out / "sweep.db", b'"verification": {', b'"verificatioN": {'), "result",
     "verification is missing"),
    (lambda out: sqlite3.connect(out / "sweep.db").execute(
        "UPDATE cases SET label = '{\"fixed.m2\": 24' WHERE key = ?", (_first_key(out),)).connection.commit(),
     "label", "not JSON"),
    (lambda out: sqlite3.connect(out / "sweep.db").execute(
        "UPDATE cases SET attempts = 'x' WHERE key = ?", (_first_key(out),)).connection.commit(),
     "attempts", "where dampopt writes int"),
])
def test_a_corrupt_row_is_named_in_one_line(finished, tmp_path, capsys, corrupt, column, why):
    """Issue 18: a store that passes PRAGMA quick_check but holds a flipped
    byte in a result's JSON, or a label that is not JSON, gave a traceback:
    report and sweep now name the case and the column, and change nothing."""
    import shutil

    f, src = finished
    out = tmp_path / "out"
    shutil.copytree(src, out)
    corrupt(out)
    with sqlite3.connect(out / "sweep.db") as con:
        bad = [k for k, label, result, attempts in con.execute("SELECT key, label, result, attempts FROM cases")
               if not (label.endswith("}") and '"verification": {' in result and attempts == 1)]
    assert len(bad) == 1
    for argv in (["report", out], ["sweep", f, "--out", out, "--quiet"]):
        one_line_refusal(capsys, argv, out, f"sweep.db is corrupt: case {bad[0][:16]}, column {column}: ", why)


@pytest.mark.slow
def test_a_store_missing_columns_or_a_listing_naming_a_lost_axis_is_refused(finished, tmp_path, capsys):
    import shutil

    f, src = finished
    for name, corrupt, needle in (
            ("columns", lambda out: sqlite3.connect(out / "sweep.db").execute(
                "ALTER TABLE cases DROP COLUMN seconds"), "cases table lacks the column seconds"),
            ("axis", lambda out: (out / "sweep.json").write_text(json.dumps(
                json.loads((out / "sweep.json").read_text()) | {"axes": ["fixed.m2", "fixed.k2r"]})),
             "sweep.json names the axis 'fixed.k2r' but its case 0 has no value for it")):
        out = tmp_path / name
        shutil.copytree(src, out)
        corrupt(out)
        for argv in (["report", out], ["sweep", f, "--out", out, "--quiet"]):
            one_line_refusal(capsys, argv, out, needle)


def test_store_rows_of_many_keys_is_linear(tmp_path):
    """Store.rows looks keys up in a set, never in the list it is given: at
    the cap of 10 000 cases a list made it 10^8 comparisons."""
    out = tmp_path / "out"
    out.mkdir()
    sweep_store._create_store(out / "sweep.db")
    store = sweep_store.Store(out / "sweep.db")
    keys = [f"{i:064x}" for i in range(1000)]
    with store._transaction() as db:  # one transaction, not 10 000 synced ones
        db.executemany("INSERT INTO cases (key, label, config, status) VALUES (?, '{}', '{}', 'claimed')",
                       [(k,) for k in keys])
    calls = []

    class Keys(list):
        def __contains__(self, key):  # a list's own lookup: what rows() must not use
            calls.append(key)
            return super().__contains__(key)

    assert len(store.rows(Keys(keys))) == 1000 and calls == []
    store.close()


@pytest.mark.slow
@pytest.mark.parametrize("workers", [-1, 0, True, 2.5, "2"])
def test_run_sweep_refuses_a_pool_of_no_workers_before_its_folder(tmp_path, workers):
    """Issue 18: Sweep.run(workers=-1) created its folder and looped for ever;
    run_sweep itself refuses, naming the argument, before anything exists."""
    from dampopt.errors import InputError

    sweep = sweep_cases.load_sweep(evaluate_sweep(tmp_path, [24.0]))
    with pytest.raises(InputError, match=r"^run_sweep: workers: expected an integer from 1 to 10000, got ") as err:
        sweep_compute.run_sweep(sweep, tmp_path / "out", workers=workers)
    assert isinstance(err.value, TypeError) == (not isinstance(workers, int) or workers is True)
    assert not (tmp_path / "out").exists()


def direct_cases(f: Path, sweep: sweep_cases.SweepSpec) -> list:
    """Each case of a loaded sweep built and validated on its own, as dampopt
    did before issue 18: the reference the composed cases must equal."""
    import copy

    from dampopt.config import read_yaml_file
    from dampopt.config.overrides import merge, set_key
    from dampopt.config.params import load_params
    from dampopt.config.reader import canonical_study, parse_study

    spec = read_yaml_file(f)
    out = []
    for c in sweep.cases:
        cfg = read_yaml_file(sweep.base)
        merge(cfg, copy.deepcopy(spec.get("set", {})))
        for k, v in c.label.items():
            set_key(cfg, k, v, f, k)
        cfg["study"] = f"{sweep.name}_{c.id}"
        canonical = canonical_study(cfg, sweep.base)
        params = (load_params(spec.get("params", "thesis"), parse_study(canonical, sweep.base))
                  if sweep.mode == "evaluate" else None)
        out.append((sweep_cases.case_key(canonical, sweep.mode, params), canonical, params))
    return out


@pytest.mark.slow
@pytest.mark.parametrize("mode,axes", [
    ("evaluate", "  - {key: tuned.mL.lower, values: [0, 0.2]}\n  - {key: fixed.m2, values: [24, 30.0]}\n"
                 "  - {key: tuned.mL.upper, values: [0.3, 0.6]}\n"
                 "  - {key: fixed.k2r, range: {from: 1.5e5, to: 2.3e5}}\n"
                 "samples: 3\n"),
    # two tuned bounds that each clip the one initial point: their groups meet in the form and are merged
    ("optimise", "  - {key: tuned.mL.upper, values: [0.1, 0.5]}\n  - {key: tuned.AL.upper, values: [0.002, 0.1]}\n"
                 "  - {key: grid.points, values: [60, 100]}\n"
                 "  - {key: objective.band_hz, values: [[12, 16], [10, 20]]}\n"),
])
def test_composed_cases_equal_cases_built_one_by_one(tmp_path, mode, axes):
    """Cases are composed from the changes of each group of axes, never
    validated one by one: their canonical studies, parameter values and keys
    are exactly those of building every case on its own."""
    base = tmp_path / "base.yaml"
    base.write_text("\n".join(line for line in (ROOT / "configs/modelA.yaml").read_text().splitlines()
                              if not line.startswith("multistart:"))
                    + "\nmultistart: {starts: 2, initial_points: [{AL: 0.05, Ap: 0.002, Ar: 0.0005, CL: 0.001, "
                      "kB: 5000, mL: 0.4, RL: 1.0e6}]}\n")
    f = tmp_path / "s.yaml"
    # warm: off: the cases as the axes make them (a later wave's search is the warm-start plan's, tests/test_sweep_warm.py)
    f.write_text(f"sweep: s\nbase: base.yaml\nmode: {mode}\nset: {{multistart: {{seed: 3}}}}\nwarm: off\naxes:\n{axes}")
    sweep = sweep_cases.load_sweep(f)
    assert len(sweep.cases) in (24, 16)
    assert [(c.key, c.config, c.params) for c in sweep.cases] == direct_cases(f, sweep)
    assert len({c.key for c in sweep.cases}) == len(sweep.cases)


@pytest.mark.slow
def test_the_shipped_sweeps_keep_their_keys(root):
    """Composed cases hash as before: the committed stores still hold every case."""
    for name in ("modelA_mass_travel", "modelA_robustness"):
        listing = json.loads((root / "results/sweeps" / name / "sweep.json").read_text())
        sweep = sweep_cases.load_sweep(root / "configs/sweeps" / f"{name}.yaml")
        assert [c.key for c in sweep.cases] == [c["key"] for c in listing["cases"]]


@pytest.mark.slow
def test_one_bad_value_among_9990_cases_is_refused_before_expansion(tmp_path, monkeypatch):
    """Issue 18: one bad value among 9990 cases was refused after every case
    was validated (31 s; 102 s per 200 cases on a declared model). Each value
    is now validated once on the base: 10 + 27 + 37 studies, not 9990."""
    from dampopt.config import reader

    f = tmp_path / "big.yaml"
    f.write_text(f"sweep: big\nbase: {ROOT / 'configs/modelA.yaml'}\nmode: evaluate\nparams: thesis\naxes:\n"
                 "  - {key: tuned.mL.upper, values: [0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.1, -1]}\n"
                 "  - {key: fixed.m2, grid: {from: 20, to: 40, points: 27}}\n"
                 "  - {key: fixed.k2r, grid: {from: 150000, to: 230000, points: 37}}\n")
    built = []
    real = reader.canonical_study
    monkeypatch.setattr(sweep_cases, "canonical_study", lambda raw, path: built.append(1) or real(raw, path))
    with pytest.raises(sweep_cases.ConfigError, match=r"^.*big.yaml: axes\[0\] tuned.mL.upper = -1: tuned.mL.lower: "
                                                    r"expected lower < upper, got 0 >= -1$"):
        sweep_cases.load_sweep(f)
    assert len(built) == 1 + 10  # the base, then the first axis' values: the bad one is the tenth
    built.clear()  # the bad value last: every value is validated, once
    f.write_text(f.read_text().replace(", -1]", "]").replace("grid: {from: 150000, to: 230000, points: 37}",
                                                             "values: [150000.0, 190000.0, -1]"))
    with pytest.raises(sweep_cases.ConfigError, match=r"big.yaml: axes\[2\] fixed.k2r = -1: fixed.k2r: "):
        sweep_cases.load_sweep(f)
    assert len(built) == 1 + 9 + 27 + 3
    built.clear()  # valid: the same studies and no more (fixed.m2 and fixed.k2r, both new to the base, do not meet)
    f.write_text(f.read_text().replace("190000.0, -1]", "190000.0, 230000.0]"))
    assert len(sweep_cases.load_sweep(f).cases) == 9 * 27 * 3 and len(built) == 1 + 9 + 27 + 3


def limited(kb: int):
    """A subprocess preexec setting a file-size limit (ulimit -f) of ``kb`` KiB."""
    import resource

    return lambda: resource.setrlimit(resource.RLIMIT_FSIZE, (kb * 1024, resource.RLIM_INFINITY))


@pytest.mark.slow
def test_a_file_size_limit_mid_sweep_is_one_line_and_a_rerun_completes(tmp_path):
    """Issue 18: a file-size limit (ulimit -f, EFBIG; a full disk alike)
    during a sweep gave a traceback. Now one line (exit 2), every finished
    case kept, no case marked failed, and a rerun without the limit computes
    only the rest; report under the limit leaves the previous report whole."""
    f = evaluate_sweep(tmp_path, [20.0 + 2 * i for i in range(8)])
    argv = [sys.executable, "-m", "dampopt", "sweep", f, "--out", "out", "--workers", "1", "--quiet"]
    r = subprocess.run(argv, cwd=tmp_path, env=ENV, capture_output=True, text=True, timeout=300,
                       preexec_fn=limited(48))  # the store of 8 results is about 86 KiB
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and r.stdout == "" and len(lines) == 1, r.stderr
    assert "cannot write sweep.db" in lines[0] and "every finished case is kept in sweep.db" in lines[0]
    stored = rows(tmp_path / "out")
    done = {k for k, row in stored.items() if row["status"] == "done"}
    assert 1 <= len(done) < 8 and all(row["status"] != "failed" for row in stored.values())
    r = subprocess.run(argv, cwd=tmp_path, env=ENV, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0 and f"({8 - len(done)} computed now, 0 failed)" in r.stdout, r.stderr
    assert all(row["status"] == "done" and row["computed"] == 1 for row in rows(tmp_path / "out").values())
    before = tree(tmp_path / "out")
    r = subprocess.run([sys.executable, "-m", "dampopt", "report", "out"], cwd=tmp_path, env=ENV,
                       capture_output=True, text=True, timeout=120, preexec_fn=limited(8))  # a PNG is ~30 KiB
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1 and "File too large" in lines[0], r.stderr
    assert tree(tmp_path / "out") == before  # no half-written figure, no temporary left
