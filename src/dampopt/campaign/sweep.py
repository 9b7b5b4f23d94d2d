"""Batch sweeps: a base study and axes of overrides, run case by case into a
resumable SQLite store keyed by each case's content.

A sweep file:

    sweep: modelA_mass_travel
    base: ../modelA.yaml                 # a study config, relative to this file
    mode: optimise                       # optimise | evaluate
    params: thesis                       # evaluate mode: thesis | FILE.json (relative to this file)
    set: {multistart: {starts: 8}}       # overrides for every case (optional)
    axes:                                # the cases are the product of the axes
      - {key: tuned.mL.upper, values: [0.25, 0.5, 1.0]}
      - {key: constraints.travel_ratio.limit, grid: {from: 1, to: 3, points: 3}}
      - {key: fixed.m2, range: {from: 24, to: 36}}    # sampled, see below
    samples: 20                          # space-filling points over the range axes
    seed: 0

Each axis sets one dotted key of the base config (``fixed.m2``,
``tuned.mL.upper``, ``constraints.travel_ratio.limit``, ``model``, …), by a
``values`` list, a ``grid`` (linear or ``scale: log``), or a ``range``: the
range axes are sampled together by a seeded Latin hypercube of ``samples``
points, and that set is crossed with the other axes. Every case is valid
before anything runs, checked before the cases are expanded: each group of
axes that interact over its own values, on the base (:func:`load_sweep`).

**A case is its content.** The client resolves every path: each case is its
canonical study (:func:`dampopt.config.reader.canonical_study`: every default filled
in, the model file and initial-point files inlined), plus, in evaluate mode,
the parameter values themselves. A case's ``key`` is the SHA-256 of that
(JSON, sorted keys, compact; the per-case name ``NAME_3`` left out), the mode
and :data:`dampopt.campaign.versioning.RESULTS_VERSION`. So a rerun after editing the
axes recomputes only the cases that are new, a case that moved position keeps
its result, and a change of numerics (a bumped RESULTS_VERSION) recomputes
everything. Workers get plain data and never read the client's files, which
is what lets a Dask cluster without a shared filesystem run a sweep.

**The store** is one SQLite file, ``sweep.db`` (one file, atomic
transactions, readable by anything):

* ``meta(name, value)``: ``format`` (:data:`FORMAT`), the dampopt and
  results versions that created it;
* ``cases``, keyed by ``key TEXT PRIMARY KEY``: ``label`` (the axis values,
  JSON), ``config`` (the canonical case, JSON), ``status`` (``claimed``,
  ``done`` or ``failed``), ``result`` (its whole result.json, JSON),
  ``error``, ``seconds``, the owner ``host`` and ``pid``, ``lease_until``,
  ``attempts`` (claims) and ``computed`` (results recorded), and times.

``sweep.json`` beside it lists the current sweep's cases and their keys; the
report shows exactly those. Rows of cases no longer in the sweep (edited
axes) stay in the store and are counted, not shown.

**Resume, retry, sharing.** A run computes the cases of its sweep whose key
is not ``done``; ``failed`` ones are retried unless ``retry=False``
(``--no-retry``). A case is claimed in a ``BEGIN IMMEDIATE`` transaction with
a lease of :data:`LEASE_S` seconds, which a thread of the claiming process
renews while its pool (or cluster) works on it; so several processes on one
machine (or clients on several) may share a folder and together compute each
case once. A claimed case is reclaimed when its owner is a dead process on
this host (no need to wait for the lease: a dead process renews nothing), or
when its lease expired more than :data:`STALE_S` seconds ago (an owner on
another host, or one that hangs). A process whose remaining cases are all
claimed by live others waits for them, so every run ends with the whole
sweep settled. Setting up the folder (manifest, store, sweep.json) and
writing the report take an exclusive ``flock`` on the folder itself.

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

import copy
import dataclasses
import fcntl
import hashlib
import itertools
import json
import os
import socket
import sqlite3
import sys
import threading
import time
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Callable, Iterable, Iterator

import numpy as np

from ..config.errors import ConfigError, validate
from ..config.overrides import merge, set_key
from ..config.params import load_params
from ..config.reader import canonical_study, parse_study
from .. import arguments
from ..config.schema import MAX_CASES, Axis, SweepConfig
from ..errors import OutputFolderError, StoreError
from ..executors import NO_STATE, DaskCluster, Executor, choose, dask_logs_off
from ..optimise import runner
from ..optimise.exchange import Exchange
from ..optimise.problem import load_libraries
from ..optimise.runner import Structures
from ..progress import SweepProgress
from ..config.yamlfile import read_yaml_file
from ..results.output import (BOOKKEEPING, FULL, dampopt_version, alive, check_owned, check_target, read_manifest, replace_files,
                              write_faults, write_manifest)
from ..results.plots import new_axes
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
#: how often a waiting process looks at the store again
POLL_S = 0.5
HOST = socket.gethostname()
_SETUP_LEFTOVERS = {"sweep.json.tmp", "sweep.db.new", "sweep.db.new-journal"}
_MOVE_AWAY = "move it away or delete it, then rerun to recompute"
#: a broken listing is rewritten from the sweep file (the store keeps every case)
_RELIST = "delete it and rerun dampopt sweep with this --out to rewrite it (finished cases are kept)"




# ----------------------------------------------------------------------------- cases
def _axis_values(axis: Axis) -> list:
    if axis.values is not None:
        return list(axis.values)
    g = axis.grid
    return [float(v) for v in (np.geomspace(g.start, g.to, g.points) if g.scale == "log"
                               else np.linspace(g.start, g.to, g.points))]


def case_key(canonical: dict, mode: str, params: dict | None) -> str:
    """A case's identity: SHA-256 of its canonical study without its name, its
    mode, its parameter values (evaluate mode) and the results version."""
    blob = {"study": {k: v for k, v in canonical.items() if k != "study"}, "mode": mode,
            "params": params if mode == "evaluate" else None, "results_version": RESULTS_VERSION}
    text = json.dumps(blob, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()


#: a case's numbers that its NLP takes as parameters, not as constants of its graph
NLP_NUMBERS = {"limit", "k", "epsilon"}


def structure_key(canonical: dict, study) -> str:
    """The structure of a case's NLP (``optimise.runner.Structures``): its
    canonical study without what the NLP takes as numbers (the tuned bounds,
    whose names and scaling stay, and the constraints' limits) or does not
    use (name, description, reference, the search settings other than the
    screening iterations)."""
    rest = {k: v for k, v in canonical.items() if k not in ("study", "description", "reference", "tuned", "multistart")}
    rest["constraints"] = {name: {k: v for k, v in c.items() if k not in NLP_NUMBERS} if isinstance(c, dict) else c
                           for name, c in (canonical.get("constraints") or {}).items()}
    blob = [rest, [(t.name, t.log) for t in study.tuned], study.screen_iterations]
    return hashlib.sha256(json.dumps(blob, sort_keys=True, separators=(",", ":")).encode()).hexdigest()


def load_sweep(path: str | Path) -> dict:
    """Read and validate a sweep file and its cases; returns name, mode,
    params spec and the cases, each as plain data: its key, label, canonical
    study and (evaluate mode) resolved parameter values.

    Validation comes before expansion: the base (with ``set``) once, then
    each group of axes that interact (:func:`_interact`) over the product of
    its own values only, each on the base; a lone axis is each of its values
    once. A case is then the base's canonical form with the changes its
    groups' values made (:func:`_diff`), so no case is validated (or its
    model built) again: a bad value among 9990 cases is refused in about a
    second. Groups whose changes touch one entry of the form (two tuned bounds
    clipping one initial point) are merged and validated together, so the
    composed form is always the one ``canonical_study`` gives."""
    path = Path(path)
    spec = validate(SweepConfig, read_yaml_file(path, "sweep"), path)
    base_path = path.parent / spec.base
    if not base_path.is_file():
        raise ConfigError(path, "base", f"no such study config {base_path}")
    base = read_yaml_file(base_path, "study")  # a malformed base is named by its own path
    parse_study(base, base_path)      # so is a base that is not a valid study
    merge(base, spec.set or {})
    params_spec = spec.params if spec.params == "thesis" else str(path.parent / spec.params)
    name = spec.sweep or path.stem
    axes = [_Axis(i, (a.key,), [(v,) for v in _axis_values(a)]) for i, a in enumerate(spec.axes) if a.range is None]
    sampled = [(i, a) for i, a in enumerate(spec.axes) if a.range is not None]
    if sampled:  # the range axes: one joint axis of space-filling points
        from ..optimise.multistart import latin_hypercube

        u = latin_hypercube(spec.samples, len(sampled), spec.seed)
        points = [tuple(float(a.range.start * (a.range.to / a.range.start) ** x if a.range.scale == "log"
                              else a.range.start + (a.range.to - a.range.start) * x)
                        for (_, a), x in zip(sampled, row)) for row in u]
        axes.append(_Axis(sampled[0][0], tuple(a.key for _, a in sampled), points,
                          {a.key: i for i, a in sampled}))

    def form(combo: dict[str, Any], where: str) -> dict:
        """The canonical study (and parameter values) of the base with ``combo`` set."""
        cfg = copy.deepcopy(base)
        for key, value in combo.items():
            set_key(cfg, key, value, path, where)
        cfg["study"] = f"{name}_0"
        try:
            canonical = canonical_study(cfg, base_path)
        except ConfigError as err:  # the base alone is valid: with no axis value, set is at fault
            raise ConfigError(path, where or "set", _reason(err)) from None
        try:
            params = load_params(params_spec, parse_study(canonical, base_path)) if spec.mode == "evaluate" else None
        except ConfigError as err:
            raise ConfigError(path, f"params ({where})" if where else "params", str(err)) from None
        return {"study": canonical, "params": params}

    base_form = form({}, "")
    groups = _validated_groups(axes, base_form, form)
    places = [[axes.index(ax) for ax in g.axes] for g in groups]
    cases = []
    for combo in itertools.product(*[range(len(a.values)) for a in axes]):
        case, label = base_form, {}
        for ax, i in zip(axes, combo):
            label.update(zip(ax.keys, ax.values[i]))
        for g, at in zip(groups, places):
            case = _apply(case, g.changes[tuple(combo[j] for j in at)])
        canonical = dict(case["study"], study=f"{name}_{len(cases)}")
        cases.append({"id": len(cases), "key": case_key(canonical, spec.mode, case["params"]), "label": label,
                      "config": canonical, "params": case["params"], "wave": 0, "seeds": []})
    if spec.mode == "optimise" and spec.warm not in ("off", False):
        _plan_waves(cases, spec.warm, base_form["study"], base_path, path)
    return {"name": name, "mode": spec.mode, "params": spec.params,
            "axes": [k for a in axes for k in a.keys], "cases": cases, "path": str(path), "base": str(base_path)}


def _plan_waves(cases: list[dict], warm, base: dict, base_path: Path, path: Path) -> None:
    """The warm-start schedule (``warm`` of the sweep file): each case's wave
    (``warm.wave`` cases by case order) and seeds (the ids of its
    ``warm.seeds`` nearest cases of earlier waves); a case of a later wave
    searches with ``warm.multistart``, which is part of its config (and key).
    The schedule follows from the file alone, never from timing, so a
    resumed sweep gives the table of an uninterrupted one."""
    cfg = copy.deepcopy(base)
    for key, value in warm.multistart.items():
        set_key(cfg, f"multistart.{key}", value, path, f"warm.multistart.{key}")
    try:  # the seeded search validated once, on the base: no other key changes what it may be
        seeded = canonical_study(cfg, base_path)["multistart"]
    except ConfigError as err:
        raise ConfigError(path, "warm.multistart", _reason(err)) from None
    overrides = {k: seeded[k] for k in warm.multistart}
    # each numeric axis scaled by its range: a case's neighbours along every axis count alike
    numbers: dict[str, list[float]] = {}
    for c in cases:
        for k, v in c["label"].items():
            if _is_number(v):
                numbers.setdefault(k, []).append(v)
    spans = {k: (max(v) - min(v)) or 1.0 for k, v in numbers.items()}

    def distance(a: dict, b: dict) -> float:
        return sum(((a["label"][k] - b["label"][k]) / spans[k]) ** 2 if k in spans and _is_number(a["label"][k])
                   and _is_number(b["label"][k]) else float(a["label"][k] != b["label"][k]) for k in a["label"])

    for c in cases:
        c["wave"] = c["id"] // warm.wave
        if c["wave"]:
            c["config"] = dict(c["config"], multistart={**c["config"]["multistart"], **overrides})
            c["key"] = case_key(c["config"], "optimise", c["params"])
            earlier = cases[:c["wave"] * warm.wave]
            c["seeds"] = [e["id"] for e in sorted(earlier, key=lambda e: (distance(c, e), e["id"]))[:warm.seeds]]


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


class _Axis:
    """One axis of cases: its keys (several for the joint axis of sampled
    ranges), its values (one tuple per case, a value per key) and the index
    in the sweep file's ``axes`` of each key, for messages."""

    def __init__(self, index: int, keys: tuple[str, ...], values: list[tuple], indices: dict | None = None):
        self.keys, self.values = keys, values
        self.indices = indices or {k: index for k in keys}

    def where(self, i: int) -> str:
        return " with ".join(f"axes[{self.indices[k]}] {k} = {v!r}"[:80] for k, v in zip(self.keys, self.values[i]))


