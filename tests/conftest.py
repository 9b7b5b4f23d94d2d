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
