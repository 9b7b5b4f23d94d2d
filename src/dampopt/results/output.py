"""Results folders: written atomically, and never over anything dampopt did
not write, judged by content.

A run writes into a hidden staging folder beside the target and renames it
into place only when everything is written, so an interrupted or failed run
never leaves a half-written results folder. Every folder dampopt writes
carries ``.dampopt-manifest.json``: its kind (``study``: what run, evaluate,
characterise and sensitivity write; ``sweep``; ``campaign``) and the sha256 of
every finished file it wrote. dampopt replaces (or, for a sweep, writes into)
only an absent or empty folder, or one of the kind at hand whose every file
still has its recorded checksum, with nothing added (an empty folder
included) and nothing removed. A sweep's store and listing change while it
runs: they are identified by the store's own identity (``campaign.store``
checks it), not by a checksum. Anything else is refused before any work.
"""

from __future__ import annotations

import csv
import errno
import glob
import hashlib
import json
import os
import re
import secrets
import shutil
import socket
import tempfile
from contextlib import contextmanager
from importlib import metadata
from pathlib import Path
from typing import Any, Callable, Iterable, Iterator

from ..errors import OutputFolderError

#: where results go without an explicit folder (CLI and API): not committed, ignored by git (.gitignore)
RUNS = Path("runs")
MANIFEST = ".dampopt-manifest.json"
#: the manifest's format: 2 records checksums (1, a bare list of names, is upgraded by studies/upgrade_manifests.py)
MANIFEST_FORMAT = 2
KINDS = ("study", "sweep", "campaign")
#: inside a staging folder: who owns it, so a later run can tell a killed run's leftover from a live one
OWNER = ".dampopt-stage.json"
#: dampopt's own bookkeeping, never listed: a kill may leave any of them in a folder
BOOKKEEPING = (MANIFEST, f"{MANIFEST}.tmp", OWNER)
#: a sweep's store, its SQLite companions and its listing: rewritten while the sweep runs, so not checksummed
SWEEP_STORE = frozenset({"sweep.db", "sweep.db-wal", "sweep.db-shm", "sweep.db-journal", "sweep.json",
                         "sweep.json.tmp", "sweep.db.new", "sweep.db.new-journal"})
#: a staging folder's name: ``.NAME.<mkdtemp's 8 characters>.partial``, or ``.old`` for the folder it replaces
STAGE = re.compile(r"\.(.+)\.[A-Za-z0-9_]{8}\.(partial|old)")
#: how much longer a staging folder's name is than its target's
STAGE_EXTRA = len("..12345678.partial")
#: the staging folder of ``replace_files`` inside a folder
FILES_STAGE = "dampopt-files"
#: write faults that mean the disk (or a quota, or ``ulimit -f``) is full: one line, not a traceback
FULL = (errno.ENOSPC, errno.EFBIG, errno.EDQUOT)
_MOVE = "choose another --out or move it away"


class TargetError(OutputFolderError):
    """A results folder dampopt may not write: the one line shown to the user."""


def sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def dampopt_version() -> str:
    """The installed dampopt's version, as manifests, stores and ``--version`` record it."""
    try:
        return metadata.version("dampopt")
    except metadata.PackageNotFoundError:
        return "not installed"


def api_call(call: str, *args: Any, **kwargs: Any) -> str:
    """What a folder written from the Python API records as the command that
    wrote it: the call and the arguments given, keywords left at None
    omitted, e.g. ``dampopt.Study.run('runs/modelA', workers=2)``."""
    given = [repr(str(a) if isinstance(a, os.PathLike) else a) for a in args]
    given += [f"{k}={str(v) if isinstance(v, os.PathLike) else v!r}" for k, v in kwargs.items() if v is not None]
    return f"dampopt.{call}({', '.join(given)})"


