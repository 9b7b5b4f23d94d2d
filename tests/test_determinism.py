"""Issue 18, item 6: the same config gives the same results on 1 or 2
workers and run after run, whatever order the starts finish in, except for
the fields that record the run itself. Those are read from docs/results.md
("Determinism"), so the documented list is the one the results are held to."""

import copy
import csv
import json
import re
import time
from pathlib import Path

import numpy as np
import pytest

from dampopt import Study
from dampopt.optimise import multistart
from dampopt.optimise.basins import group
from dampopt.optimise.problem import Solve, WarmState
from dampopt.results import jobs

ROOT = Path(__file__).resolve().parents[1]
#: 4 basins (one exchanged), two screening groups, unscreened and tunnelling starts; ~3 s a run
SMALL = {"multistart.starts": 32, "multistart.unscreened": 8, "multistart.tunnelling": 8, "multistart.seed": 3}

_SCREEN, _SOLVE, _TUNNEL = multistart._screen, multistart._solve, multistart._tunnel


def recorded() -> tuple[list[list[str]], list[str]]:
    """(result.json keys as paths, starts.csv columns) that docs/results.md lists as recording the run."""
    section = (ROOT / "docs/results.md").read_text().split("\n## Determinism\n")[1].split("\n## ")[0]

    def listed(file: str) -> list[str]:
        line = next(l for l in section.splitlines() if l.startswith(f"* in `{file}`:"))
        return re.findall(r"`([\w.]+)`", line.split(":", 1)[1])
    return [k.split(".") for k in listed("result.json")], listed("starts.csv")


def without_run(doc: dict) -> dict:
    doc = copy.deepcopy(doc)
    for *parents, key in recorded()[0]:
        at = doc
        for p in parents:
            at = at[p]
        del at[key]  # a listed key that is missing fails here: the list and result.json must agree
    return doc


def starts_rows(folder: Path) -> list[list[str]]:
    """starts.csv without its run-recording columns."""
    with (folder / "starts.csv").open(newline="") as f:
        rows = list(csv.reader(f))
    assert set(recorded()[1]) <= set(rows[0])  # the documented columns exist
    keep = [i for i, c in enumerate(rows[0]) if c not in recorded()[1]]
    return [[row[i] for i in keep] for row in rows]


def _held_back(state, job):
    """Screening with the first group held back, so that the second ends first."""
    if job[0] == 0:
        time.sleep(0.3)
    return _SCREEN(state, job)


def _late(job) -> None:
    if job[0] % 2 == 0:  # every other start finishes late
        time.sleep(0.02)


def _late_solve(state, job):
    _late(job)
    return _SOLVE(state, job)


def _late_tunnel(state, job):
    _late(job)
    return _TUNNEL(state, job)


@pytest.mark.slow
def test_the_same_study_gives_the_same_results_on_1_and_2_workers_in_any_finishing_order(tmp_path, monkeypatch):
    """One worker, two, and two again with the first screening group held
    back and every other start finishing late: result.json (without the
    listed fields), starts.csv (without its time column, in start order) and
    every plot are the same."""
    study = Study.from_yaml(ROOT / "configs/modelB_relaxed.yaml").with_overrides(SMALL)
    finished: list[list[int]] = []  # per run, the starts in the order they finished

    class Appender(jobs.CsvAppender):  # what run_to_folder streams as starts finish
        def append(self, row):
            finished[-1].append(int(row[0]))
            super().append(row)

    monkeypatch.setattr(jobs, "CsvAppender", Appender)
    runs = {"one": 1, "two": 2, "again": 2}
    for name, workers in runs.items():
        if name == "again":
            monkeypatch.setattr(multistart, "_screen", _held_back)
            monkeypatch.setattr(multistart, "_solve", _late_solve)
            monkeypatch.setattr(multistart, "_tunnel", _late_tunnel)
        finished.append([])
        study.run(tmp_path / name, workers=workers)

    docs = {name: json.loads((tmp_path / name / "result.json").read_text()) for name in runs}
    one = docs["one"]
    assert len(one["basins"]) >= 3 and one["basins"][0]["converged_objective"] is not None
    assert all(one["multistart"][k] for k in ("unscreened_starts", "tunnelling_starts", "candidates_screened"))
    assert [d["multistart"]["workers"] for d in docs.values()] == list(runs.values())
    n = one["multistart"]["starts"]
    # worth something only if the starts finished in different orders, none in start order
    assert len({tuple(o) for o in finished}) == 3 and all(sorted(o) == list(range(n)) != o for o in finished)
    rows = {name: starts_rows(tmp_path / name) for name in runs}
    assert [int(r[0]) for r in rows["one"][1:]] == list(range(n))  # the finished file: in start order
    plots = {name: {p.name: p.read_bytes() for p in (tmp_path / name).glob("*.png")} for name in runs}
    assert len(plots["one"]) == len(one["plots"]) >= 5
    for name in ("two", "again"):
        assert without_run(docs[name]) == without_run(one), name
        assert rows[name] == rows["one"], name
        assert plots[name] == plots["one"], name


