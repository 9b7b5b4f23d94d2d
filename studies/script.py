"""What the campaign scripts share: run ``main`` as the command line does, a
DampoptError (bad input, a folder that is not the campaign's) being one
line on stderr and its kind's exit status, not a traceback."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Callable

from dampopt.errors import DampoptError


def run(main: Callable[[], None]) -> None:
    try:
        main()
    except DampoptError as err:
        print(f"{Path(sys.argv[0]).name}: {err}", file=sys.stderr)
        sys.exit(err.exit_code)
