"""The Python API's arguments, checked before any work: each check takes the
call (``Study.optimise``) and the argument's name, and either returns the
value in its plain Python form (NumPy scalars become ``int``/``float``) or
raises the one :func:`~dampopt.errors.argument_error` naming the argument
(``InputTypeError`` for a wrong type, ``InputError`` for a wrong value).
Caps are the schema's (:mod:`dampopt.config.schema`), never restated here."""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from .config.errors import short
from .errors import argument_error


def _is_integer(value: Any) -> bool:
    return isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))


def _is_real(value: Any) -> bool:
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, (bool, np.bool_))


def integer(call: str, name: str, value: Any, low: int, high: int) -> int:
    """An integer in [low, high] (a float, even 2.0, or a bool is not one)."""
    expected = f"an integer from {low} to {high}"
    if not _is_integer(value):
        raise argument_error(call, name, f"expected {expected}, got {short(value)}", wrong_type=True)
    value = int(value)
    if not low <= value <= high:
        raise argument_error(call, name, f"expected {expected}, got {short(value)}")
    return value


def optional_integer(call: str, name: str, value: Any, low: int, high: int) -> int | None:
    return None if value is None else integer(call, name, value, low, high)


def number(call: str, name: str, value: Any, low: float, high: float, unit: str = "",
           low_inclusive: bool = False) -> float:
    """A finite real number with low < value <= high (low <= value with ``low_inclusive``)."""
    unit = f" {unit}" if unit else ""
    if not _is_real(value):
        raise argument_error(call, name, f"expected a number{unit}, got {short(value)}", wrong_type=True)
    try:
        x = float(value)
    except OverflowError:  # an int beyond any float
        x = math.inf
    if not (math.isfinite(x) and (low <= x if low_inclusive else low < x) and x <= high):
        raise argument_error(call, name, f"expected a finite number {'>=' if low_inclusive else '>'} {low:g} "
                             f"and <= {high:g}{unit} (a cap, see docs/config.md), got {short(value)}")
    return x


def numbers(call: str, name: str, value: Any, low: float, high: float, unit: str, max_length: int,
            min_length: int = 1) -> tuple[float, ...]:
    """A sequence (list, tuple, 1-d array) of :func:`number`, named ``name[i]``."""
    if isinstance(value, (str, bytes, Mapping)) or not isinstance(value, (Sequence, np.ndarray)) \
            or np.ndim(value) != 1:
        raise argument_error(call, name, f"expected a list of numbers ({unit}), got {short(value)}", wrong_type=True)
    if not min_length <= len(value) <= max_length:
        count = (f"{min_length}" if min_length == max_length
                 else f"{min_length} to {max_length} (a cap, see docs/config.md)")
        raise argument_error(call, name, f"expected {count} entries, got {len(value)}")
    return tuple(number(call, f"{name}[{i}]", v, low, high, unit) for i, v in enumerate(value))


def flag(call: str, name: str, value: Any) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        raise argument_error(call, name, f"expected True or False, got {short(value)}", wrong_type=True)
    return bool(value)


def text(call: str, name: str, value: Any, choices: Sequence[str] | None = None) -> str:
    """A string, one of ``choices`` when given."""
    listed = f"one of {', '.join(map(repr, choices))}" if choices is not None else "text"
    if not isinstance(value, str):
        raise argument_error(call, name, f"expected {listed}, got {short(value)}", wrong_type=True)
    if choices is not None and value not in choices:
        raise argument_error(call, name, f"expected {listed}, got {short(value)}")
    return value


def path(call: str, name: str, value: Any) -> Path:
    """A file or folder name: text (not empty) or an ``os.PathLike``."""
    if not isinstance(value, (str, os.PathLike)):
        raise argument_error(call, name, f"expected a path (text or pathlib.Path), got {short(value)}",
                             wrong_type=True)
    if not str(value).strip() or "\x00" in str(value):
        raise argument_error(call, name, f"expected a path, got {short(str(value))}")
    return Path(value)


def label(call: str, name: str, value: Any) -> str:
    """A folder named in a message: text (empty allowed) or an ``os.PathLike``."""
    if not isinstance(value, (str, os.PathLike)):
        raise argument_error(call, name, f"expected a path (text or pathlib.Path), got {short(value)}",
                             wrong_type=True)
    return str(value)


def command(call: str, value: Any) -> str | None:
    """``command``: what a folder's manifest records as its writer, text, or None for the call itself."""
    if value is not None and not (isinstance(value, str) and value.strip()):
        raise argument_error(call, "command", f"expected the text of a command, or None, got {short(value)}",
                             wrong_type=not isinstance(value, str))
    return value


def mapping(call: str, name: str, value: Any) -> dict:
    """A mapping with text keys, NumPy scalars in it made plain (:func:`plain`)."""
    if not isinstance(value, Mapping):
        raise argument_error(call, name, f"expected a mapping (dict), got {short(value)}", wrong_type=True)
    for k in value:
        if not isinstance(k, str):
            raise argument_error(call, name, f"expected text keys, got the key {short(k)}", wrong_type=True)
    try:
        return plain(dict(value))
    except RecursionError:
        raise argument_error(call, name, "nested too deeply") from None


def progress(call: str, name: str, value: Any) -> Callable | bool | None:
    """None or False (silent), True (lines on stderr) or a callable."""
    if not (value is None or isinstance(value, (bool, np.bool_)) or callable(value)):
        raise argument_error(call, name, f"expected True, False, None or a callable, got {short(value)}",
                             wrong_type=True)
    return bool(value) if isinstance(value, (bool, np.bool_)) else value


def axes(call: str, name: str, value: Any):
    """None (a new Figure's Axes is drawn on) or a matplotlib Axes."""
    if value is None:
        return None
    from matplotlib.axes import Axes  # not pyplot: importing it chooses no backend

    if not isinstance(value, Axes):
        raise argument_error(call, name, f"expected a matplotlib Axes or None, got {short(value)}",
                             wrong_type=True)
    return value


def plain(value: Any) -> Any:
    """``value`` with NumPy scalars and arrays, wherever nested, made plain
    Python (``np.int64(100)`` → ``100``, an array or a tuple → a list), so that the
    schema reads them as the numbers they are."""
    if isinstance(value, Mapping):
        return {k: plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if isinstance(value, (np.generic, np.ndarray)):
        return plain(value.tolist())
    return value
