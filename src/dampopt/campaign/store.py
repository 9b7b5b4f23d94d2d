"""The store of a sweep folder: ``sweep.db`` (SQLite), its leases, the
listing ``sweep.json`` and the folder lock, and the refusal of a folder or
store dampopt cannot read.

**The store** is one SQLite file, ``sweep.db`` (one file, atomic
transactions, readable by anything):

* ``meta(name, value)``: ``format`` (:data:`FORMAT`), the dampopt and
  results versions that created it;
* ``cases``, keyed by ``key TEXT PRIMARY KEY``: ``label`` (the axis values,
  JSON), ``config`` (the canonical case, JSON), ``status`` (``claimed``,
  ``done`` or ``failed``), ``result`` (its whole result.json, JSON),
  ``error``, ``seconds``, the owner ``host`` and ``pid``, ``lease_until``,
  ``attempts`` (claims) and ``computed`` (results recorded), and times.

Rows are read by key through the primary key's index (:meth:`Store.rows`),
each into a typed :class:`Row` whose result is a
:class:`~dampopt.results.result.Result`. ``sweep.json`` beside it lists the
current sweep's cases and their keys (:class:`Listing`); the report shows
exactly those. Rows of cases no longer in the sweep (edited axes) stay in
the store and are counted, not shown.

**Leases.** A case is claimed in a ``BEGIN IMMEDIATE`` transaction with a
lease of :data:`LEASE_S` seconds, which a thread of the claiming process
(:class:`Renewer`) renews while its pool (or cluster) works on it; so several
processes on one machine (or clients on several) may share a folder and
together compute each case once. A claimed case is reclaimed when its owner
is a dead process on this host (no need to wait for the lease: a dead
process renews nothing), or when its lease expired more than :data:`STALE_S`
seconds ago (an owner on another host, or one that hangs). Setting up the
folder (manifest, store, sweep.json) and writing the report take an
exclusive ``flock`` on the folder itself (:func:`folder_lock`).

**Refused stores.** A missing, empty, non-SQLite or corrupt ``sweep.db``, a
``sweep.json`` that is not JSON, and a store of another format are one line
(:class:`StoreError`) before anything is written. A store written before
format 2 (``cases(id INTEGER PRIMARY KEY, label, result, error, seconds)``,
no ``meta``) is refused, not migrated: its rows are keyed by position, and
the content a row was computed from (the base config, the model file, the
code at the time) is not recorded, so its keys cannot be recomputed honestly
from its labels; the message says to move it away and rerun to recompute.
"""

from __future__ import annotations

import dataclasses
import fcntl
import json
import os
import socket
import sqlite3
import threading
import time
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterable, Iterator

from pydantic import ValidationError

from ..errors import OutputFolderError, StoreError
from ..results.output import (BOOKKEEPING, FULL, alive, check_owned, check_target, dampopt_version, read_manifest,
                              write_faults, write_manifest)
from ..results.result import Result
from .cases import Case, SweepSpec
from .versioning import RESULTS_VERSION

#: the store's format: bump on any change of the tables
FORMAT = 2
#: seconds a claim holds without renewal; renewed every RENEW_S by the owner
LEASE_S = 60.0
RENEW_S = 15.0
#: a lease expired this long ago is reclaimed whoever its owner is
STALE_S = 600.0
#: how long a writer waits for SQLite's lock before it gives up
BUSY_S = 120.0
#: keys per lookup by the primary key (below SQLite's oldest limit of 999 parameters)
KEYS_PER_QUERY = 500
HOST = socket.gethostname()
_SETUP_LEFTOVERS = {"sweep.json.tmp", "sweep.db.new", "sweep.db.new-journal"}
_MOVE_AWAY = "move it away or delete it, then rerun to recompute"
#: a broken listing is rewritten from the sweep file (the store keeps every case)
_RELIST = "delete it and rerun dampopt sweep with this --out to rewrite it (finished cases are kept)"


