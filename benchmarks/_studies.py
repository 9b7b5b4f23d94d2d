"""What every benchmark does first: read its study configs, all of them
before anything runs, and end with one line and exit status 2 on a bad one,
as the command line does."""

from __future__ import annotations

import sys
from pathlib import Path

from dampopt import ConfigError, load_study
from dampopt.study import StudySpec


def load_studies(paths: list[str | Path], prog: str) -> list[StudySpec]:
    try:
        return [load_study(path) for path in paths]
    except ConfigError as err:
        print(f"{prog}: {err}", file=sys.stderr)
        sys.exit(2)
