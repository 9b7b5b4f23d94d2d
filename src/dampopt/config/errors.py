"""Bad input, said in one line: ``file: key: what was expected``.

Every reader of user input (study configs, model files, sweep files,
``--params`` files, command-line options) raises :class:`ConfigError`; the
schema library's own errors are translated here and never shown raw.
"""

from __future__ import annotations

import difflib
import reprlib
from pathlib import Path
from typing import Any, Iterable

from pydantic import BaseModel, ValidationError
from pydantic_core import ErrorDetails

from ..errors import InputError

#: the longest value echoed in a message: an error is one line of bounded length
_REPR = reprlib.Repr()
_REPR.maxstring = _REPR.maxother = 40
_REPR.maxlist, _REPR.maxdict, _REPR.maxlevel = 4, 3, 2


#: what each kind of input file is (the keys of ``schema.SCHEMAS``), for the
#: message refusing a file of another shape or kind
KINDS = {"study": "a study config", "model": "a model file", "sweep": "a sweep file",
         "params": "a JSON object of parameter values", "related": "a relations file (pairs:)",
         "result": "a result.json object"}


class ConfigError(InputError):
    """A bad input file or flag: ``str(err)`` is the one line ``file: key: message``."""


def short(value: Any) -> str:
    """A bounded description of an input value for a message."""
    if value is None:
        return "nothing"
    if isinstance(value, bool):
        return f"{value!r} (yes/no/on/off are booleans in YAML)"
    if isinstance(value, int) and abs(value) >= 10**15:
        return f"an integer of {len(str(abs(value)))} digits"
    kinds: dict[type, str] = {dict: "a mapping", list: "a list", str: "text"}
    kind = kinds.get(type(value), type(value).__name__)
    return f"{kind} {_REPR.repr(value)}"


def suggest(word: Any, options: Iterable[str]) -> str:
    close = difflib.get_close_matches(str(word), list(options), n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


def dotted(loc: Iterable[Any]) -> str:
    """``('axes', 0, 'grid', 'to')`` → ``axes[0].grid.to``; union tags (``~…``) dropped."""
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        elif isinstance(part, str) and part.startswith("~"):
            continue
        elif part == "[key]":
            continue
        else:
            out += f".{part}" if out else str(part)
    return out


_BOUNDS = {"greater_than": ">", "greater_than_equal": ">=", "less_than": "<", "less_than_equal": "<="}


def _expected(err: ErrorDetails) -> str:
    kind, ctx, value = err["type"], err.get("ctx") or {}, err["input"]
    if kind in _BOUNDS:
        limit = next(iter(ctx.values()))
        cap = " (a cap, see docs/config.md)" if kind.startswith("less") else ""
        limit = limit if isinstance(limit, int) else f"{limit:g}"  # the seed cap is 4294967295, not 4.29497e+09
        return f"expected a value {_BOUNDS[kind]} {limit}{cap}, got {short(value)}"
    if kind == "missing":
        return "missing (required)"
    if value is None and kind.endswith("_type"):
        return "empty (null): give a value, or remove the key"
    if kind in ("float_type", "float_parsing"):
        finite = "finite " if isinstance(value, int) and not isinstance(value, bool) else ""
        return f"expected a {finite}number, got {short(value)}"
    if kind == "finite_number":
        return f"expected a finite number, got {short(value)}"
    if kind in ("int_type", "int_parsing", "int_from_float"):
        return f"expected an integer, got {short(value)}"
    if kind in ("string_type",):
        return f"expected text, got {short(value)}"
    if kind in ("dict_type", "model_type", "model_attributes_type"):
        return f"expected a mapping, got {short(value)}"
    if kind in ("list_type", "tuple_type"):
        return f"expected a list, got {short(value)}"
    if kind == "literal_error":
        options = [o.strip().strip("'") for o in str(ctx.get("expected", "")).replace(" or ", ", ").split(",")]
        return f"expected one of {', '.join(options)}, got {short(value)}" + (
            suggest(value, options) if isinstance(value, str) else "")
    if kind == "too_short":
        if ctx.get("min_length") == 1 and not value:
            return "empty: give at least one entry, or remove the key"
        return f"expected at least {ctx.get('min_length')} entries, got {len(value)}"
    if kind == "too_long" and isinstance(value, str):  # a Strict() str's length check reports as too_long
        kind = "string_too_long"
    if kind == "too_long":
        return f"expected at most {ctx.get('max_length')} entries (a cap, see docs/config.md)" + (
            f", got {ctx['actual_length']}" if "actual_length" in ctx else "")
    if kind == "string_too_long":
        length = f" ({len(value)})" if isinstance(value, str) else ""
        return f"text longer than {ctx.get('max_length')} characters{length} (a cap, see docs/config.md)"
    if kind == "extra_forbidden":
        return "unknown key"
    if kind == "value_error":
        return str(ctx.get("error", err["msg"]))
    if kind == "string_pattern_mismatch":
        if ctx.get("pattern", "").startswith("^[A-Za-z_][A-Za-z0-9_]*$"):
            return f"expected a name (letters, digits, _), got {short(value)}"
        if ctx.get("pattern", "").startswith("^[A-Za-z_][A-Za-z0-9_+"):
            return f"expected a case name (a letter or _, then letters, digits, _ + - % .), got {short(value)}"
        return f"expected a dotted key such as fixed.m2, got {short(value)}"
    return f"{err['msg'][0].lower()}{err['msg'][1:]}, got {short(value)}"


def translate(error: ValidationError, path: str | Path, prefix: str = "") -> ConfigError:
    """The first problem of a pydantic ``ValidationError`` as a ConfigError."""
    err = error.errors(include_url=False)[0]
    loc = list(err["loc"])
    if err["type"] == "keyed":  # raised by a section about one of its keys
        loc.append(err["ctx"]["key"])
    key = dotted(loc)
    if prefix:
        key = f"{prefix}.{key}" if key else prefix
    if err["type"] in ("keyed", "custom"):
        return ConfigError(path, key, err["msg"])
    if loc and loc[-1] == "[key]":
        return ConfigError(path, key, f"not a valid key: expected a name (letters, digits, _), got {short(err['input'])}")
    return ConfigError(path, key, _expected(err))


def validate(schema: type[BaseModel], raw: Any, path: str | Path, prefix: str = "") -> Any:
    """``raw`` validated by ``schema``, or the ConfigError naming file and key."""
    try:
        return schema.model_validate(raw)
    except ValidationError as err:
        raise translate(err, path, prefix) from None
    except RecursionError:
        raise ConfigError(path, prefix, "nested too deeply") from None
