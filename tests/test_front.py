"""Trade-off fronts (campaign/front.py, Study.front, dampopt front): a small
front comes out monotone with every point within its level, the schedule
re-solves a dominated point from its neighbours and the dominating point,
and bad input is refused in one line before any work."""

from __future__ import annotations

import csv
from types import SimpleNamespace

import pytest

from conftest import ROOT
from dampopt import cli
from dampopt.api import Front, Study
from dampopt.campaign import front
from dampopt.errors import InputError
from dampopt.results.plots import new_axes

#: a reduced multistart (as tests/test_api.py's): a front point in a fraction of a second
QUICK = {"multistart.starts": 4, "multistart.unscreened": 4, "multistart.tunnelling": 0}


@pytest.fixture(scope="module")
def modelA():
    return Study.from_yaml(ROOT / "configs/modelA.yaml").with_overrides(QUICK)


def _monotone_within_levels(f: Front) -> None:
    objectives = [p.objective for p in f.points]
    assert [p.level for p in f.points] == sorted(p.level for p in f.points)
    for tighter, looser in zip(objectives, objectives[1:]):
        assert looser <= tighter * (1 + 1e-6)  # the objective never rises as the level loosens
    for p in f.points:
        assert p.metric <= p.level * (1 + 1e-6), (p.level, p.metric)
        assert p.verified and not p.dominated
    assert f.monotone


@pytest.mark.slow
def test_a_small_mass_front_is_monotone_meets_its_levels_and_saves(modelA, tmp_path):
    f = modelA.front("mL", levels=[0.5, 0.1, 0.3], workers=1)
    _monotone_within_levels(f)
    assert [p.level for p in f.points] == [0.1, 0.3, 0.5]
    assert f.nominal.metric == pytest.approx(0.5, rel=1e-5)  # Model A's own bound, active
    assert f.points[-1].objective == pytest.approx(f.nominal.objective, rel=1e-6)
    assert f.thesis is not None and f.thesis.metric == 0.5  # reference.optimum, evaluated
    ax = new_axes()
    assert f.plot(ax=ax) is ax
    f.save(tmp_path / "front")
    back = Front.load(tmp_path / "front")
    assert [p.objective for p in back.points] == [p.objective for p in f.points]
    assert back.points[1].result.objective.value == f.points[1].objective
    with (tmp_path / "front" / "front.csv").open() as fh:
        header = next(csv.reader(fh))
    assert header[0] == "level (kg)" and "mL (kg)" in header and "AL (m^2)" in header
    assert sorted(p.name for p in (tmp_path / "front" / "points").iterdir()) == ["00", "01", "02"]
    with pytest.raises(ValueError, match="computed front"):
        back.save(tmp_path / "again")


@pytest.mark.slow
def test_a_travel_front_meets_its_limits(modelA):
    f = modelA.front("travel_ratio", levels=[1.0, 2.0], workers=1)
    _monotone_within_levels(f)
    assert f.points[-1].metric == pytest.approx(2.0, rel=1e-5)  # the limit is active at the optimum


@pytest.mark.slow
def test_default_levels_run_from_the_bisected_tight_end_to_the_loose_end(modelA):
    f = modelA.front("travel_ratio", points=2, workers=1)
    _monotone_within_levels(f)
    assert "bisection" in f.levels_rule and len(f.points) == 2
    assert f.points[0].improvement_pct > 0  # the tight end still beats the baseline
    assert f.points[-1].level > 2  # the travel at the optimum with its limit (2) off
    assert f.points[-1].objective < f.nominal.objective


def _result(value: float, x: float) -> SimpleNamespace:
    """What the schedule reads of a Result: the objective and the design."""
    return SimpleNamespace(objective=SimpleNamespace(value=value), parameters={"x": x}, tuned=["x"])


def test_a_dominated_point_is_resolved_from_its_neighbours_and_the_dominating_point():
    # pass 1 (loose -> tight) misses level 2's optimum: level 1, tighter, does better
    first = {3: 3.9, 2: 4.3, 1: 4.2, 0: 4.4}
    calls: list[tuple[int, list[float]]] = []

    def solve(i, seeds):
        calls.append((i, [s["x"] for s in seeds]))
        return _result(first[i] if len(calls) <= 4 else 4.1, 10.0 * i + len(calls))

    solved, resolved, _ = front.passes(4, solve, [{"x": -1.0}])
    assert [c[0] for c in calls] == [3, 2, 1, 0, 2]
    assert calls[0][1] == [-1.0] and calls[1][1] == [31.0]  # pass 1: each from the looser point just solved
    # pass 2: level 2 from its neighbours (levels 1 and 3) and the dominating point (level 1)
    assert calls[4] == (2, [13.0, 31.0])
    assert [r.objective.value for r in solved] == [4.4, 4.2, 4.1, 3.9] and resolved == [False, False, True, False]
    assert all(front.dominator(solved, i) is None for i in range(4))


def test_a_point_still_dominated_after_pass_2_keeps_its_better_solve_and_is_reported():
    values = iter([3.9, 4.3, 4.2, 4.4, 4.35])  # the re-solve of level 2 comes out worse than pass 1's
    solved, resolved, _ = front.passes(4, lambda i, seeds: _result(next(values), float(i)), [{"x": 0.0}])
    assert solved[2].objective.value == 4.3 and resolved[2]
    assert front.dominator(solved, 2) == 1


@pytest.mark.parametrize("args, flag, words", [
    (["--metric", "working_space"], "--metric", "needs vehicle: free"),
    (["--metric", "mL", "--levels", "0.1"], "--levels", "2 to 64"),
    (["--metric", "mL", "--levels", "0,0.5"], "--levels", "> 0"),
    (["--metric", "mL", "--levels", "0.2,0.2"], "--levels", "given twice"),
    (["--metric", "mL", "--levels", "0.1,x"], "--levels", "comma-separated numbers"),
    (["--metric", "mL", "--levels", "0.1,inf"], "--levels", "finite"),
    (["--metric", "mL", "--levels", "0.1,0.2", "--points", "3"], "--points", "not both"),
    (["--metric", "mL", "--points", "1"], "--points", "from 2 to 64"),
    (["--metric", "kB"], "--metric", "invalid choice"),
    (["--metric", "mL", "--workers", "0"], "--workers", "from 1"),
])
def test_the_command_refuses_bad_input_in_one_line_before_any_work(root, tmp_path, capsys, args, flag, words):
    out = tmp_path / "front"
    assert cli.main(["front", str(root / "configs/modelA.yaml"), *args, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and flag in err and words in err, err
    assert not out.exists()


def test_the_command_refuses_a_folder_dampopt_did_not_write(root, tmp_path, capsys):
    (tmp_path / "mine.txt").write_text("not dampopt's")
    assert cli.main(["front", str(root / "configs/modelA.yaml"), "--metric", "mL", "--out", str(tmp_path)]) == 2
    assert "did not write" in capsys.readouterr().err
    assert (tmp_path / "mine.txt").read_text() == "not dampopt's"


def test_the_api_names_the_argument(modelA, root):
    with pytest.raises(InputError, match="Study.front: metric: expected one of"):
        modelA.front("stiffness")
    with pytest.raises(InputError, match="Study.front: metric: travel_ratio: .* no decoupler travel"):
        Study.from_yaml(root / "configs/tuned_mass.yaml").front("travel_ratio")
    with pytest.raises(InputError, match="Study.front: levels"):
        modelA.front("harshness", levels="1.0,1.1")
    with pytest.raises(InputError, match="Study.front: workers"):
        modelA.front("harshness", workers=0)
