import compileall
import importlib.util
import os
import sys
import sysconfig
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


def pytest_configure(config):
    """The package compiled to bytecode once, in the controlling process, before any test: with
    PYTHONDONTWRITEBYTECODE set (as on this machine) and an editable install, which pip does not
    compile, every process the suite starts (the CLI's, spawned and Dask workers, the painters)
    would otherwise compile dampopt from source on import (docs/benchmarks.md); the tests' own
    modules too (each test process imports them, workers unpickling their functions). And the
    installed packages, on every core, when they were installed uncompiled (the README's test
    command: `pip install --no-compile`, as pip compiles on one core; docs/development.md)."""
    if not hasattr(config, "workerinput"):
        for folder in (ROOT / "src" / "dampopt", ROOT / "tests"):
            compileall.compile_dir(folder, quiet=1)
        casadi = importlib.util.find_spec("casadi")
        if casadi and casadi.origin and not os.path.exists(importlib.util.cache_from_source(casadi.origin)):
            for folder in {sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]}:
                compileall.compile_dir(folder, quiet=2, workers=0)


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