def _record(index: int, objective: float, active: tuple[str, ...] = ()) -> multistart.StartRecord:
    z = np.full(2, index / 10)
    solve = Solve(z=z, x=z, status="Solve_Succeeded", success=True, iterations=10, objective=objective, violation=0.0, warm=WarmState(z, z, z), active=active)
    return multistart.StartRecord(index=index, x0=z, result=solve, time_s=0.01)


def test_basins_and_representatives_do_not_depend_on_the_order_records_come_in():
    """Ties in objective (a flat optimum's starts can end at one value) go
    to the lowest start index, whichever record came first."""
    records = [_record(0, 2.0), _record(1, 1.0), _record(2, 1.0), _record(3, 1.0 + 1e-6),
               _record(4, 1.0, ("AL at lower bound",))]
    for order in (records, records[::-1], records[2:] + records[:2]):
        basins = group(order)
        assert [sorted(r.index for r in b.records) for b in basins] == [[1, 2, 3], [4], [0]]
        assert [b.representative.index for b in basins] == [1, 4, 0]


#: the unscreened sample of a two-parameter study in batches of 3: no screening, no tunnelling; ~1 s a run
BATCHED = ("model: modelA\ntuned: {AL: [0.001, 0.1], mL: [0, 0.5]}\n"
           "objective: {metric: relative_position, band_hz: [12, 16]}\n"
           "constraints: {travel_ratio: {limit: 2}, rod_area: {k: 0.625}}\n"
           "multistart: {starts: 2, seed: 3, screen_factor: 1, unscreened: BUDGET, batch: 3, tunnelling: 0}\n")


def _batched(tmp_path: Path, budget: int, workers: int = 1):
    from dampopt import load_study
    from dampopt.optimise.runner import optimise

    path = tmp_path / f"batched_{budget}.yaml"
    path.write_text(BATCHED.replace("BUDGET", str(budget)))
    return optimise(load_study(path), workers=workers)


def _sample(outcome) -> list[tuple]:
    """The budget's starts (after the 2 plain ones, also unscreened with screen_factor 1)."""
    return [(r.index, tuple(r.x0), r.status, r.objective) for r in outcome.records
            if r.origin is multistart.Origin.UNSCREENED and r.index >= 2]


def _search_line(outcome) -> str:
    from dampopt.results.postprocess import summarise
    from dampopt.results.report import summary

    doc = summarise(outcome).to_dict()
    return next(line for line in summary(doc, "out").splitlines() if line.startswith("  search:"))


@pytest.mark.slow
def test_the_unscreened_sample_stops_at_its_budget_and_its_points_do_not_depend_on_the_batches_run(tmp_path):
    """A budget of two batches: both run (299 starts are far off), the stop
    and the summary say so, and the records are the same on 1 and 2 workers;
    with a budget of three batches the first two batches' starts are the same
    starts."""
    two = _batched(tmp_path, 6)
    assert two.stop.to_dict() == {"batch": 3, "budget": 6, "batches": 2, "reason": "budget spent"}
    e = two.evidence
    assert not e.conclusive and e.n == 8  # the 2 plain starts (screen_factor 1) are a sample too
    assert _search_line(two) == (
        f"  search: 8 independent starts, {e.w} basin{'s' if e.w > 1 else ''}; expected unseen share "
        f"{100 * e.unseen_probability:.1f} % (Boender–Rinnooy Kan); a 1 % basin would have been seen with 8 % "
        f"probability: NOT conclusive (299 starts needed, budget of 6 spent)")
    assert [k for k, *_ in _sample(two)] == list(range(2, 8))
    assert _sample(_batched(tmp_path, 6, workers=2)) == _sample(two)
    three = _batched(tmp_path, 9)
    assert three.stop.batches == 3 and _sample(three)[:6] == _sample(two)
    first = multistart.unscreened_points(3, 0, 3, 2)
    assert np.allclose([t.to_unit(x) for t, x in zip(three.study.tuned, _sample(three)[0][1])], first[0])


def test_the_unscreened_sample_stops_after_the_first_batch_where_the_rule_holds(tmp_path, monkeypatch):
    """With the rule's sample size lowered to 3 starts (a basin of 70 % of the
    space seen with 95 %: 1 − 0.3³ = 0.973), the search stops after
    the first batch at which the expected unseen share is within its limit,
    whatever the workers, before its budget of 30, and the summary says so."""
    from dampopt.optimise import basins

    monkeypatch.setattr(basins, "DETECT_SHARE", 0.7)
    monkeypatch.setattr(basins, "DETECT_STARTS", 3)  # what DETECT_SHARE gives: starts_needed's floor
    runs = [_batched(tmp_path, 30, workers) for workers in (1, 2)]
    stop = runs[0].stop
    assert stop.reason == "rule met" and 2 <= stop.batches < 10 and runs[0].evidence.conclusive
    assert _sample(runs[1]) == _sample(runs[0]) and runs[1].stop == stop
    assert len(_sample(runs[0])) == 3 * stop.batches
    assert _search_line(runs[0]).endswith(f"probability: conclusive ({stop.batches} batches of 3, rule met)")

    def evidence(batches: int):
        return basins.SearchEvidence.of(group([r for r in runs[0].records if r.index < 2 + 3 * batches]),
                                        multistart.Origin.UNSCREENED)
    assert evidence(stop.batches).conclusive and not evidence(stop.batches - 1).conclusive
