"""The whole package type-checks: mypy reports zero errors on src/dampopt
(its settings are pyproject.toml's ``[tool.mypy]``). mypy is in the test
extra, so the full suite (and CI, which runs it) always checks."""

from pathlib import Path

import pytest
from mypy import api

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_mypy_reports_no_error_on_the_package(tmp_path):
    out, err, status = api.run(["--config-file", str(ROOT / "pyproject.toml"), "--cache-dir", str(tmp_path),
                                str(ROOT / "src" / "dampopt")])
    assert status == 0, out + err
