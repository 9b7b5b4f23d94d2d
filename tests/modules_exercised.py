"""A pytest plugin: which modules of src/dampopt no test of this run calls a
function of (in the pytest process; a subprocess's calls are not seen).

    PYTHONPATH=src:tests python -m pytest -p modules_exercised -m "not slow" -n 0

checks that the fast suite exercises every module (docs/development.md,
"The fast suite"); it needs no coverage package. A package's ``__init__``
and a module of constants only have no function to call: listed, and judged
by hand.
"""

from __future__ import annotations

import sys
import threading
from pathlib import Path

import dampopt

SRC = str(Path(dampopt.__file__).parent)
_seen: set[str] = set()


def _call(frame, event, arg):
    code = frame.f_code
    if code.co_filename.startswith(SRC) and code.co_name != "<module>":
        _seen.add(code.co_filename)
    return None  # no line events: only calls are counted


def pytest_configure(config):
    sys.settrace(_call)
    threading.settrace(_call)


def pytest_terminal_summary(terminalreporter):
    sys.settrace(None)
    threading.settrace(None)
    missed = sorted(str(p.relative_to(SRC)) for p in Path(SRC).rglob("*.py") if str(p) not in _seen)
    terminalreporter.write_line(f"modules of dampopt with no function called in-process: {', '.join(missed) or 'none'}")
