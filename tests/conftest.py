import os
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).parent))
# subprocesses (python -m dampopt, examples, Dask workers) import this checkout's
# src whatever their working directory: a relative PYTHONPATH=src would otherwise
# miss it there and fall back to whichever dampopt is installed
os.environ["PYTHONPATH"] = os.pathsep.join([str(ROOT / "src"),
                                           *filter(None, os.environ.get("PYTHONPATH", "").split(os.pathsep))])
# every test study is a graph of its own: compiling each (optimise.compiled)
# would cost more than it saves; tests/test_compiled.py switches it on
os.environ["DAMPOPT_COMPILE"] = "off"
# bytecode written by whichever process of the suite first imports a module (the tests', the CLI's,
# spawned and Dask workers, the painters; before they start: this runs as the suite starts). Where
# PYTHONDONTWRITEBYTECODE is set (as on this machine), with an editable install and the test command's
# `pip install --no-compile`, every process would otherwise compile from source all it imports; and
# compiling the whole environment up front (5056 files, 11 s on two cores) compiled mostly what no test
# imports (docs/development.md)
os.environ.pop("PYTHONDONTWRITEBYTECODE", None)
sys.dont_write_bytecode = False

#: the test files that take longest under `-n 2` (one full run's --durations, summed per file), slowest
#: first: pytest-xdist hands out whole files in collection order (pyproject: --no-loadscope-reorder),
#: so these start first and the short ones fill in at the end, instead of a long file starting last
#: while the other process idles (ordered by test count, as xdist would, the run ended 87 s apart)
SLOWEST_FIRST = ("test_shipped.py", "test_sweep.py", "test_unaided.py", "test_executors.py", "test_dask_sweep.py",
                 "test_event_constraint.py", "test_folders_fuzz.py", "test_cli.py", "test_compiled.py",
                 "test_embodiments.py", "test_events.py", "test_sweep_warm.py", "test_determinism.py",
                 "test_road.py", "test_bad_inputs.py", "test_types.py", "test_damping_rule.py", "test_declared.py",
                 "test_fuzz.py", "test_studies.py", "test_front.py", "test_robust.py", "test_minmax_reference.py",
                 "test_robust_mean.py", "test_api_arguments.py", "test_api.py", "test_safety.py",
                 "test_process_state.py", "test_ride_handling.py", "test_sensitivity.py")


def pytest_collection_modifyitems(items):
    """``SLOWEST_FIRST``'s files first, then the others with the most tests first (xdist's own
    order); a file's tests stay together and in order."""
    rank = {name: i for i, name in enumerate(SLOWEST_FIRST)}
    count: dict[Path, int] = {}
    for item in items:
        count[item.path] = count.get(item.path, 0) + 1
    items.sort(key=lambda item: (rank.get(item.path.name, len(rank)), -count[item.path]))


@pytest.fixture
def root() -> Path:
    return ROOT


@pytest.fixture
def no_work(monkeypatch):
    """Any optimisation, evaluation or sweep started fails the test (raises WorkStarted)."""
    from dampopt.api import Study
    from refusal import WorkStarted

    def work(*a, **k):
        raise WorkStarted("work started: the input was not refused")
    for name in ("run", "optimise", "evaluate", "characterise", "sensitivity"):
        monkeypatch.setattr(Study, name, work)
    monkeypatch.setattr("dampopt.campaign.compute.run_sweep", work)
