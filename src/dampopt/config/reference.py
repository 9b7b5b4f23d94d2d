"""The published forms of the schema: JSON Schema files for editors
(``dampopt schema``) and the key reference ``docs/config.md``, both generated
from :mod:`dampopt.config.schema` so that they cannot drift from it.

Regenerate with ``python -m dampopt.config.reference`` (a test fails when
the committed files differ from what this writes).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

from . import schema
from .schema import SCHEMAS

TITLES = {"study": "Study config", "model": "Model file", "sweep": "Sweep file", "params": "`--params` file",
          "related": "Related studies (configs/related.yaml)"}


def json_schema(kind: str) -> dict[str, Any]:
    """The JSON Schema of one kind of input (study, model, sweep, params)."""
    out = SCHEMAS[kind].model_json_schema(by_alias=True)
    out["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    out["title"] = f"dampopt {kind}"
    return out


def result_json_schema() -> dict[str, Any]:
    """The JSON Schema of result.json (published beside the inputs')."""
    from ..results.result import Result  # the results layer: only this generator needs it

    out = Result.model_json_schema(by_alias=True, mode="serialization")
    out["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    out["title"] = "dampopt result.json"
    return out


def _type(prop: dict[str, Any]) -> str:
    """A short human form of a JSON Schema property's type."""
    if "$ref" in prop:
        return f"[{prop['$ref'].rsplit('/', 1)[-1]}](#{prop['$ref'].rsplit('/', 1)[-1].lower()})"
    if "const" in prop:
        return f"`{json.dumps(prop['const'])}`"
    if "enum" in prop:
        return " \\| ".join(f"`{v}`" if isinstance(v, str) else f"`{json.dumps(v)}`" for v in prop["enum"])
    for union in ("anyOf", "oneOf"):
        if union in prop:
            parts = [_type(p) for p in prop[union] if p.get("type") != "null"]
            return " or ".join(dict.fromkeys(parts))
    kind = prop.get("type", "")  # "": a property without one (any)
    if kind == "array":
        if "prefixItems" in prop:
            return f"[{', '.join(_type(p) for p in prop['prefixItems'])}]"
        return f"list of {_type(prop.get('items', {}))}"
    if kind == "object":
        extra = prop.get("additionalProperties") or next(iter(prop.get("patternProperties", {}).values()), None)
        return f"mapping name → {_type(extra)}" if isinstance(extra, dict) else "mapping"
    return {"number": "number", "integer": "integer", "string": "text", "boolean": "true/false"}.get(kind, "any")


def _limits(prop: dict[str, Any]) -> str:
    words = []
    for key, sign in (("exclusiveMinimum", ">"), ("minimum", "≥"), ("exclusiveMaximum", "<"), ("maximum", "≤")):
        if key in prop:
            words.append(f"{sign} {prop[key]:g}")
    for key, what in (("minItems", "≥ {} entries"), ("maxItems", "≤ {} entries"), ("minProperties", "≥ {} entries"),
                      ("maxProperties", "≤ {} entries"), ("maxLength", "≤ {} characters")):
        if key in prop and not (key.endswith("Items") and "prefixItems" in prop):
            words.append(what.format(prop[key]))
    for union in ("anyOf", "oneOf"):
        for p in prop.get(union, []):
            if p.get("type") != "null" and _limits(p):
                words.append(_limits(p))
    if prop.get("type") == "array" and "items" in prop and _limits(prop["items"]):
        words.append(f"each {_limits(prop['items'])}")
    if "prefixItems" in prop:
        words += dict.fromkeys(f"each {_limits(p)}" for p in prop["prefixItems"] if _limits(p))
    return ", ".join(dict.fromkeys(words))


def _section(name: str, spec: dict[str, Any]) -> list[str]:
    lines = [f"### {name}", ""]
    if spec.get("description"):
        lines += [" ".join(spec["description"].split()), ""]
    required = set(spec.get("required", ()))
    lines += ["| key | type | default | limits | meaning |", "|---|---|---|---|---|"]
    for key, prop in spec.get("properties", {}).items():
        default = "**required**" if key in required else (
            f"`{json.dumps(prop['default'], ensure_ascii=False)}`" if "default" in prop else "")
        meaning = " ".join(prop.get("description", "").split()).replace("|", "\\|")
        lines.append(f"| `{key}` | {_type(prop)} | {default} | {_limits(prop)} | {meaning} |")
    return lines + [""]


CAPS = [(n, getattr(schema, n)) for n in dir(schema) if n.startswith("MAX_")]


def markdown() -> str:
    """docs/config.md: every key of every input, with its type, default and limits."""
    lines = ["# Configuration reference", "",
             "Generated from `src/dampopt/config/schema.py` by `python -m dampopt.config.reference`; do not edit. "
             "The JSON Schema files beside it (`docs/schema/*.json`, also printed by `dampopt schema KIND`) "
             "let an editor check a file as you type.", "",
             "Rules that hold everywhere: an unknown key is an error naming the nearest known one; a key given "
             "twice, a YAML anchor or alias, an empty or null section, a non-finite number and text that is "
             "not UTF-8 are errors; integers are written as integers (`100000000`, not `1e8`, which YAML reads "
             "as a float). Every optional constraint is switched off by `off`. Every error is one line naming "
             "the file and the key, exit status 2, before any work.", "",
             "## Caps", "", "Checked before any work; each exists so that a typo cannot exhaust the machine.", "",
             "| cap | value |", "|---|---|"]
    lines += [f"| `{n}` | {v:g} |" if isinstance(v, float) else f"| `{n}` | {v} |" for n, v in CAPS]
    lines += ["", "Model files are also capped per expression: at most 2000 terms, nesting 100 deep, constants "
              "of magnitude ≤ 1e15 (`dampopt.models.declared.MAX_NODES`, `MAX_DEPTH`, `MAX_LITERAL`); input files "
              "at 1 MB (`dampopt.config.yamlfile.MAX_FILE_BYTES`); more `--workers` than cores needs "
              "`--oversubscribe`.", ""]
    for kind in SCHEMAS:
        js = json_schema(kind)
        lines += [f"## {TITLES[kind]}", ""]
        if kind == "params":
            lines += [" ".join(js["description"].split()) + " Each value: " + _type(js) + ", "
                      + _limits(js.get("additionalProperties", {})) + ".", ""]
            continue
        lines += _section(js["title"].replace("dampopt ", "").capitalize(), js)
        for name, spec in js.get("$defs", {}).items():
            if f"### {name}" not in lines:
                lines += _section(name, spec)
    return "\n".join(lines).rstrip() + "\n"


def write(docs: Path) -> list[Path]:
    """Write docs/config.md and docs/schema/<kind>.schema.json."""
    (docs / "schema").mkdir(parents=True, exist_ok=True)
    paths = [docs / "config.md"]
    paths[0].write_text(markdown())
    for kind in SCHEMAS:
        path = docs / "schema" / f"{kind}.schema.json"
        path.write_text(json.dumps(json_schema(kind), indent=1, ensure_ascii=False) + "\n")
        paths.append(path)
    path = docs / "schema" / "result.schema.json"
    path.write_text(json.dumps(result_json_schema(), indent=1, ensure_ascii=False) + "\n")
    return paths + [path]


if __name__ == "__main__":  # pragma: no cover
    for p in write(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("docs")):
        print(f"wrote {p}")
