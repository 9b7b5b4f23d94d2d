"""Issue 20, item 3, the four rooms of campaign/: the cases' warm-start
seeds are the nearest earlier cases by the one distance, found without
sorting every pair; the store finds rows through its key's index; the
report is built from SweepResults and Result objects: each case's own
verdict (``Result.verified``), the harshness band its result records, and a
Pareto front against each tuned parameter an axis bounds (no parameter
name written into the report)."""

import json
import re
from pathlib import Path

import numpy as np
import pytest

from dampopt import Sweep, SweepResults
from dampopt.campaign import cases as sweep_cases, report as sweep_report, store as sweep_store
from dampopt.errors import StoreError

ROOT = Path(__file__).resolve().parents[1]


def _nearest_by_sorting(labels, first, wave, n):
    """The seeds as the sweep planned them before issue 20: every earlier case sorted by the distance."""
    keys = list(labels[0])
    numbers = {k: [lab[k] for lab in labels if isinstance(lab[k], (int, float))] for k in keys}
    spans = {k: (max(v) - min(v)) or 1.0 for k, v in numbers.items() if v}

    def distance(a, b):
        return sum(((a[k] - b[k]) / spans[k]) ** 2 if k in spans and all(isinstance(x[k], (int, float))
                   for x in (a, b)) else float(a[k] != b[k]) for k in keys)

    def earlier(i):
        return 0 if i < first else first + (i - first) // wave * wave

    return [tuple(sorted(range(earlier(i)), key=lambda j: (distance(lab, labels[j]), j))[:n])
            for i, lab in enumerate(labels)]


@pytest.mark.parametrize("kind", ["grid", "random", "with a model axis", "mixed"])
def test_warm_start_seeds_are_the_nearest_earlier_cases(kind):
    """Ties (a grid's equal distances), a categorical axis and an axis mixing
    numbers and lists give the seeds of sorting every earlier case."""
    rng = np.random.default_rng(7)
    a = [0.1 * i for i in range(7)]
    b = [1, 2, 3, 4, 5] if kind == "grid" else list(rng.uniform(0, 1e5, 5))
    labels = [{"x": x, "y": y} for x in a for y in b]
    if kind == "with a model axis":
        labels = [dict(lab, model=m) for lab in labels for m in ("modelA", "modelB", [1, 2])]
    if kind == "mixed":
        labels = [dict(lab, band=[10, 20] if i % 3 else 15.0) for i, lab in enumerate(labels)]
    for first, wave, n in ((4, 4, 2), (2, 4, 2), (3, 3, 5), (1, 10, 1)):
        assert sweep_cases._nearest_earlier(labels, first, wave, n) == _nearest_by_sorting(labels, first, wave, n)


def test_store_rows_are_found_through_the_key_index(tmp_path):
    """rows(keys) asks SQLite for those keys by the primary key's index, in
    chunks below its parameter limit, and reads nothing else: a corrupt row
    not asked for is not in the way, one asked for is named."""
    sweep_store._create_store(tmp_path / "sweep.db")
    store = sweep_store.Store(tmp_path / "sweep.db")
    keys = [f"{i:064x}" for i in range(3 * sweep_store.KEYS_PER_QUERY)]
    with store._transaction() as db:
        db.executemany("INSERT INTO cases (key, label, config, status, attempts) VALUES (?, '{}', '{}', 'claimed', ?)",
                       [(k, "x" if i == 5 else 1) for i, k in enumerate(keys)])
    statements: list[str] = []
    store.db.set_trace_callback(statements.append)
    wanted = keys[6:2 * sweep_store.KEYS_PER_QUERY + 7]  # spans three chunks
    rows = store.rows(wanted)
    store.db.set_trace_callback(None)
    assert list(rows) == wanted and all(isinstance(r, sweep_store.Row) and r.attempts == 1 for r in rows.values())
    assert len(statements) == 3
    for sql in statements:
        plan = " ".join(str(r[-1]) for r in store.db.execute(f"EXPLAIN QUERY PLAN {sql}"))
        assert "USING INDEX sqlite_autoindex_cases_1 (key=?)" in plan, plan
    with pytest.raises(StoreError, match=f"case {keys[5][:16]}, column attempts: "):
        store.rows(keys[4:6])
    store.close()