def write_manifest(folder: Path, names: Iterable[str] | None = None, command: str | None = None,
                   kind: str | None = None, studies: Iterable[str] | None = None) -> None:
    """Write ``folder``'s manifest: with ``names``, those files' (relative
    paths) checksums added to the ones already recorded; without, every file
    now under the folder (for a staging folder, whose files dampopt just
    wrote). ``command`` is what wrote it, as its caller says (the command
    line's argv, an API call: ``api_call``); without, the recorded one, else
    none (null). ``kind`` defaults to the recorded one, else ``study``; a
    campaign's manifest also names its ``studies`` (sub-folders)."""
    folder = Path(folder)
    old = read_manifest(folder) if names is not None else None
    files = dict(old["files"]) if old else {}
    for name in (_files(folder) if names is None else names):
        files[name] = sha256(folder / name)
    data = {"format": MANIFEST_FORMAT, "kind": kind or (old or {}).get("kind", "study"),
            "written_by": {"program": "dampopt", "version": dampopt_version(), "command": command if command is not None else ((old or {}).get("written_by") or {}).get("command")},
            "files": dict(sorted(files.items()))}
    if data["kind"] == "campaign":
        data["studies"] = sorted(set(studies if studies is not None else (old or {}).get("studies", ())))
    _write_manifest_data(folder, data)


def _write_manifest_data(folder: Path, data: dict) -> None:
    tmp = folder / f"{MANIFEST}.tmp"
    tmp.write_text(json.dumps(data, indent=1) + "\n")
    tmp.replace(folder / MANIFEST)  # a reader never sees a half-written manifest


def _files(folder: Path, sub: Path | None = None) -> Iterator[str]:
    """Every file under ``folder`` but its bookkeeping (relative paths)."""
    for p in sorted((sub or folder).iterdir()):
        if p.is_dir() and not p.is_symlink():
            yield from _files(folder, p)
        elif not (sub is None and p.name in BOOKKEEPING):
            yield p.relative_to(folder).as_posix()


def _old_format(folder: Path) -> str:
    return (f"{MANIFEST} is of the old format (file names, no checksums): if the folder is unchanged since "
            f"dampopt wrote it, upgrade it with `python studies/upgrade_manifests.py {folder}`; else {_MOVE}")


def read_manifest(folder: Path) -> dict | None:
    """``folder``'s manifest (format 2), or None without one of dampopt's;
    TargetError for an old-format manifest (names without checksums)."""
    try:
        data = json.loads((Path(folder) / MANIFEST).read_text())
        if data["written_by"]["program"] != "dampopt":
            return None
    except (OSError, ValueError, TypeError, KeyError):
        return None
    if isinstance(data.get("files"), list):
        raise TargetError(folder, _old_format(folder))
    files, studies = data.get("files"), data.get("studies", [])
    ok = (data.get("format") == MANIFEST_FORMAT and data.get("kind") in KINDS and isinstance(files, dict)
          and all(isinstance(k, str) and isinstance(v, str) for k, v in files.items())
          and isinstance(data.get("replacing", {}), dict)
          and isinstance(data.get("retiring", []), list) and all(isinstance(n, str) for n in data.get("retiring", []))
          and all(v is None or isinstance(v, str) for v in data.get("replacing", {}).values())
          and isinstance(studies, list)
          and all(isinstance(s, str) for s in studies))
    return data if ok else None


_WHAT = {"study": "a results folder of run, evaluate, characterise or sensitivity",
         "sweep": "a sweep folder", "campaign": "a campaign folder (studies/*.py)"}


def check_owned(folder: Path, kind: str, studies: Iterable[str] = ()) -> None:
    """Refuse (TargetError, one line naming the file) a non-empty ``folder``
    that is not a ``kind`` folder dampopt wrote and left unchanged. A sweep
    store anywhere inside makes it no study target; a campaign's sub-folders
    must be its ``studies`` (or those its manifest names), each checked the
    same way. Reads only."""
    folder = Path(folder)
    try:
        if not any(folder.iterdir()):
            return
        data = read_manifest(folder)
        if data is None:
            raise TargetError(folder, f"is a folder dampopt did not write (no {MANIFEST}); dampopt replaces only "
                                      f"its own folders and empty ones: {_MOVE}")
        store = None if kind == "sweep" else next(_sweep_stores(folder), None)
        if store is not None:
            raise TargetError(folder, f"holds a sweep store ({store}); run, evaluate, characterise, sensitivity "
                                      f"and campaigns never write over one: {_MOVE}")
        if data["kind"] != kind:
            raise TargetError(folder, f"is {_WHAT[data['kind']]}, not {_WHAT[kind]}; dampopt never writes one "
                                      f"kind over another: {_MOVE}")
        bad = _changed(folder, data, set(data.get("studies", ())) | set(studies))
    except OSError as err:
        raise TargetError(folder, f"cannot be read ({err.strerror or err})") from None
    if bad is not None:
        raise TargetError(folder, bad)