class _Group:
    """Axes validated together over the product of their values; ``changes``
    maps each combination (value indices, in the order of ``axes``) to what it
    changes in the base's form."""

    def __init__(self, axes: list[_Axis], base_form: dict, form) -> None:
        self.axes, self.changes = axes, {}
        for combo in itertools.product(*[range(len(a.values)) for a in axes]):
            values = {k: v for a, i in zip(axes, combo) for k, v in zip(a.keys, a.values[i])}
            where = " with ".join(a.where(i) for a, i in zip(axes, combo))
            self.changes[combo] = _diff(base_form, form(values, where))
        self.touched = {p for ops in self.changes.values() for p, _ in ops}

    def meets(self, other: "_Group") -> bool:
        """Some entry of the form (or one inside it) is changed by both."""
        return any(p[:len(q)] == q or q[:len(p)] == p for p in self.touched for q in other.touched)


def _topics(key: str) -> set[str]:
    """What the checks of a study read when ``key`` changes: a parameter
    (its bounds, fixed value, reference value), the frequency grid and the
    bands inside it, the rod (Ar, Ap and the rod-area limit), or ``*`` (the
    model, its variant and the vehicle decide every other check)."""
    parts = key.split(".")
    head, name = parts[0], parts[1] if len(parts) > 1 else None
    if head in ("model", "variant", "vehicle"):
        return {"*"}
    if head in ("tuned", "fixed") or (head == "reference" and name == "optimum"):
        param = name if head != "reference" else (parts[2] if len(parts) > 2 else None)
        if param is None:
            return {"param:*", "rod"}
        return {f"param:{param}"} | ({"rod"} if param in ("Ar", "Ap") else set())
    if head == "reference" and name is None:
        return {"param:*", "rod", "reference"}
    if head == "multistart" and name in (None, "initial_points"):
        return {"param:*", "multistart"}  # initial points name and are clipped to every tuned bound
    topics = set()
    if head in ("grid", "objective") or (head == "constraints" and name in (None, "travel_ratio", "harshness")):
        topics.add("frequency")  # the bands lie inside the grid
    if head == "constraints" and name in (None, "rod_area"):
        topics.add("rod")
    return topics or {head}


