"""Shared by the bad-input tests: the marker of work that should not have
started, and a snapshot of a folder to show nothing was touched."""

from pathlib import Path


class WorkStarted(Exception):
    """Raised by the patched work functions: the input was not refused before work."""


def tree(folder: Path) -> dict:
    """Every file (its bytes) and folder (None) under ``folder``, hidden ones included."""
    return {p.relative_to(folder).as_posix(): (p.read_bytes() if p.is_file() else None)
            for p in sorted(folder.rglob("*"))}