def _sweep_stores(folder: Path) -> Iterator[str]:
    """The sweep stores under ``folder`` (relative paths), symbolic links not followed."""
    for where, _, names in os.walk(folder):
        if "sweep.db" in names:
            yield (Path(where) / "sweep.db").relative_to(folder).as_posix()


def _changed(folder: Path, data: dict, studies: set[str]) -> str | None:
    """What in ``folder`` differs from its manifest, in words, or None."""
    files, replacing, kind = data["files"], data.get("replacing", {}), data["kind"]
    seen: set[str] = set()
    stack = [folder]
    while stack:
        sub = stack.pop()
        for p in sorted(sub.iterdir()):
            rel = p.relative_to(folder).as_posix()
            top = sub == folder
            if top and p.name in BOOKKEEPING or top and kind == "sweep" and p.name in SWEEP_STORE:
                continue
            if _staging(p, studies if top and kind == "campaign" else set()):
                continue  # the next write there settles it
            if top and kind == "campaign" and p.name in studies and p.is_dir() and not p.is_symlink():
                check_owned(p, "study")
                continue
            if p.is_dir() and not p.is_symlink():
                if not any(f.startswith(rel + "/") for f in files):
                    return f"holds the folder {rel}/, which dampopt did not write: {_MOVE}"
                stack.append(p)
            elif rel not in files or p.is_symlink() or not p.is_file():
                return f"holds {rel}, which dampopt did not write: {_MOVE}"
            elif sha256(p) not in (files[rel], replacing.get(rel)):
                return f"{rel} was changed since dampopt wrote it (its checksum is not the manifest's): {_MOVE}"
            else:
                seen.add(rel)
    missing = sorted(set(files) - seen - {n for n, digest in replacing.items() if digest is None}
                     - set(data.get("retiring", [])))
    return f"{missing[0]}, which dampopt wrote there, is missing: {_MOVE}" if missing else None


def _staging(p: Path, studies: set[str]) -> bool:
    """``p`` is dampopt's staging inside a folder: ``replace_files``' (its
    owner recorded), or in a campaign a study's stage or the study it moved aside."""
    stage = STAGE.fullmatch(p.name)
    if stage is None or not p.is_dir() or p.is_symlink():
        return False
    if stage[2] == "partial":
        return (stage[1] == FILES_STAGE or stage[1] in studies) and (p / OWNER).is_file()
    return stage[1] in studies


def check_target(path: str | Path, kind: str = "study", studies: Iterable[str] = ()) -> Path:
    """``path`` as a results folder of ``kind`` dampopt may replace (or, for a
    sweep, write into), or TargetError saying why not. Called before any
    work, and again by ``staged_folder``."""
    if not str(path).strip():
        raise TargetError(repr(str(path)), "an empty path is not a results folder")
    p = Path(path)
    if p.name in ("", ".", ".."):
        raise TargetError(p, "not a folder dampopt can write (name one, e.g. runs/NAME, not '.', '..' or '/')")
    where = _existing_parent(p)
    _check_names(p, where)
    here = Path.cwd().resolve()
    if p.resolve() == here or p.resolve() in here.parents:
        raise TargetError(p, "holds the current folder; dampopt will not replace it")
    if p.is_symlink():
        raise TargetError(p, "is a symbolic link; dampopt writes only a real folder there")
    if p.exists() and not p.is_dir():
        raise TargetError(p, "exists and is not a folder; dampopt never replaces a file")
    if p.is_dir():
        check_owned(p, kind, studies)
    try:  # the staging folder goes beside the target: prove a folder can be made there
        os.rmdir(tempfile.mkdtemp(prefix=".dampopt-probe.", dir=where))
    except OSError as err:
        raise TargetError(p, f"cannot be created in {where} ({err.strerror or err})") from None
    return p


def _existing_parent(p: Path) -> Path:
    where = p.absolute().parent
    while True:
        try:
            if where.exists():
                return where
        except OSError:  # a name too long for the filesystem: _check_names says so
            pass
        where = where.parent