SCHEMA = """
CREATE TABLE meta (name TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE cases (
    key TEXT PRIMARY KEY,
    label TEXT NOT NULL,
    config TEXT NOT NULL,
    status TEXT NOT NULL CHECK (status IN ('claimed', 'done', 'failed')),
    result TEXT,
    error TEXT,
    seconds REAL,
    host TEXT,
    pid INTEGER,
    lease_until REAL,
    attempts INTEGER NOT NULL DEFAULT 0,
    computed INTEGER NOT NULL DEFAULT 0,
    claimed_at REAL,
    finished_at REAL
);
"""
_COLUMNS = ("key", "label", "config", "status", "result", "error", "seconds", "host", "pid", "lease_until",
            "attempts", "computed", "claimed_at", "finished_at")


def inspect_store(db: Path, folder: Path) -> None:
    """Refuse (StoreError, one line) a sweep.db that is empty, not SQLite,
    corrupt, of an older dampopt or of another format. Reads only."""
    try:
        size = db.stat().st_size
        with db.open("rb") as f:
            header = f.read(16)
    except OSError as err:
        raise StoreError(folder, f"sweep.db cannot be read ({err.strerror or err})") from None
    if size == 0:
        raise StoreError(folder, f"sweep.db is empty (0 bytes), not a sweep store; {_MOVE_AWAY}")
    if header != b"SQLite format 3\x00":
        raise StoreError(folder, f"sweep.db is not an SQLite database (corrupt, or another file); {_MOVE_AWAY}")
    try:
        con = sqlite3.connect(db.resolve().as_uri() + "?mode=ro", uri=True, timeout=BUSY_S)
        try:
            check = con.execute("PRAGMA quick_check").fetchone()[0]
            if check != "ok":
                raise sqlite3.DatabaseError(check)
            tables = {r[0] for r in con.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
            columns = {r[1] for r in con.execute("PRAGMA table_info(cases)")}
            fmt = (con.execute("SELECT value FROM meta WHERE name = 'format'").fetchone()
                   if "meta" in tables else None)
        finally:
            con.close()
    except sqlite3.Error as err:
        raise StoreError(folder, f"sweep.db is corrupt (SQLite: {err}); {_MOVE_AWAY}") from None
    if "meta" not in tables and "id" in columns:
        raise StoreError(folder, f"sweep.db was written by an older dampopt (cases keyed by number); {_MOVE_AWAY}")
    if fmt is None or "key" not in columns:
        raise StoreError(folder, f"sweep.db is an SQLite file but not a dampopt sweep store; {_MOVE_AWAY}")
    if fmt[0] != str(FORMAT):
        raise StoreError(folder, f"sweep.db has store format {fmt[0]}, this dampopt reads format {FORMAT} "
                                 "(written by a newer dampopt?): use that version, or move it away")
    missing = [c for c in _COLUMNS if c not in columns]
    if missing:
        raise StoreError(folder, f"sweep.db's cases table lacks the column{'s' * (len(missing) > 1)} "
                                 f"{', '.join(missing)} (altered by hand?); {_MOVE_AWAY}")


def _create_store(db: Path) -> None:
    """A new, empty store at ``db``, built beside it and linked into place, so
    no reader ever sees a half-made store and an existing one is never
    replaced."""
    new = db.with_name("sweep.db.new")
    for p in (new, new.with_name("sweep.db.new-journal")):
        p.unlink(missing_ok=True)
    con = sqlite3.connect(new)
    with con:
        con.executescript(SCHEMA)
        con.executemany("INSERT INTO meta VALUES (?, ?)", [
            ("format", str(FORMAT)), ("created_by", f"dampopt {dampopt_version()}"),
            ("results_version", RESULTS_VERSION), ("created", time.strftime("%Y-%m-%dT%H:%M:%S%z"))])
    con.close()
    try:
        os.link(new, db)
    except FileExistsError:
        pass  # another process made it first: theirs is the store
    except OSError:  # no hard links here: a rename, safe under the folder lock
        if not db.exists():
            new.replace(db)
            return
    new.unlink()


@dataclasses.dataclass(frozen=True, kw_only=True)
class Row:
    """A case's row in sweep.db, read and checked (:func:`_parsed`)."""

    key: str
    #: axis key → value
    label: dict[str, Any]
    #: the canonical case, as JSON text
    config: str
    status: str  # claimed | done | failed
    #: a done case's result (None otherwise)
    result: Result | None
    error: str | None
    #: the case's computing time (s); None in rows of an older dampopt for a case whose worker died
    seconds: float | None
    host: str | None
    pid: int | None
    lease_until: float | None
    #: claims, and results recorded
    attempts: int
    computed: int
    #: times (s since the epoch)
    claimed_at: float | None
    finished_at: float | None


class Store:
    """sweep.db: one row per case key; claims, results and leases, each in
    its own short transaction (so several processes can share it)."""

    def __init__(self, path: Path, readonly: bool = False):
        self.path = Path(path)
        target = self.path.resolve().as_uri() + "?mode=ro" if readonly else str(self.path)
        self.db = sqlite3.connect(target, uri=readonly, timeout=BUSY_S, isolation_level=None,
                                  check_same_thread=False)
        self.owner = (HOST, os.getpid())

    def close(self) -> None:
        self.db.close()

    @contextmanager
    def _transaction(self) -> Iterator[sqlite3.Connection]:
        self.db.execute("BEGIN IMMEDIATE")  # the write lock first: no two claimers read the same state
        try:
            yield self.db
        except BaseException:
            self.db.execute("ROLLBACK")
            raise
        try:
            self.db.execute("COMMIT")
        except sqlite3.Error:  # a full disk or a file-size limit: the transaction is undone, not left open
            if self.db.in_transaction:
                self.db.execute("ROLLBACK")
            raise

    def rows(self, keys: Iterable[str] | None = None) -> dict[str, Row]:
        """The stored rows of ``keys`` (every row without), found through the
        primary key's index, never by scanning: each read defensively, a
        value no dampopt wrote (a flipped byte, a hand edit) is a StoreError
        naming the case and the column, never a crash later."""
        select = f"SELECT {', '.join(_COLUMNS)} FROM cases"
        if keys is None:
            found = self.db.execute(select).fetchall()
        else:
            wanted = list(dict.fromkeys(keys))
            found = [values for i in range(0, len(wanted), KEYS_PER_QUERY) for values in self.db.execute(
                f"{select} WHERE key IN ({', '.join('?' * len(wanted[i:i + KEYS_PER_QUERY]))})",
                wanted[i:i + KEYS_PER_QUERY])]
        rows = (_parsed(dict(zip(_COLUMNS, values)), self.path.parent) for values in found)
        return {row.key: row for row in rows}

    def designs(self, keys: list[str]) -> dict[str, dict[str, float]]:
        """The tuned values of the ``done`` cases among ``keys`` (a seeded case's starts)."""
        return {k: {name: float(row.result.parameters[name]) for name in row.result.tuned}
                for k, row in self.rows(keys).items() if row.result is not None}

    def statuses(self) -> dict[str, str]:
        return dict(self.db.execute("SELECT key, status FROM cases"))

    def claim(self, pending: list[str], n: int, since: float, retry: bool,
              cases: dict[str, Case]) -> tuple[list[str], dict[str, str]]:
        """Claim up to ``n`` of ``pending`` (in order) in one transaction: a key
        not in the store, a ``failed`` one that failed before ``since`` (when
        retrying), or a ``claimed`` one whose owner is gone. Returns the keys
        claimed and the keys found settled (done, or failed and kept) with
        their status; the rest are being computed by others."""
        now = time.time()
        picked: list[str] = []
        settled: dict[str, str] = {}
        host, pid = self.owner
        with self._transaction() as db:
            for key in pending:
                if len(picked) >= n:
                    break
                row = db.execute("SELECT status, host, pid, lease_until, finished_at FROM cases WHERE key = ?",
                                 (key,)).fetchone()
                if row is None:
                    c = cases[key]
                    db.execute("INSERT INTO cases (key, label, config, status, host, pid, lease_until, attempts, "
                               "claimed_at) VALUES (?, ?, ?, 'claimed', ?, ?, ?, 1, ?)",
                               (key, json.dumps(c.label), json.dumps(c.config, sort_keys=True), host, pid,
                                now + LEASE_S, now))
                    picked.append(key)
                    continue
                status, owner_host, owner_pid, lease, finished = row
                if status == "done" or (status == "failed" and (not retry or (finished or 0.0) >= since)):
                    settled[key] = status
                    continue
                if status == "claimed" and not _reclaimable(owner_host, owner_pid, lease, now):
                    continue
                db.execute("UPDATE cases SET status = 'claimed', host = ?, pid = ?, lease_until = ?, "
                           "attempts = attempts + 1, claimed_at = ? WHERE key = ?",
                           (host, pid, now + LEASE_S, now, key))
                picked.append(key)
        return picked, settled

    def finish(self, key: str, result: dict | None, error: str | None, seconds: float) -> None:
        """Record a case's outcome (a ``done`` row is never replaced)."""
        host, pid = self.owner
        with self._transaction() as db:
            row = db.execute("SELECT status FROM cases WHERE key = ?", (key,)).fetchone()
            if row is None or row[0] == "done":
                return
            db.execute("UPDATE cases SET status = ?, result = ?, error = ?, seconds = ?, host = ?, pid = ?, "
                       "lease_until = NULL, computed = computed + 1, finished_at = ? WHERE key = ?",
                       ("failed" if error is not None else "done",
                        json.dumps(result, default=_plain) if result is not None else None,
                        error, seconds, host, pid, time.time(), key))

    def renew(self) -> None:
        """Extend the leases of every case this process holds."""
        self.db.execute("UPDATE cases SET lease_until = ? WHERE status = 'claimed' AND host = ? AND pid = ?",
                        (time.time() + LEASE_S, *self.owner))

    def release(self) -> None:
        """Give up this process's claims: any process may take them at once."""
        self.db.execute("UPDATE cases SET lease_until = 0 WHERE status = 'claimed' AND host = ? AND pid = ?",
                        self.owner)


_NULL = type(None)
#: what a reader relies on in each column (a value of another type is corruption)
_KINDS = {"status": (str,), "error": (str, _NULL), "seconds": (int, float, _NULL), "host": (str, _NULL),
          "pid": (int, _NULL), "lease_until": (int, float, _NULL), "attempts": (int,), "computed": (int,),
          "claimed_at": (int, float, _NULL), "finished_at": (int, float, _NULL)}


def _is(value: Any, kinds: tuple) -> bool:
    """``value`` is of one of ``kinds`` (JSON's true is not a number)."""
    return isinstance(value, kinds) and (bool in kinds or not isinstance(value, bool))


def _kind_names(kinds: tuple) -> str:
    return " or ".join("NULL" if k is _NULL else k.__name__ for k in kinds)


def _parsed(row: dict, folder: Path) -> Row:
    """A stored row with its label parsed and a done case's result read into
    a :class:`Result` (the one model of result.json), or a StoreError naming
    the case (its key's first 16 digits) and the column that is not what
    dampopt writes. ``seconds`` may be NULL: stores written before a killed
    worker's case was timed by the client hold such rows."""
    key = row["key"]

    def bad(column: str, why: str) -> StoreError:
        name = key[:16] if isinstance(key, str) else repr(key)[:20]
        return StoreError(folder, f"sweep.db is corrupt: case {name}, column {column}: {why}; delete that row or "
                                  "move the store away, then rerun to recompute it")

    if not isinstance(key, str):
        raise bad("key", "not text")
    for column, kinds in _KINDS.items():
        if not _is(row[column], kinds):
            raise bad(column, f"{type(row[column]).__name__} {str(row[column])[:20]!r} where dampopt writes "
                              f"{_kind_names(kinds)}")
    if row["status"] not in ("claimed", "done", "failed"):
        raise bad("status", f"{row['status'][:20]!r} is not claimed, done or failed")
    for column in ("label", "result"):
        if column == "result" and row["status"] != "done":
            row["result"] = None  # only a done case's result is read
            continue
        try:
            row[column] = json.loads(row[column])
        except (TypeError, ValueError) as err:
            raise bad(column, f"not JSON ({type(err).__name__})") from None
    if not isinstance(row["label"], dict):
        raise bad("label", "not a mapping of axis values")
    if row["status"] == "done":
        if not isinstance(row["result"], dict):
            raise bad("result", "not a result.json mapping")
        try:
            res = Result.model_validate(row["result"])
        except ValidationError as err:
            first = err.errors(include_url=False)[0]
            where = ".".join(map(str, first["loc"]))[:60]
            raise bad("result", f"{where} is missing" if first["type"] == "missing"
                      else f"{where}: {first['msg'][:80]}") from None
        if res.objective.metric not in res.improvement_pct:  # what a report row shows
            raise bad("result", f"improvement_pct has no number for {res.objective.metric[:30]!r}")
        row["result"] = res
    return Row(**row)


def _reclaimable(host: str | None, pid: int | None, lease: float | None, now: float) -> bool:
    if host == HOST and pid is not None and not alive(int(pid)):
        return True  # its owner, on this host, is gone
    return lease is None or lease < now - STALE_S


def _plain(v):
    return v.tolist() if hasattr(v, "tolist") else float(v)


@contextmanager
def folder_lock(folder: Path) -> Iterator[None]:
    """An exclusive flock on the folder itself (no extra file): setting a
    sweep folder up and writing its report are one process at a time."""
    fd = os.open(folder, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)


def check_folder(out: Path) -> None:
    """Refuse an existing sweep --out whose store is broken (StoreError), or
    that is not a sweep folder dampopt wrote and nobody changed but its store
    (TargetError, ``output.check_target``: the store is identified by its
    format, not a checksum, so an interrupted sweep resumes in place); an
    absent, empty or new folder (a start killed before its store) passes.
    Before anything is written."""
    out = Path(out)
    if (out / "sweep.db").is_file():
        inspect_store(out / "sweep.db", out)
    check_target(out, "sweep")
    if not out.is_dir():
        return
    names = {p.name for p in out.iterdir()} - set(BOOKKEEPING) - _SETUP_LEFTOVERS
    if not names:
        return
    db, listing = out / "sweep.db", out / "sweep.json"
    if not db.exists():
        if listing.exists():
            raise StoreError(out, f"sweep.db is missing (sweep.json lists cases whose store is gone); {_MOVE_AWAY}")
        raise StoreError(out, "holds no sweep.db: a dampopt folder, but not a sweep's; choose another --out")
    if listing.exists():
        read_listing(out)


@dataclasses.dataclass(frozen=True, kw_only=True)
class Listed:
    """A case as sweep.json lists it."""

    id: int
    key: str
    label: dict[str, Any]


@dataclasses.dataclass(frozen=True, kw_only=True)
class Listing:
    """sweep.json (:meth:`SweepSpec.listing`): the current sweep's name,
    mode, axes, files and cases; what a report and ``SweepResults`` show."""

    name: str
    mode: str
    axes: tuple[str, ...]
    path: str
    base: str
    #: the results version that wrote it (absent from an older dampopt's listing)
    results_version: str | None
    cases: tuple[Listed, ...]


def read_listing(folder: Path) -> Listing:
    """sweep.json, checked: the current cases and their keys."""
    try:
        data = json.loads((folder / "sweep.json").read_text())
    except FileNotFoundError:
        raise StoreError(folder, "sweep.json is missing, so the sweep's cases are unknown; rerun dampopt sweep "
                                 f"with --out {folder} to write it") from None
    except (OSError, ValueError) as err:
        raise StoreError(folder, f"sweep.json is not JSON ({type(err).__name__}); {_RELIST}") from None
    try:
        ok = (all(isinstance(data[k], str) for k in ("name", "mode", "path", "base"))
              and all(isinstance(a, str) for a in data["axes"])
              and all(isinstance(c["key"], str) and isinstance(c["label"], dict) and isinstance(c["id"], int)
                      for c in data["cases"]))
    except (KeyError, TypeError):
        ok = False
    if not ok:
        raise StoreError(folder, f"sweep.json does not list a sweep's cases with their keys (an older dampopt's?); "
                                 f"{_RELIST}")
    for c in data["cases"]:
        lost = [a for a in data["axes"] if a not in c["label"]]
        if lost:
            raise StoreError(folder, f"sweep.json names the axis {lost[0]!r} but its case {c['id']} has no value "
                                     f"for it; {_RELIST}")
    return Listing(name=data["name"], mode=data["mode"], axes=tuple(data["axes"]), path=data["path"],
                   base=data["base"], results_version=data.get("results_version"),
                   cases=tuple(Listed(id=c["id"], key=c["key"], label=c["label"]) for c in data["cases"]))


def check_report_folder(folder: Path) -> None:
    """Refuse (StoreError) a folder ``dampopt report`` cannot render."""
    folder = Path(folder)
    if not folder.is_dir():
        raise StoreError(folder, "not a sweep folder (no such folder with sweep.db and sweep.json)")
    if not (folder / "sweep.db").exists():
        raise StoreError(folder, "sweep.db is missing: not a sweep folder, or its store was moved away")
    inspect_store(folder / "sweep.db", folder)
    check_owned(folder, "sweep")  # a copied sweep.db beside a user's report.md is not dampopt's to overwrite
    read_listing(folder)


def _write_listing(out: Path, sweep: SweepSpec) -> None:
    """sweep.json, replaced atomically, and only when it changes."""
    text = json.dumps(sweep.listing(), indent=2, allow_nan=False) + "\n"
    path = out / "sweep.json"
    if path.exists() and path.read_text() == text:
        return
    tmp = out / "sweep.json.tmp"
    tmp.write_text(text)
    tmp.replace(path)


def prepare(out: Path, sweep: SweepSpec, command: str | None = None) -> None:
    """The folder, its manifest (recording ``command``), store and listing, under the folder lock.
    The store comes before sweep.json: a killed start leaves a folder that
    resumes, and sweep.json without sweep.db is only ever a broken folder."""
    check_folder(out)
    out.mkdir(parents=True, exist_ok=True)
    with folder_lock(out), write_faults(out):
        check_folder(out)
        if read_manifest(out) is None:  # a new folder; an existing one stays byte for byte
            write_manifest(out, [], command, kind="sweep")
        if not (out / "sweep.db").exists():
            _create_store(out / "sweep.db")
        _write_listing(out, sweep)


class Renewer(threading.Thread):
    """Renews this process's leases every RENEW_S seconds, on its own connection."""

    def __init__(self, path: Path):
        super().__init__(daemon=True, name="dampopt-lease")
        self.path, self.stop = path, threading.Event()

    def run(self) -> None:
        store = Store(self.path)
        try:
            while not self.stop.wait(RENEW_S):
                try:
                    store.renew()
                except sqlite3.Error:
                    pass  # busy past BUSY_S: the next round tries again
        finally:
            store.close()


def write_failure(out: Path, err: OSError | sqlite3.Error) -> Exception:
    """One line for a sweep folder that could not be written: no room (the
    disk, a quota or ``ulimit -f``; SQLite says "disk I/O error" or "database
    or disk is full") is an OutputFolderError, another SQLite failure a
    StoreError; what was finished stays in the store either way. Any other
    OSError is returned as it is."""
    text = " ".join(str(err).split())[:100]
    kept = "every finished case is kept in sweep.db"
    room = f"{kept}: free space (or raise the limit) and rerun to resume"
    if isinstance(err, OSError):
        if err.errno not in FULL:
            return err
        return OutputFolderError(out, f"cannot write {Path(err.filename or '').name or 'a file'}: "
                                      f"{err.strerror} (the disk is full or a file-size limit is reached); {room}")
    if isinstance(err, sqlite3.OperationalError) and ("full" in text or "I/O" in text):
        return OutputFolderError(out, f"cannot write sweep.db (SQLite: {text}: the disk is full or a file-size "
                                      f"limit, ulimit -f, is reached); {room}")
    return StoreError(out, f"sweep.db cannot be written (SQLite: {text}); {kept}: rerun to resume")