def _interact(a: _Axis, b: _Axis) -> bool:
    """Two axes are validated together when the checks of one read what the other sets."""
    ta = set().union(*map(_topics, a.keys))
    tb = set().union(*map(_topics, b.keys))
    if "*" in ta or "*" in tb or ta & tb:
        return True
    return any(t.startswith("param:") for t in ta) and "param:*" in tb or \
        any(t.startswith("param:") for t in tb) and "param:*" in ta


def _validated_groups(axes: list[_Axis], base_form: dict, form) -> list[_Group]:
    """The axes in groups that do not interact, each validated over its own
    product (ConfigError on the first bad combination); groups whose changes
    meet in the form are merged and validated again together."""
    parts: list[list[_Axis]] = []
    for ax in axes:  # the connected sets of interacting axes
        joined = [p for p in parts if any(_interact(ax, b) for b in p)]
        parts = [p for p in parts if p not in joined] + [[b for p in joined for b in p] + [ax]]
    groups = [_Group(sorted(p, key=axes.index), base_form, form) for p in parts]
    while True:
        pair = next(((g, h) for i, g in enumerate(groups) for h in groups[i + 1:] if g.meets(h)), None)
        if pair is None:
            return groups
        groups = [g for g in groups if g not in pair] + [_Group(sorted(pair[0].axes + pair[1].axes, key=axes.index),
                                                                base_form, form)]


