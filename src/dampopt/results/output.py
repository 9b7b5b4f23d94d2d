"""Results folders: written atomically, and never over anything dampopt did
not write.

A run writes into a hidden staging folder beside the target and renames it
into place only when everything is written, so an interrupted or failed run
never leaves a half-written results folder. Every folder dampopt writes
carries ``.dampopt-manifest.json`` naming the files it wrote; dampopt replaces
(or, for a sweep, writes into) only an absent or empty folder, or one whose
every file its manifest names. Anything else is refused before any work.
"""

from __future__ import annotations

import csv
import glob
import json
import os
import shlex
import shutil
import socket
import sys
import tempfile
from contextlib import contextmanager
from importlib import metadata
from pathlib import Path
from typing import Any, Callable, Iterable, Iterator

from ..errors import OutputFolderError

MANIFEST = ".dampopt-manifest.json"
#: inside a staging folder: who owns it, so a later run can tell a killed run's leftover from a live one
OWNER = ".dampopt-stage.json"
#: dampopt's own bookkeeping, never listed: a kill may leave any of them in a folder
BOOKKEEPING = (MANIFEST, f"{MANIFEST}.tmp", OWNER)
#: what the manifest records as the writer; the CLI sets the command it was given
COMMAND = shlex.join(sys.argv)


class TargetError(OutputFolderError):
    """A results folder dampopt may not write: the one line shown to the user."""


def write_manifest(folder: Path, names: Iterable[str] | None = None, command: str | None = None) -> None:
    """Write ``folder``'s manifest: with ``names``, those (relative paths) added
    to the ones already listed; without, every file now in the folder (for a
    staging folder, whose files dampopt just wrote). Sub-folders with their
    own manifest answer for themselves and are not listed."""
    folder = Path(folder)
    files = set(_walk(folder, folder)) if names is None else (manifest_listing(folder) or set()) | set(names)
    try:
        version = metadata.version("dampopt")
    except metadata.PackageNotFoundError:
        version = "not installed"
    data = {"written_by": {"program": "dampopt", "version": version, "command": command or COMMAND},
            "files": sorted(files)}
    tmp = folder / f"{MANIFEST}.tmp"
    tmp.write_text(json.dumps(data, indent=1) + "\n")
    tmp.replace(folder / MANIFEST)  # a reader never sees a half-written manifest


def _walk(folder: Path, sub: Path) -> Iterator[str]:
    for p in sub.iterdir():
        if p.is_dir() and not p.is_symlink():
            if manifest_listing(p) is None and not (p / OWNER).is_file():
                yield from _walk(folder, p)
        elif p.is_file() and not p.is_symlink() and not (sub == folder and p.name in BOOKKEEPING):
            yield p.relative_to(folder).as_posix()


def manifest_listing(folder: Path) -> set[str] | None:
    """The files ``folder``'s manifest names, or None without a dampopt manifest."""
    try:
        data = json.loads((folder / MANIFEST).read_text())
        files = data["files"]
        if data["written_by"]["program"] == "dampopt" and isinstance(files, list) \
                and all(isinstance(f, str) for f in files):
            return set(files)
    except (OSError, ValueError, TypeError, KeyError):
        pass
    return None


def _foreign(folder: Path, listed: set[str], sub: Path | None = None) -> Path | None:
    """The first file under ``folder`` that dampopt did not write, or None."""
    sub = sub or folder
    for p in sorted(sub.iterdir()):
        if p.is_dir() and not p.is_symlink():
            own = manifest_listing(p)
            if own is not None:
                bad = _foreign(p, own)
            elif (p / OWNER).is_file():  # a staging folder beside a sub-folder target
                continue
            else:
                bad = _foreign(folder, listed, p)
            if bad is not None:
                return bad
        elif p.relative_to(folder).as_posix() not in listed and not (sub == folder and p.name in BOOKKEEPING):
            return p
    return None


def check_target(path: str | Path) -> Path:
    """``path`` as a results folder dampopt may replace, or TargetError saying
    why not. Called before any work, and again by ``staged_folder``."""
    if not str(path).strip():
        raise TargetError(repr(str(path)), "an empty path is not a results folder")
    p = Path(path)
    if p.name in ("", ".", ".."):
        raise TargetError(p, "not a folder dampopt can write (name one, e.g. results/NAME, not '.', '..' or '/')")
    here = Path.cwd().resolve()
    if p.resolve() == here or p.resolve() in here.parents:
        raise TargetError(p, "holds the current folder; dampopt will not replace it")
    if p.is_symlink():
        raise TargetError(p, "is a symbolic link; dampopt writes only a real folder there")
    if p.exists() and not p.is_dir():
        raise TargetError(p, "exists and is not a folder; dampopt never replaces a file")
    if p.is_dir():
        try:
            empty = not any(p.iterdir())
            listed = None if empty else manifest_listing(p)
            bad = None if empty or listed is None else _foreign(p, listed)
        except OSError as err:
            raise TargetError(p, f"cannot be read ({err.strerror})") from None
        if not empty and listed is None:
            raise TargetError(p, f"is a folder dampopt did not write (no {MANIFEST}); dampopt replaces only "
                                 "its own folders and empty ones: choose another --out or move it away")
        if bad is not None:
            raise TargetError(p, f"holds {bad.relative_to(p)}, which dampopt did not write; dampopt replaces "
                                 "only its own folders and empty ones: choose another --out or move it away")
    where = p.absolute().parent
    while not where.exists():
        where = where.parent
    try:  # the staging folder goes beside the target: prove a folder can be made there
        os.rmdir(tempfile.mkdtemp(prefix=".dampopt-probe.", dir=where))
    except OSError as err:
        raise TargetError(p, f"cannot be created in {where} ({err.strerror or err})") from None
    return p


