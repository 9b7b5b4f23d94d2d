"""The whole package type-checks: mypy reports zero errors on src/dampopt
(its settings are pyproject.toml's ``[tool.mypy]``). mypy is in the test
extra, so the full suite (and CI, which runs it) always checks."""

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_mypy_reports_no_error_on_the_package(tmp_path):
    # in a process of its own: run in the test process, mypy's ~2 million objects stayed there, and every
    # later full garbage collection of that process (pytest runs five at its end) took ~3 s
    p = subprocess.run([sys.executable, "-m", "mypy", "--config-file", str(ROOT / "pyproject.toml"),
                        "--cache-dir", str(tmp_path), str(ROOT / "src" / "dampopt")],
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stdout + p.stderr