def _check_names(p: Path, where: Path) -> None:
    """Refuse, before any work, folder names the filesystem cannot hold
    (ENAMETOOLONG), the target's counted with its staging folder's longer name."""
    try:
        name_max = os.pathconf(where, "PC_NAME_MAX")
    except (OSError, ValueError):
        name_max = 255
    parts = p.absolute().relative_to(where).parts
    for i, part in enumerate(parts):
        limit = name_max - (STAGE_EXTRA if i == len(parts) - 1 else 0)
        if len(os.fsencode(part)) > limit:  # the path shortened, or the line would be all name
            shown = str(p) if len(str(p)) <= 60 else f"{str(p)[:59]}…"
            raise TargetError(shown, f"the folder name {part[:16]}… is {len(os.fsencode(part))} bytes long; this "
                                     f"filesystem allows {limit} for it (dampopt stages a results folder under a "
                                     "longer name)")


def campaign_folder(path: str | Path, studies: Iterable[str], command: str | None = None) -> Path:
    """A campaign's folder (``studies/``), ready before its first study runs:
    refused (``TargetError``) unless absent, empty or a campaign folder
    dampopt wrote and nobody changed, whose every sub-folder is one of its
    studies (``studies``, or those its manifest names) and replaceable;
    created, its manifest written first naming ``studies``, so that a killed
    campaign leaves a folder it may be rerun into. Each study's folder is
    then replaced one at a time by ``staged_folder``, which checks it again.
    ``command``: what the manifest records as the campaign's (``write_manifest``)."""
    studies = list(studies)
    out = check_target(path, "campaign", studies)
    out.mkdir(parents=True, exist_ok=True)
    old = read_manifest(out)
    write_manifest(out, [], command, kind="campaign", studies=set(studies) | set(old["studies"] if old else ()))
    return out


@contextmanager
def write_faults(folder: Path) -> Iterator[None]:
    """A full disk, quota or file-size limit (``ulimit -f``: EFBIG, Python
    ignores SIGXFSZ) while writing ``folder``: one line (TargetError)."""
    try:
        yield
    except OSError as err:
        if err.errno not in FULL:
            raise
        raise TargetError(folder, f"could not be written ({os.strerror(err.errno)}); the previous folder is "
                                  "kept as it was, nothing half-written") from None


#: the characters of a staging folder's random part (mkdtemp's, so that STAGE matches either)
_RANDOM = "abcdefghijklmnopqrstuvwxyz0123456789_"


def _new_stage(parent: Path, name: str) -> Path:
    """A staging folder ``.NAME.<random>.partial`` in ``parent``, with the
    umask's permissions (os.mkdir applies it; mkdtemp's are 0700, and reading
    the umask means setting it, which races with other threads) and its owner recorded."""
    while True:
        stage = parent / f".{name}.{''.join(secrets.choice(_RANDOM) for _ in range(8))}.partial"
        try:
            os.mkdir(stage, 0o777)
            break
        except FileExistsError:
            continue
    (stage / OWNER).write_text(json.dumps({"pid": os.getpid(), "host": socket.gethostname()}) + "\n")
    return stage


def save_folder(folder: str | Path, write: Callable[[Path], None], command: str | None = None) -> Path:
    """Write a results folder atomically: ``write`` fills a staging folder
    (``staged_folder``, which refuses a target dampopt did not write) that
    then replaces ``folder``, its manifest recording ``command``."""
    with staged_folder(Path(folder), command) as stage:
        write(stage)
    return Path(folder)


@contextmanager
def staged_folder(final: Path, command: str | None = None) -> Iterator[Path]:
    """Yield a staging folder; when the body finishes, it replaces ``final``
    (checked with ``check_target``), manifest written last, recording
    ``command`` as what wrote the folder (``write_manifest``). A full disk or
    file-size limit on the way is one TargetError, the previous folder kept."""
    final = Path(final)
    check_target(final)
    final.parent.mkdir(parents=True, exist_ok=True)
    remove_leftovers(final)
    stage = None
    with write_faults(final):
        try:
            stage = _new_stage(final.parent, final.name)
            yield stage
            write_manifest(stage, command=command)
            check_target(final)  # the target may have changed during a long run
            old = _old(stage)
            if final.exists():
                final.rename(old)
            stage.rename(final)
        except BaseException:
            if stage is not None:
                _settle(stage, final)
            raise
    (final / OWNER).unlink()
    _settle(stage, final)


