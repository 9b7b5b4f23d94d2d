"""YAML and JSON input files, read defensively.

Study configs, model files and sweep files are YAML; ``--params`` files and
``initial_points`` are JSON. Every one of them is a mapping of keys. Anything
but a regular file (a folder, a FIFO, a device: opening a FIFO waits for a
writer for ever), duplicate keys, anchors and aliases (the "billion laughs"
expansion), non-UTF-8 text, files above :data:`MAX_FILE_BYTES` and a file
that is not a non-empty mapping (empty, comments only, a list, a scalar) are
refused with one line before anything is parsed further.
"""

from __future__ import annotations

import json
import os
import re
import stat
from pathlib import Path
from typing import Any

import yaml

from .errors import KINDS, ConfigError, short

#: the largest input file read (a study config is a few hundred bytes)
MAX_FILE_BYTES = 1_000_000


class _Loader(yaml.SafeLoader):
    """SafeLoader that reads ``4.0e8`` and ``1e-5`` as floats (YAML 1.1 wants
    ``4.0e+8``), refuses aliases, and refuses a key given twice."""

    def compose_node(self, parent, index):
        if self.check_event(yaml.AliasEvent):
            mark = self.peek_event().start_mark
            raise yaml.YAMLError(f"YAML aliases (*name) are not accepted, at line {mark.line + 1}")
        return super().compose_node(parent, index)

    def construct_mapping(self, node, deep=False):
        seen = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=True)
            try:
                duplicate = key in seen
            except TypeError:  # an unhashable key: SafeLoader reports it
                break
            if duplicate:
                raise yaml.YAMLError(f"key {str(key)[:40]!r} given twice, at line {key_node.start_mark.line + 1}")
            seen.add(key)
        return super().construct_mapping(node, deep)


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"""^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?(?:[eE][-+]?[0-9]+)?$
                |^[-+]?\.[0-9_]+(?:[eE][-+]?[0-9]+)?$
                |^[-+]?\.(?:inf|Inf|INF)$|^\.(?:nan|NaN|NAN)$""", re.X),
    list("-+0123456789."))


class _DuplicateKey(ValueError):
    pass


def _json_object(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    """A JSON object, refusing a key given twice (``json`` keeps the last silently)."""
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            raise _DuplicateKey(key)
        out[key] = value
    return out


def load_yaml(text: str) -> Any:
    """Parse YAML text (raises ``yaml.YAMLError``)."""
    return yaml.load(text, Loader=_Loader)


def read_text(path: str | Path) -> str:
    """A file's UTF-8 text; ConfigError if missing, not a regular file, unreadable,
    too large or not UTF-8."""
    path = Path(path)
    try:
        # opened without blocking and checked before reading: a FIFO would wait for a writer
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except FileNotFoundError:
        raise ConfigError(path, "", "no such file") from None
    except IsADirectoryError:
        raise ConfigError(path, "", "is a folder, expected a file") from None
    except OSError as err:
        raise ConfigError(path, "", f"cannot read ({err.strerror})") from None
    try:
        mode = os.fstat(fd).st_mode
        if stat.S_ISDIR(mode):
            raise ConfigError(path, "", "is a folder, expected a file")
        if not stat.S_ISREG(mode):
            raise ConfigError(path, "", "not a regular file (a FIFO, socket or device), expected a file")
        with os.fdopen(fd, "rb") as fh:
            fd = -1
            data = fh.read(MAX_FILE_BYTES + 1)
    except OSError as err:
        raise ConfigError(path, "", f"cannot read ({err.strerror})") from None
    finally:
        if fd >= 0:
            os.close(fd)
    if len(data) > MAX_FILE_BYTES:
        raise ConfigError(path, "", f"larger than {MAX_FILE_BYTES} bytes (a cap, see docs/config.md)")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as err:
        raise ConfigError(path, "", f"not UTF-8 text (byte {err.start})") from None


def _mapping(data: Any, path: str | Path, kind: str | None, empty: str = "empty (or only comments)") -> dict:
    """``data`` if it is a non-empty mapping (every input file is one), else the
    ConfigError saying what the file holds and what was expected."""
    if isinstance(data, dict) and data:
        return data
    what = empty if data is None or data == {} else (
        "a list" if isinstance(data, list) else f"a single value ({short(data)})")
    expected = KINDS[kind] if kind in ("params", "result") else f"{KINDS[kind]}, a mapping of keys" if kind else "a mapping of keys"
    raise ConfigError(path, "", f"the file is {what}; expected {expected}")


def read_yaml_file(path: str | Path, kind: str | None = None) -> dict:
    """A YAML file's mapping; ConfigError naming the file if it cannot be read
    or parsed, or is not a non-empty mapping (``kind``, a key of :data:`KINDS`,
    says what was expected)."""
    text = read_text(path)
    try:
        return _mapping(load_yaml(text), path, kind)
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(err, "problem", None) or (str(err) if not mark else "could not parse")
        raise ConfigError(path, "", f"malformed YAML{where}: {problem}") from None
    except RecursionError:
        raise ConfigError(path, "", "malformed YAML: nested too deeply") from None


def read_json_file(path: str | Path, kind: str = "params") -> dict:
    """A JSON file's object; ConfigError if unreadable, not an object or holding
    a key twice. NaN and Infinity are read, so that the schema can name the
    parameter that holds one."""
    text = read_text(path)
    try:
        data = json.loads(text, object_pairs_hook=_json_object) if text.strip() else None
    except RecursionError:
        raise ConfigError(path, "", "not JSON: nested too deeply") from None
    except _DuplicateKey as err:
        raise ConfigError(path, str(err.args[0])[:40], "given twice") from None
    except ValueError as err:
        raise ConfigError(path, "", f"not JSON ({str(err)[:80]})") from None
    return _mapping(data, path, kind, "empty")
