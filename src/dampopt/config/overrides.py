"""Overrides of a config by dotted keys (``{"tuned.mL.upper": 1.0}``) or
nested mappings, as sweeps and ``Study.with_overrides`` apply them; the result
is validated like any config."""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any, Mapping

from .errors import ConfigError, short


def set_key(cfg: dict, dotted: str, value: Any, path: str | Path, key: str) -> None:
    """Set one dotted key of a config in place; a key that passes through a
    value (``fixed.m2.x``) is a ConfigError naming ``key``."""
    keys = dotted.split(".")
    node = cfg
    for depth, k in enumerate(keys[:-1]):
        child = node.get(k)
        if isinstance(child, list) and len(child) == 2 and keys[0] == "tuned" and depth == 1:
            child = {"lower": child[0], "upper": child[1]}  # [lo, hi] shorthand of a tuned bound
        if child is None:
            child = {}
        if not isinstance(child, dict):
            raise ConfigError(path, key, f"{dotted!r} passes through {'.'.join(keys[:depth + 1])}, which is a "
                              f"value ({short(child)}), not a section")
        node[k] = child = dict(child)
        node = child
    node[keys[-1]] = value


def merge(cfg: dict, overrides: Mapping) -> None:
    """Merge nested ``overrides`` into ``cfg`` in place (mappings merge, anything else replaces)."""
    for k, v in overrides.items():
        if isinstance(v, Mapping) and isinstance(cfg.get(k), dict):
            merge(cfg[k], v)
        else:
            cfg[k] = copy.deepcopy(v)


def overridden(cfg: Mapping, overrides: Mapping[str, Any], path: str | Path = "<overrides>") -> dict:
    """A copy of ``cfg`` with ``overrides``: dotted keys set one value, other
    keys merge as nested mappings."""
    out = copy.deepcopy(dict(cfg))
    for k, v in overrides.items():
        if not isinstance(k, str):
            raise ConfigError(path, str(k), "expected a key (text)")
        if "." in k:
            set_key(out, k, copy.deepcopy(v), path, k)
        else:
            merge(out, {k: v})
    return out
