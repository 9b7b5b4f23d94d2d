"""Issue 19, item 3: a sweep builds once per structure and warm-starts its
cases in waves, each seeded case once its seeds are settled.

Studies that differ only in the numbers the NLP takes as parameters (tuned
bounds, limits) share one NLP (``runner.Structures``) and give what a fresh
build gives; a sweep's schedule (waves by case order, seeds from earlier
waves only) follows from the file; the table does not depend on the number
of workers, and a sweep killed part-way resumes to the table of an
uninterrupted one."""

import os
import signal
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from dampopt.campaign import cases as sweep_cases
from dampopt.config.reader import parse_study
from dampopt.optimise import runner
from dampopt.optimise.runner import Structures
from test_sweep import children, dampopt, rows, table

ROOT = Path(__file__).resolve().parents[1]
SEARCH = {"starts": 4, "screen_factor": 1, "unscreened": 2, "tunnelling": 4, "seed": 2}
WARM = """
sweep: warm
base: {base}
mode: optimise
set: {{multistart: {{starts: 4, screen_factor: 1, unscreened: 2, tunnelling: 4}}}}
warm: {{wave: 2, seeds: 1, multistart: {{starts: 2, unscreened: 0, tunnelling: 0}}}}
axes:
  - {{key: tuned.mL.upper, values: [0.3, 0.5]}}
  - {{key: constraints.travel_ratio.limit, values: [2, 3]}}
"""


def _study(**changes):
    from dampopt import Study

    overrides = {f"multistart.{k}": v for k, v in SEARCH.items()}
    return Study.from_yaml(ROOT / "configs/modelA.yaml").with_overrides({**overrides, **changes}).spec


@pytest.mark.slow
def test_studies_of_one_structure_share_one_nlp_and_give_what_a_fresh_build_gives():
    structures = Structures(compile=False)
    a = _study()
    b = _study(**{"tuned.mL.upper": 0.3, "constraints.travel_ratio.limit": 3, "constraints.rod_area.k": 0.5})
    key = "modelA"  # the caller names the structure (a sweep: ``structure_key``)
    nlp_a, nlp_b = structures.nlp(a, key), structures.nlp(b, key)
    assert len(structures) == 1 and nlp_a._oracle is nlp_b._oracle
    # the screening NLP too is built once and viewed for each study
    assert nlp_a.coarse._oracle is nlp_b.coarse._oracle and nlp_b.coarse.fns.study is b
    assert not np.allclose(nlp_a.case_values(), nlp_b.case_values())
    for study, nlp in ((a, nlp_a), (b, nlp_b)):
        shared = runner.optimise(study, workers=1, nlp=nlp, compile=False)
        fresh = runner.optimise(study, workers=1, compile=False)
        assert shared.verification.objective_value == pytest.approx(fresh.verification.objective_value, rel=1e-9)
        assert np.allclose(shared.x, fresh.x, rtol=1e-6)
        assert shared.verification.feasible
    assert [c.limit for c in nlp_b.fns.study.constraints if c.quantity.key == "travel_ratio"] == [3]
    assert b.tuned[-2].upper == 0.3


def test_the_schedule_follows_from_the_file(tmp_path):
    f = tmp_path / "warm.yaml"
    f.write_text(WARM.format(base=ROOT / "configs/modelA.yaml"))
    cases = sweep_cases.load_sweep(f).cases
    assert [c.wave for c in cases] == [0, 0, 1, 1]
    # (0.5, 2) is nearest (0.3, 2); (0.5, 3) nearest (0.3, 3): only earlier waves seed
    assert [c.seeds for c in cases] == [(), (), (0,), (1,)]
    assert [c.config["multistart"]["starts"] for c in cases] == [4, 4, 2, 2]
    assert [c.config["multistart"]["screen_factor"] for c in cases] == [1] * 4
    # one full search first, then waves of two: cases 1 and 2 are seeded from case 0 alone, 3 from 1 and 2
    f.write_text(WARM.format(base=ROOT / "configs/modelA.yaml").replace("warm: {wave: 2, seeds: 1", "warm: {first: 1, wave: 2, seeds: 2"))
    cases = sweep_cases.load_sweep(f).cases
    assert [c.wave for c in cases] == [0, 1, 1, 2]
    assert [c.seeds for c in cases] == [(), (0,), (0,), (1, 2)]
    f.write_text(WARM.format(base=ROOT / "configs/modelA.yaml").replace("warm: {", "warm: off\n#"))
    assert [(c.wave, c.seeds) for c in sweep_cases.load_sweep(f).cases] == [(0, ())] * 4


def test_a_bad_seeded_search_is_refused_naming_its_key(tmp_path, capsys):
    from dampopt import cli

    f = tmp_path / "warm.yaml"
    f.write_text(WARM.format(base=ROOT / "configs/modelA.yaml").replace("starts: 2,", "starts: 0,"))
    assert cli.main(["sweep", str(f), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "warm.multistart" in err and "starts" in err
    assert not (tmp_path / "o").exists()


@pytest.mark.slow
def test_the_table_is_the_same_on_one_or_two_workers_and_after_a_kill(tmp_path):
    """Seeded cases start from their seeds' optima as stored, each claimed
    only once its seed cases are settled: one worker, two workers, and a
    sweep killed once a case is done then resumed, give one table."""
    f = tmp_path / "warm.yaml"
    f.write_text(WARM.format(base=ROOT / "configs/modelA.yaml"))
    for name, workers in (("one", 1), ("two", 2)):
        p = dampopt("sweep", f, "--out", tmp_path / name, "--workers", workers, "--quiet", cwd=tmp_path)
        assert p.wait(timeout=300) == 0, p.stderr.read()
    assert table(tmp_path / "one") == table(tmp_path / "two") and len(table(tmp_path / "one")) == 4
    planned, stored = sweep_cases.load_sweep(f).cases, rows(tmp_path / "two")
    key_of = {c.id: c.key for c in planned}
    for c in planned:  # on two workers too, no case was claimed before the cases it starts from were done
        assert all(stored[c.key]["claimed_at"] >= stored[key_of[i]]["finished_at"] for i in c.seeds), c.id
    assert sum(1 for c in planned if c.seeds) == 2
    p = dampopt("sweep", f, "--out", tmp_path / "k", "--workers", "1", "--quiet", cwd=tmp_path)
    deadline = time.time() + 120
    while time.time() < deadline and not ((tmp_path / "k" / "sweep.db").exists() and
                                          any(r["status"] == "done" for r in _rows(tmp_path / "k"))):
        time.sleep(0.05)
    workers = children(p.pid)
    os.kill(p.pid, signal.SIGKILL)
    p.wait()
    assert 1 <= len(table(tmp_path / "k")) < 4
    deadline = time.time() + 15
    while any(Path(f"/proc/{w}").exists() for w in workers) and time.time() < deadline:
        time.sleep(0.1)
    r = dampopt("sweep", f, "--out", tmp_path / "k", "--workers", "2", "--quiet", cwd=tmp_path)
    assert r.wait(timeout=300) == 0, r.stderr.read()
    assert table(tmp_path / "k") == table(tmp_path / "one")
    seeded = [row["result"] for row in rows(tmp_path / "one").values() if row["result"]["multistart"]["initial_points"]]
    assert len(seeded) == 2  # the second wave started from the first's optima


def _rows(folder):
    try:
        return list(rows(folder).values())
    except Exception:  # noqa: BLE001 — the store is being created
        return []