_GONE = object()  # an entry the changed form does not have


def _diff(a: dict, b: dict, at: tuple = ()) -> list[tuple[tuple, Any]]:
    """The entries of form ``b`` that differ from ``a``: (path, value or _GONE)."""
    out = []
    for k in sorted(a.keys() | b.keys(), key=str):
        x, y = a.get(k, _GONE), b.get(k, _GONE)
        if isinstance(y, dict) and (isinstance(x, dict) or (x is _GONE and y)):
            # a section the base lacks is entered too: two axes adding fixed.m2 and fixed.k2r do not meet
            out += _diff(x if isinstance(x, dict) else {}, y, at + (k,))
        elif type(x) is not type(y) or x != y:
            out.append((at + (k,), y))
    return out


def _apply(form: dict, changes: list[tuple[tuple, Any]]) -> dict:
    """``form`` with ``changes`` made, copying only the mappings on their paths (the rest is shared)."""
    form = dict(form)
    for path, value in changes:
        node = form
        for k in path[:-1]:
            node[k] = node = dict(node.get(k, {}))
        if value is _GONE:
            del node[path[-1]]
        else:
            node[path[-1]] = value
    return form


def _reason(err: ConfigError) -> str:
    """An error's message without its file (the sweep file is named instead)."""
    text = str(err)
    return text[len(err.path) + 2:] if text.startswith(f"{err.path}: ") else text