def replace_files(folder: Path, write: Callable[[Path], None], owns: Callable[[str], bool] | None = None) -> None:
    """Write files into the dampopt folder ``folder`` (checked by the caller)
    with no moment where one is half-written or unrecorded: ``write`` fills a
    staging folder inside, then each file replaces its namesake while the
    manifest accepts both its old and its new checksum. A file ``owns``
    names (one of the set ``write`` makes) that this write did not make is
    stale: it is removed if it is as dampopt wrote it (its checksum the
    manifest's), so that a folder never mixes an earlier write's files with
    this one's; one changed since is left alone."""
    folder = Path(folder)
    remove_leftovers(folder / FILES_STAGE)
    data = read_manifest(folder)
    if data is None:
        raise TargetError(folder, f"has no {MANIFEST}; dampopt writes files only into its own folders")
    for name, digest in data.pop("replacing", {}).items():  # a killed replacement: keep what is on disk
        if digest is None and not (folder / name).is_file():  # a new file the kill kept from its place
            data["files"].pop(name, None)
        elif (folder / name).is_file() and sha256(folder / name) == digest:
            data["files"][name] = digest
    for name in data.pop("retiring", []):  # a killed removal: the file is gone, or still as it was
        if not (folder / name).is_file():
            data["files"].pop(name, None)
    with write_faults(folder):
        stage = _new_stage(folder, FILES_STAGE)
        try:
            write(stage)
            new = {p.name: sha256(p) for p in sorted(stage.iterdir()) if p.name != OWNER and p.is_file()}
            # each file's checksum before (None for a new file, which may still be absent after a kill)
            data["replacing"] = {n: data["files"].get(n) for n in new}
            data["retiring"] = [n for n, digest in data["files"].items() if n not in new and owns and "/" not in n
                                and owns(n) and (folder / n).is_file() and sha256(folder / n) == digest]
            data["files"] = dict(sorted({**data["files"], **new}.items()))
            _write_manifest_data(folder, data)
            for name in new:
                os.replace(stage / name, folder / name)
            for name in data["retiring"]:
                (folder / name).unlink()
                del data["files"][name]
            del data["replacing"], data["retiring"]
            _write_manifest_data(folder, data)
        finally:
            shutil.rmtree(stage, ignore_errors=True)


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
    """An old folder moved aside may go only if it is empty or dampopt's, unchanged."""
    try:
        data = read_manifest(folder)
        return not any(folder.iterdir()) or (data is not None and _changed(folder, data, set(data.get("studies", ())))
                                             is None)
    except (OSError, TargetError):
        return False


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


def upgrade_manifest(folder: Path) -> str:
    """Rewrite ``folder``'s old-format manifest (names, no checksums) in place
    with the checksums of the files it names, once, for folders dampopt wrote
    and nobody changed since (the committed results/, unchanged in git).
    Refused (TargetError) if the folder holds a file the manifest does not
    name or misses one it names (a sweep's store files aside). Sub-folders
    with their own manifest (a campaign's studies) are upgraded on their own,
    first. Returns the folder's kind."""
    folder = Path(folder)
    try:
        data = json.loads((folder / MANIFEST).read_text())
        listed = set(data["files"]) if isinstance(data["files"], list) else None
    except (OSError, ValueError, TypeError, KeyError):
        listed = None
    if listed is None or data.get("written_by", {}).get("program") != "dampopt":
        raise TargetError(folder, f"has no old-format {MANIFEST} to upgrade")
    subs = sorted(p for p in folder.iterdir() if p.is_dir() and (p / MANIFEST).is_file())
    kind = "sweep" if (folder / "sweep.db").is_file() else "campaign" if subs else "study"
    present = {f for f in _files(folder) if f.split("/")[0] not in {s.name for s in subs}}
    checked = present - (SWEEP_STORE if kind == "sweep" else set())
    extra = sorted(checked - listed)
    if extra:
        raise TargetError(folder, f"holds {extra[0]}, which its manifest does not name; not upgraded: move it away")
    missing = sorted(listed - present - (SWEEP_STORE if kind == "sweep" else set()))
    if missing:
        raise TargetError(folder, f"{missing[0]}, which its manifest names, is missing; not upgraded")
    data.update(format=MANIFEST_FORMAT, kind=kind, files={f: sha256(folder / f) for f in sorted(checked)})
    if kind == "campaign":
        data["studies"] = [s.name for s in subs]
    _write_manifest_data(folder, {k: data[k] for k in ("format", "kind", "written_by", "files", "studies")
                                  if k in data})
    return kind
