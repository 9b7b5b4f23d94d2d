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


def small_study(multistart: str) -> str:
    """A small Model A study config (two tuned parameters, the Table 4-1
    constraints) with the given ``multistart`` mapping, for command-line tests."""
    return ("model: modelA\ntuned:\n  AL: [0.001, 0.1]\n  mL: [0, 0.5]\n"
            "objective: {metric: relative_position, band_hz: [12, 16]}\n"
            "constraints: {travel_ratio: {limit: 2}, rod_area: {k: 0.625}}\n"
            f"multistart: {multistart}\n")