# ----------------------------------------------------------------------------- the store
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

    def rows(self, keys: Iterable[str] | None = None) -> dict[str, dict]:
        """The rows of ``keys`` (every row without), each read defensively:
        a value no dampopt wrote (a flipped byte, a hand edit) is a
        StoreError naming the case and the column, never a crash later."""
        wanted = None if keys is None else set(keys)
        out = {}
        for values in self.db.execute(f"SELECT {', '.join(_COLUMNS)} FROM cases"):
            row = dict(zip(_COLUMNS, values))
            if wanted is None or row["key"] in wanted:
                out[row["key"]] = _parsed(row, self.path.parent)
        return out

    def designs(self, keys: list[str]) -> dict[str, dict[str, float]]:
        """The tuned values of the ``done`` cases among ``keys`` (a seeded case's starts)."""
        out = {}
        marks = ", ".join("?" * len(keys))
        for values in self.db.execute(f"SELECT {', '.join(_COLUMNS)} FROM cases WHERE status = 'done' "
                                      f"AND key IN ({marks})", keys):
            row = _parsed(dict(zip(_COLUMNS, values)), self.path.parent)
            out[row["key"]] = {name: float(row["result"]["parameters"][name]) for name in row["result"]["tuned"]}
        return out

    def statuses(self) -> dict[str, str]:
        return dict(self.db.execute("SELECT key, status FROM cases"))

    def claim(self, pending: list[str], n: int, since: float, retry: bool,
              cases: dict[str, dict]) -> tuple[list[str], dict[str, str]]:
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
                               (key, json.dumps(c["label"]), json.dumps(c["config"], sort_keys=True), host, pid,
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
#: the paths into a done case's result.json that the report and SweepResults read
_RESULT_PATHS = {("objective", "metric"): (str,), ("improvement_pct",): (dict,), ("harshness", "value"): (int, float),
                 ("constraints", "satisfied"): (bool,), ("constraints", "travel_ratio_max"): (int, float, _NULL),
                 ("passive", "passive"): (bool,), ("verification",): (dict,), ("parameters",): (dict,)}


def _is(value: Any, kinds: tuple) -> bool:
    """``value`` is of one of ``kinds`` (JSON's true is not a number)."""
    return isinstance(value, kinds) and (bool in kinds or not isinstance(value, bool))


def _kind_names(kinds: tuple) -> str:
    return " or ".join("NULL" if k is _NULL else k.__name__ for k in kinds)


def _parsed(row: dict, folder: Path) -> dict:
    """A stored row with its label and result parsed, or a StoreError naming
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
        res = row["result"]
        for path, kinds in _RESULT_PATHS.items():
            node = res
            for part in path:
                node = node.get(part, KeyError) if isinstance(node, dict) else KeyError
            if not _is(node, kinds):
                raise bad("result", f"{'.'.join(path)} is missing or not {_kind_names(kinds)}")
        if not _is(res["improvement_pct"].get(res["objective"]["metric"]), (int, float)):
            raise bad("result", f"improvement_pct has no number for {res['objective']['metric'][:30]!r}")
    return row


def _reclaimable(host: str | None, pid: int | None, lease: float | None, now: float) -> bool:
    if host == HOST and pid is not None and not alive(int(pid)):
        return True  # its owner, on this host, is gone
    return lease is None or lease < now - STALE_S


def _plain(v):
    return v.tolist() if hasattr(v, "tolist") else float(v)


# ----------------------------------------------------------------------------- the folder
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


def read_listing(folder: Path) -> dict:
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
    return data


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


def _listing(sweep: dict) -> dict:
    return ({k: sweep[k] for k in ("name", "mode", "axes", "path", "base")}
            | {"results_version": RESULTS_VERSION,
               "cases": [{"id": c["id"], "key": c["key"], "label": c["label"]} for c in sweep["cases"]]})


def _write_listing(out: Path, sweep: dict) -> None:
    """sweep.json, replaced atomically, and only when it changes."""
    text = json.dumps(_listing(sweep), indent=2, allow_nan=False) + "\n"
    path = out / "sweep.json"
    if path.exists() and path.read_text() == text:
        return
    tmp = out / "sweep.json.tmp"
    tmp.write_text(text)
    tmp.replace(path)


def _prepare(out: Path, sweep: dict, command: str | None) -> None:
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


# ----------------------------------------------------------------------------- running cases
#: a case as its worker gets it: key, canonical study, label path, mode, parameter values, seeds
Job = tuple[str, dict, str, str, "dict | None", "tuple[dict[str, float], ...]"]


def run_case(structures: Structures, job: Job) -> tuple[str, dict | None, str | None, float]:
    """One case, from plain data only (so any executor can ship it, and a
    worker never reads the client's files): its key, canonical study (model
    inlined), a label for its path, the mode, the parameter values and the
    seeds (the tuned values of earlier cases' optima it also starts from,
    each clipped to its bounds). The worker parses the study; its NLP is a
    view of the one ``structures`` (this worker's, ``Structures``) holds for
    the case's structure, built at the first case of that structure."""
    from ..results.postprocess import summarise

    key, config, label_path, mode, params, seeds = job
    t0 = time.perf_counter()
    try:
        study = parse_study(config, label_path)
        if seeds:
            study = dataclasses.replace(study, initial_points=study.initial_points + tuple(
                {t.name: min(max(seed[t.name], t.lower), t.upper) for t in study.tuned} for seed in seeds))
        if mode == "evaluate":
            outcome = runner.evaluate(study, dict(params))
        else:
            outcome = runner.optimise(study, workers=1, nlp=structures.nlp(study, structure_key(config, study)))
        return key, summarise(outcome).to_dict(), None, time.perf_counter() - t0
    except Exception as err:  # a failed case is recorded, the sweep goes on
        return key, None, f"{type(err).__name__}: {err}", time.perf_counter() - t0


def run_fresh_case(job: Job) -> tuple[str, dict | None, str | None, float]:
    """:func:`run_case` where a worker keeps no state (a Dask cluster's)."""
    return run_case(Structures(), job)


def _prebuild(structures: Structures, case: dict, label_path: str) -> None:
    """The NLP of the first case's structure built here, its compiled library
    found or built, before the pool starts: workers started by fork inherit
    them, others get the library's path with the NLP, so no two workers
    compile the same graph at once."""
    try:
        study = parse_study(case["config"], label_path)
        nlp = structures.nlp(study, structure_key(case["config"], study))
    except Exception:  # noqa: BLE001 — a case that cannot be built fails as a case, in its worker
        return
    load_libraries([nlp, nlp.coarse, Exchange(nlp, 0).slot_nlp()])


class _Renewer(threading.Thread):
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


def run_sweep(sweep: dict, out: Path, workers: int = 1, progress: Callable[[SweepProgress], None] | None = None,
              command: str | None = None, scheduler: str | None = None, client=None, retry: bool = True,
              start_method: str | None = None) -> dict:
    """Compute the cases of ``sweep`` not yet ``done`` in out/sweep.db (and
    the failed ones, when ``retry``) on the local pool of ``workers``
    processes (started by ``start_method``, ``executors.START_METHODS``), or
    on the Dask cluster of ``client`` (or at ``scheduler``, connected here
    before anything is written and closed at the end), sharing the store with
    any other process working on the same folder; ``executors.choose`` makes
    the executor. Returns a summary: total (distinct cases), computed (by
    this process), done, failed, the first error, and whether there was
    nothing to do. ``progress`` is told the state as cases settle; a new
    folder's manifest records ``command``."""
    # no pool of fewer than one process: it would wait for ever for room to run a case
    workers = arguments.integer("run_sweep", "workers", workers, 1, MAX_CASES)
    out = Path(out)
    check_folder(out)
    local = client is None and not scheduler
    # a local pool's workers each keep the NLPs of the structures they met (``run_case``)
    executor = choose(client if client is not None else scheduler or "local", workers, method=start_method,
                      state=Structures() if local else NO_STATE, stateful=local,
                      kept=f"finished cases are kept in {out}/sweep.db: start a scheduler and rerun to resume")
    try:
        try:
            _prepare(out, sweep, command)
        except (OSError, sqlite3.Error) as err:
            raise _write_failure(out, err) from None
        if not isinstance(executor, DaskCluster):
            return _compute(sweep, out, progress, executor, retry)
        with dask_logs_off():
            return _compute(sweep, out, progress, executor, retry)
    finally:
        executor.close()  # a pool's workers ended; a scheduler connected here closed quietly


def _compute(sweep: dict, out: Path, report: Callable[[SweepProgress], None] | None, executor: Executor,
             retry: bool) -> dict:
    cases: dict[str, dict] = {}
    for c in sweep["cases"]:
        cases.setdefault(c["key"], c)  # two cases of the same content are computed once
    keys = list(cases)
    total = len(keys)
    store = Store(out / "sweep.db")
    since = time.time()
    try:
        at_start = {k: r["status"] for k, r in store.rows(keys).items()}  # a corrupt row is refused before work
    except StoreError:
        store.close()
        raise
    state = {k: at_start[k] for k in keys if at_start.get(k) == "done"
             or (at_start.get(k) == "failed" and not retry)}  # settled: key -> done | failed
    pending = [k for k in keys if k not in state]
    wave = {k: cases[k]["wave"] for k in keys}  # non-decreasing along keys (case order)
    key_of = {c["id"]: c["key"] for c in sweep["cases"]}
    first_open = [0]  # keys[:first_open] are settled

    def ready() -> list[str]:
        """The pending cases of the earliest wave not settled: a wave starts
        once every case of the waves before it is (``_plan_waves``)."""
        while first_open[0] < total and keys[first_open[0]] in state:
            first_open[0] += 1
        current = wave[keys[first_open[0]]] if first_open[0] < total else 0
        return list(itertools.takewhile(lambda k: wave[k] <= current, pending))

    def seeds(key: str) -> tuple[dict[str, float], ...]:
        """The optima of the case's seed cases that are done, in seed order."""
        want = [key_of[i] for i in cases[key]["seeds"]]
        found = store.designs(want) if want else {}
        return tuple(found[k] for k in want if k in found)

    summary = {"total": total, "cases": len(sweep["cases"]), "computed": 0, "nothing_to_compute": not pending}
    t0, settled_at_start, others = time.perf_counter(), len(state), [0]

    def progress(final: bool = False) -> None:
        if report is None:
            return
        rate = (len(state) - settled_at_start) / max(time.perf_counter() - t0, 1e-9)
        report(SweepProgress(settled=len(state), total=total, failed=sum(1 for s in state.values() if s == "failed"),
                             eta_s=(total - len(state)) / rate if rate > 0 and len(state) < total else None,
                             waiting=others[0] if not in_flight and not final else 0, final=final))

    executor.at_most(len(pending))  # a local pool of no more processes than cases
    if pending and sweep["mode"] == "optimise" and not isinstance(executor, DaskCluster):
        _prebuild(executor.state, cases[pending[0]], sweep["base"])
    renewer: _Renewer | None = None
    in_flight: dict[Any, tuple[str, float]] = {}  # future -> its case key and when it was sent
    try:
        if pending:
            progress()
        while pending or in_flight:
            room = executor.capacity() - len(in_flight)
            now_ready = ready()
            if room > 0 and now_ready:
                picked, settled = store.claim(now_ready, room, since, retry, cases)
                state.update(settled)
                pending = [k for k in pending if k not in settled and k not in picked]
                # the rest of this wave: claimed by live others
                others[0] = len([k for k in now_ready if k not in settled and k not in picked]) \
                    if len(picked) < room else 0
                for key in picked:
                    c = cases[key]
                    job = (key, c["config"], sweep["base"], sweep["mode"], c["params"], seeds(key))
                    fn = run_fresh_case if isinstance(executor, DaskCluster) else run_case
                    in_flight[executor.submit(fn, job)] = key, time.perf_counter()
                if picked and renewer is None:  # after the pool forked its workers
                    renewer = _Renewer(out / "sweep.db")
                    renewer.start()
            if not in_flight:
                if not pending:
                    break
                progress()
                time.sleep(POLL_S)  # the rest are others' to compute: wait for them
                continue
            for fut, outcome, died in executor.wait(in_flight, POLL_S):
                key, sent = in_flight.pop(fut)
                # a case whose worker died is timed here, from when it was sent: its row is complete
                _, result, error, seconds = outcome if outcome else (key, None, died, time.perf_counter() - sent)
                store.finish(key, result, error, seconds)
                state[key] = "failed" if error is not None else "done"
                summary["computed"] += 1
            progress()
    except BaseException as err:
        try:
            store.release()  # an interrupted process's cases are free for the next one at once
        except sqlite3.Error:
            pass  # the store cannot be written: this process's claims are taken back once it is gone
        if isinstance(err, sqlite3.Error):
            raise _write_failure(out, err) from None
        raise
    finally:
        if renewer is not None:
            renewer.stop.set()
        executor.close()  # the pool's workers end (a cluster stays for its owner)
        if not summary["nothing_to_compute"]:
            progress(final=True)
        rows = {k: (status, error) for k, status, error in store.db.execute("SELECT key, status, error FROM cases")}
        store.close()
    failed = [rows[k][1] for k in keys if rows.get(k, ("",))[0] == "failed"]
    summary.update(done=sum(1 for k in keys if rows.get(k, ("",))[0] == "done"), failed=len(failed),
                   first_error=failed[0] if failed else None)
    return summary




def _write_failure(out: Path, err: OSError | sqlite3.Error) -> Exception:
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


def _pareto_plot(path: Path, cost: np.ndarray, gain: np.ndarray, xlabel: str, ylabel: str, title: str) -> None:
    """Cases and their Pareto front: least cost, most gain (a PNG at ``path``)."""
    front = sorted((i for i in range(len(gain)) if not any(
        gain[j] >= gain[i] and cost[j] <= cost[i] and (gain[j] > gain[i] or cost[j] < cost[i])
        for j in range(len(gain)))), key=lambda i: cost[i])
    ax = new_axes()
    fig = ax.figure
    ax.plot(cost, gain, "o", color="0.6", label="cases")
    ax.plot(cost[front], gain[front], "-o", color="C3", label="Pareto front")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path)


def write_report(folder: Path, if_changed: bool = False) -> Path:
    """report.md with the case table of the CURRENT sweep (the cases sweep.json
    lists, looked up by key), an improvement surface (two axes) and a Pareto
    front of improvement against harshness. Stored cases no longer in the
    sweep are counted, not shown. With ``if_changed``, a report.md already
    rendered from the same listing and rows is left as it is (a rerun that
    computed nothing changes no file). StoreError on a broken folder,
    before anything is written."""
    folder = Path(folder)
    check_report_folder(folder)
    with folder_lock(folder):
        check_report_folder(folder)
        meta = read_listing(folder)
        keys = {c["key"] for c in meta["cases"]}
        store = Store(folder / "sweep.db", readonly=True)
        try:
            stored = store.rows(keys)  # only the rows shown are read: a corrupt row elsewhere is not in the way
            others = sum(1 for k in store.statuses() if k not in keys)
        finally:
            store.close()
        digest = hashlib.sha256(json.dumps(
            [meta, others, sorted((k, r["status"], r["finished_at"], r["computed"]) for k, r in stored.items())],
            sort_keys=True, default=str).encode()).hexdigest()[:16]
        stamp = f"<!-- dampopt report of store state {digest} -->"
        report = folder / "report.md"
        if if_changed and report.is_file() and stamp in report.read_text(errors="replace"):
            return report
        replace_files(folder, lambda into: _render(folder, into, meta, stored, others, stamp))
        return report


def _render(folder: Path, into: Path, meta: dict, stored: dict[str, dict], others: int, stamp: str) -> None:
    """Write the report of ``folder`` into ``into`` (``replace_files`` moves it in)."""

    rows = []
    for c in meta["cases"]:
        row = stored.get(c["key"]) or {"status": None, "result": None, "error": None, "seconds": None}
        rows.append({"id": c["id"], "label": c["label"], "status": row["status"], "error": row["error"],
                     "result": row["result"] if row["status"] == "done" else None, "seconds": row["seconds"]})
    axes = meta["axes"]
    ok = [r for r in rows if r["result"]]
    metric = ok[0]["result"]["objective"]["metric"] if ok else "relative_position"
    finished = sum(1 for r in rows if r["status"] in ("done", "failed"))
    failed = sum(1 for r in rows if r["status"] == "failed")
    note = (f" {others} stored case{'s are' if others != 1 else ' is'} not in this sweep (edited axes); kept in "
            "`sweep.db`." if others else "")
    lines = [f"# Sweep {meta['name']} ({meta['mode']})", "",
             f"Base study `{meta['base']}`, sweep file `{meta['path']}`; {finished} of {len(meta['cases'])} cases "
             f"finished, {failed} failed.{note} Regenerate with `dampopt report {folder}`.", "",
             "| case | " + " | ".join(axes) + f" | {metric.replace('_', ' ')} improvement (%) | harshness | "
             "travel max | passive | fair | verified | s |", "|---" * (len(axes) + 8) + "|"]
    for r in rows:
        res = r["result"]
        cells = [str(r["id"])] + [f"{r['label'][a]:g}" if isinstance(r["label"][a], float) else str(r["label"][a])
                                  for a in axes]
        if res:
            tr = res["constraints"]["travel_ratio_max"]
            cells += [f"{res['improvement_pct'][metric]:.2f}", f"{res['harshness']['value']:.3f}",
                      "–" if tr is None else f"{tr:.3f}", "yes" if res["passive"]["passive"] else "no",
                      "yes" if res.get("fair") else "**no**", _verified(res), _seconds(r["seconds"])]
        elif r["status"] == "failed":
            why = " ".join(str(r["error"]).split()).replace("|", "\\|")
            cells += [f"failed: {why}", "", "", "", "", "", _seconds(r["seconds"])]
        else:
            cells += ["being computed" if r["status"] == "claimed" else "not computed yet", "", "", "", "", "", ""]
        lines.append("| " + " | ".join(cells) + " |")
    figures = []
    numeric = [a for a in axes if all(isinstance(r["label"][a], (int, float)) for r in ok)]
    if len(numeric) >= 2 and ok:
        a, b = numeric[:2]
        xs, ys = sorted({r["label"][a] for r in ok}), sorted({r["label"][b] for r in ok})
        Z = np.full((len(ys), len(xs)), np.nan)
        for r in ok:
            Z[ys.index(r["label"][b]), xs.index(r["label"][a])] = r["result"]["improvement_pct"][metric]
        ax = new_axes((6.4, 4.4))
        fig = ax.figure
        im = ax.imshow(Z, origin="lower", aspect="auto", cmap="viridis")
        ax.set_xticks(range(len(xs)), [f"{x:g}" for x in xs])
        ax.set_yticks(range(len(ys)), [f"{y:g}" for y in ys])
        ax.set_xlabel(a)
        ax.set_ylabel(b)
        for (i, j), z in np.ndenumerate(Z):
            if np.isfinite(z):
                ax.text(j, i, f"{z:.1f}", ha="center", va="center", color="w", fontsize=8)
        fig.colorbar(im, label=f"{metric.replace('_', ' ')} improvement (%)")
        ax.set_title(f"{meta['name']}: improvement surface", fontsize=10)
        fig.tight_layout()
        fig.savefig(into / "surface.png")
        figures.append(("Improvement surface", "surface.png"))
    if ok:
        imp = np.array([r["result"]["improvement_pct"][metric] for r in ok])
        ylabel = f"{metric.replace('_', ' ')} improvement (%)"
        axes_to_plot = [("harshness", "harshness max |D|/|D_baseline| (30-150 Hz)",
                         np.array([r["result"]["harshness"]["value"] for r in ok]))]
        if all("mL" in r["result"]["parameters"] for r in ok):
            axes_to_plot.append(("mass", "decoupler mass mL at the optimum (kg)",
                                 np.array([r["result"]["parameters"]["mL"] for r in ok])))
        for stem, xlabel, cost in axes_to_plot:
            _pareto_plot(into / f"pareto_{stem}.png", cost, imp, xlabel, ylabel,
                         f"{meta['name']}: improvement against {xlabel.split(' (')[0].split(' max')[0]}")
            figures.append((f"Pareto front: improvement against {stem}", f"pareto_{stem}.png"))
    lines += [""] + [f"## {title}\n\n![{title}]({png})\n" for title, png in figures] + [stamp]
    (into / "report.md").write_text("\n".join(lines) + "\n")


def _seconds(seconds: float | None) -> str:
    """A case's time; "–" where a store of an older dampopt recorded none."""
    return "–" if seconds is None else f"{seconds:.1f}"


def _verified(res: dict) -> str:
    """A case's design is verified when every constraint holds to 1e-6 and,
    for an optimum, the exchange converged."""
    ex = res["verification"].get("exchange")
    return "yes" if res["constraints"]["satisfied"] and (ex is None or ex["converged"]) else "**no**"
