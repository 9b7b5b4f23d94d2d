"""Shared by the bad-input tests: the marker of work that should not have
started, and a snapshot of a folder to show nothing was touched."""

from pathlib import Path


class WorkStarted(Exception):
    """Raised by the patched work functions: the input was not refused before work."""


def tree(folder: Path) -> dict:
    """Every file (its bytes) and folder (None) under ``folder``, hidden ones included."""
    return {p.relative_to(folder).as_posix(): (p.read_bytes() if p.is_file() else None)
            for p in sorted(folder.rglob("*"))}


def run_cli(argv: list, what: str = "") -> int:
    """``dampopt ARGV`` in-process: its exit status; work started or a Python
    exception is a failed assertion (the input was not refused cleanly)."""
    from dampopt import cli

    try:
        return cli.main([str(a) for a in argv])
    except SystemExit as e:  # argparse
        return e.code
    except WorkStarted:
        raise AssertionError(f"work started: the input was not refused {what}") from None
    except Exception as e:
        raise AssertionError(f"traceback {type(e).__name__}: {str(e)[:200]} {what}") from e