def test_pareto_front_is_the_cases_no_other_dominates():
    """The one-pass front equals the definition (no case with as little cost
    and as much gain, one strictly), ties and duplicates included."""
    rng = np.random.default_rng(4)
    for _ in range(50):
        n = int(rng.integers(1, 40))
        cost, gain = rng.integers(0, 6, n).astype(float), rng.integers(0, 6, n).astype(float)
        pairwise = sorted((i for i in range(n) if not any(
            gain[j] >= gain[i] and cost[j] <= cost[i] and (gain[j] > gain[i] or cost[j] < cost[i])
            for j in range(n))), key=lambda i: (cost[i], i))
        assert sweep_report.pareto_front(cost, gain) == pairwise


def test_the_surface_names_at_most_twelve_values_an_axis_and_labels_cells_only_where_they_fit():
    """A 25 × 40 sweep's surface named every value (40 overlapping tick labels) and wrote 1000 overlapping
    cell values; an axis now names at most ``TICKS`` of its values, evenly spaced from the first."""
    for n in (1, 10, 12, 13, 25, 40, 101):
        values = [round(0.1 * i, 4) for i in range(n)]
        at, names = sweep_report._ticks(values)
        assert len(at) <= sweep_report.TICKS and at[0] == 0 and names == [f"{values[i]:g}" for i in at]
        assert len(at) == n if n <= sweep_report.TICKS else len(set(np.diff(list(at)))) == 1


def test_the_report_of_a_sweep_without_mL_comes_from_its_results(tmp_path):
    """A sweep over the RL bound and the vehicle mass: the table's verdicts are
    each Result's own, the harshness axis names the band the results record,
    and the Pareto fronts are against harshness and RL (the tuned parameter
    an axis bounds), none against mL."""
    f = tmp_path / "rl.yaml"
    f.write_text(f"sweep: rl\nbase: {ROOT / 'configs/modelA.yaml'}\nmode: evaluate\nparams: thesis\n"
                 "set: {constraints: {harshness: {band_hz: [40, 120]}}}\naxes:\n"
                 "  - {key: tuned.RL.upper, values: [4.0e8, 8.0e8]}\n  - {key: fixed.m2, values: [24, 30]}\n")
    results = Sweep.from_yaml(f).run(tmp_path / "out", workers=1)
    assert results.summary.computed == 4 and results.summary.failed == 0
    done = results.results()
    assert all(r is not None and r.harshness.band_hz == (40.0, 120.0) for r in done)
    text = (tmp_path / "out" / "report.md").read_text()
    table = [line.split(" | ") for line in text.splitlines() if re.match(r"\| \d+ \|", line)]
    assert [row[-2] for row in table] == ["yes" if r.verified else "**no**" for r in done]
    assert [row[-3] for row in table] == ["yes" if r.fair else "**no**" for r in done]
    assert [float(row[3]) for row in table] == [round(r.improvement_pct[r.objective.metric], 2) for r in done]
    figures = re.findall(r"!\[[^]]*\]\(([^)]+)\)", text)
    assert figures == ["surface.png", "pareto_harshness.png", "pareto_RL.png"]
    assert all((tmp_path / "out" / png).is_file() for png in figures)
    assert "improvement against RL" in text and "mL" not in text
    # the folder read back is the same: the table of SweepResults has the report's verdicts
    again = SweepResults.load(tmp_path / "out")
    assert [row["verified"] for row in again.table] == [r.verified for r in done]
    assert json.loads((tmp_path / "out" / "sweep.json").read_text())["axes"] == ["tuned.RL.upper", "fixed.m2"]


def test_a_done_row_whose_result_is_no_result_json_is_named(tmp_path):
    """A done case's stored result is read by the Result model itself: a row
    whose result lacks a section is one line naming the case and the section."""
    sweep_store._create_store(tmp_path / "sweep.db")
    store = sweep_store.Store(tmp_path / "sweep.db")
    store.db.execute("INSERT INTO cases (key, label, config, status, result) VALUES ('k', '{}', '{}', 'done', ?)",
                     (json.dumps({"study": "s"}),))
    with pytest.raises(StoreError, match=r"case k, column result: model is missing; "):
        store.rows(["k"])
    store.close()