def campaign_folder(path: str | Path, files: Iterable[str]) -> Path:
    """A campaign's folder (``studies/``), ready before its first study runs:
    refused (``TargetError``) if dampopt did not write it, created, and its
    manifest written first listing ``files``, so that a killed campaign leaves
    a folder it may be rerun into. Each study's folder inside has its own."""
    out = check_target(path)
    out.mkdir(parents=True, exist_ok=True)
    write_manifest(out, list(files))
    return out


def save_folder(folder: str | Path, write: Callable[[Path], None]) -> Path:
    """Write a results folder atomically: ``write`` fills a staging folder
    (``staged_folder``, which refuses a target dampopt did not write) that
    then replaces ``folder``."""
    with staged_folder(Path(folder)) as stage:
        write(stage)
    return Path(folder)


@contextmanager
def staged_folder(final: Path) -> Iterator[Path]:
    """Yield a staging folder; when the body finishes, it replaces ``final``
    (checked with ``check_target``), manifest written last."""
    final = Path(final)
    check_target(final)
    final.parent.mkdir(parents=True, exist_ok=True)
    remove_leftovers(final)
    stage = Path(tempfile.mkdtemp(prefix=f".{final.name}.", suffix=".partial", dir=final.parent))
    (stage / OWNER).write_text(json.dumps({"pid": os.getpid(), "host": socket.gethostname()}) + "\n")
    try:
        yield stage
        write_manifest(stage)
        check_target(final)  # the target may have changed during a long run
        old = _old(stage)
        if final.exists():
            final.rename(old)
        stage.rename(final)
    except BaseException:
        _settle(stage, final)
        raise
    (final / OWNER).unlink()
    _settle(stage, final)


def _old(stage: Path) -> Path:
    """Where the replaced folder waits until the new one is in place."""
    return stage.with_name(stage.name.removesuffix(".partial") + ".old")


def _settle(stage: Path, final: Path) -> None:
    """Finish or undo an interrupted replacement so that no data is lost: if the
    old folder was moved aside and the new one is not in place, the old one
    goes back; then the stage and the old folder are removed."""
    old = _old(stage)
    if old.is_dir() and not final.exists():
        old.rename(final)
    if old.is_dir() and _removable(old):
        shutil.rmtree(old, ignore_errors=True)
    shutil.rmtree(stage, ignore_errors=True)


def _removable(folder: Path) -> bool:
    listed = manifest_listing(folder)
    return not any(folder.iterdir()) or (listed is not None and _foreign(folder, listed) is None)


def remove_leftovers(final: Path) -> None:
    """Remove the staging folders of killed runs into ``final`` (and restore a
    folder a killed run had moved aside): only those whose recorded owner is
    a process on this host that is gone, never another host's or a live one's."""
    final = Path(final)
    host = socket.gethostname()
    for stage in _leftovers(final, ".partial"):
        try:
            owner = json.loads((stage / OWNER).read_text())
            pid, owner_host = int(owner["pid"]), str(owner["host"])
        except (OSError, ValueError, TypeError, KeyError):
            continue  # no owner recorded (yet): it may be a run just starting
        if owner_host == host and not alive(pid):
            _settle(stage, final)
    for old in _leftovers(final, ".old"):
        if not old.with_name(old.name.removesuffix(".old") + ".partial").exists() and _removable(old):
            shutil.rmtree(old, ignore_errors=True)  # its replacement is in place


def _leftovers(final: Path, suffix: str) -> list[Path]:
    """``.NAME.<rand><suffix>`` beside ``final``: its own, not those of a
    target ``NAME.x`` (mkdtemp's random part has no dot)."""
    head = f".{final.name}."
    return [p for p in final.parent.glob(f"{glob.escape(head)}*{suffix}")
            if "." not in p.name[len(head):-len(suffix)] and p.is_dir() and not p.is_symlink()]


def alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process
        return True
    return True


def write_json(path: Path, data: Any) -> None:
    """Strict JSON: a NaN or infinity is an error, never written."""
    path.write_text(json.dumps(data, indent=2, sort_keys=False, default=_jsonable, allow_nan=False) + "\n")


def _jsonable(value: Any) -> Any:
    if hasattr(value, "tolist"):
        return value.tolist()
    if hasattr(value, "item"):
        return value.item()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


class CsvAppender:
    """Appends rows and flushes each one, so finished work is on disk at once."""

    def __init__(self, path: Path, header: list[str]):
        self._file = path.open("w", newline="")
        self._writer = csv.writer(self._file)
        self._writer.writerow(header)
        self._file.flush()

    def append(self, row: list[Any]) -> None:
        self._writer.writerow(row)
        self._file.flush()

    def close(self) -> None:
        self._file.close()
