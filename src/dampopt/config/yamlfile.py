"""YAML and JSON input files, read defensively.

Study configs, model files and sweep files are YAML; ``--params`` files and
``initial_points`` are JSON. Duplicate keys, anchors and aliases (the "billion
laughs" expansion), non-UTF-8 text and files above :data:`MAX_FILE_BYTES` are
refused with one line before anything is parsed further.
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

import yaml

from .errors import ConfigError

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


def load_yaml(text: str) -> Any:
    """Parse YAML text (raises ``yaml.YAMLError``)."""
    return yaml.load(text, Loader=_Loader)


def read_text(path: str | Path) -> str:
    """A file's UTF-8 text; ConfigError if missing, unreadable, too large or not UTF-8."""
    path = Path(path)
    try:
        if path.is_dir():
            raise ConfigError(path, "", "is a folder, expected a file")
        with open(path, "rb") as fh:
            data = fh.read(MAX_FILE_BYTES + 1)
    except FileNotFoundError:
        raise ConfigError(path, "", "no such file") from None
    except OSError as err:
        raise ConfigError(path, "", f"cannot read ({err.strerror})") from None
    if len(data) > MAX_FILE_BYTES:
        raise ConfigError(path, "", f"larger than {MAX_FILE_BYTES} bytes (a cap, see docs/config.md)")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as err:
        raise ConfigError(path, "", f"not UTF-8 text (byte {err.start})") from None


def read_yaml_file(path: str | Path) -> Any:
    """A YAML file's contents; ConfigError naming the file if it cannot be read or parsed."""
    text = read_text(path)
    try:
        return load_yaml(text)
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(err, "problem", None) or (str(err) if not mark else "could not parse")
        raise ConfigError(path, "", f"malformed YAML{where}: {problem}") from None
    except RecursionError:
        raise ConfigError(path, "", "malformed YAML: nested too deeply") from None


def read_json_file(path: str | Path) -> Any:
    """A JSON file's contents; ConfigError if unreadable. NaN and Infinity are
    read, so that the schema can name the parameter that holds one."""
    text = read_text(path)
    try:
        return json.loads(text)
    except RecursionError:
        raise ConfigError(path, "", "not JSON: nested too deeply") from None
    except ValueError as err:
        raise ConfigError(path, "", f"not JSON ({str(err)[:80]})") from None
