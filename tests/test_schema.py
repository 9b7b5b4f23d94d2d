"""The one config schema (issue 12, item 1): the published JSON Schema and
docs/config.md are what the schema generates, the shipped inputs satisfy the
published JSON Schema, and the canonical form of a study parses anywhere and
means the same study."""

import dataclasses
import json
from pathlib import Path

import jsonschema
import pytest

from dampopt import cli
from dampopt.config import read_yaml_file
from dampopt.config.reference import json_schema, markdown
from dampopt.config.reader import canonical_study, load_study, parse_study


def test_committed_reference_is_what_the_schema_generates(root):
    assert (root / "docs" / "config.md").read_text() == markdown(), \
        "docs/config.md is stale: run python -m dampopt.config.reference"
    for kind in ("study", "model", "sweep", "params", "related"):
        committed = json.loads((root / "docs" / "schema" / f"{kind}.schema.json").read_text())
        assert committed == json_schema(kind), f"docs/schema/{kind}.schema.json is stale"


def test_schema_command_prints_the_json_schema(capsys):
    assert cli.main(["schema", "sweep"]) == 0
    assert json.loads(capsys.readouterr().out) == json_schema("sweep")


def shipped(root, pattern):
    return sorted(p for p in root.glob(pattern) if p.name != "related.yaml")


def test_shipped_inputs_satisfy_the_published_json_schema(root):
    kinds = {"study": "configs/**/*.yaml", "model": "configs/models/*.yaml", "sweep": "configs/sweeps/*.yaml"}
    checked = 0
    for kind, pattern in kinds.items():
        validator = jsonschema.Draft202012Validator(json_schema(kind))
        for path in shipped(root, pattern):
            if kind == "study" and ("/models/" in path.as_posix() or "/sweeps/" in path.as_posix()):
                continue
            validator.validate(read_yaml_file(path))
            checked += 1
    jsonschema.Draft202012Validator(json_schema("related")).validate(read_yaml_file(root / "configs/related.yaml"))
    assert checked >= 30


def test_published_json_schema_rejects_what_dampopt_rejects(root):
    validator = jsonschema.Draft202012Validator(json_schema("study"))
    good = read_yaml_file(root / "configs" / "modelA.yaml")
    for bad in ({**good, "objectiv": {}}, {**good, "grid": {"points": 100000000}},
                {**good, "grid": {"range_hz": [0.1, 1e12]}}, {**good, "fixed": {}}):
        assert not validator.is_valid(bad)


@pytest.mark.slow
@pytest.mark.parametrize("config", ["modelA_declared.yaml", "modelB.yaml", "modelA_road.yaml"])
def test_canonical_form_parses_anywhere_and_is_the_same_study(root, tmp_path, config):
    path = root / "configs" / config
    raw = read_yaml_file(path)
    form = canonical_study(raw, path)
    json.dumps(form)  # plain JSON
    elsewhere = parse_study(form, tmp_path / "nowhere" / "x.yaml")  # no model file next to it
    original = load_study(path)
    for field in dataclasses.fields(original):  # every field: a new one cannot escape
        if field.name == "path":  # where it was read from: the one that differs
            continue
        mine, theirs = getattr(elsewhere, field.name), getattr(original, field.name)
        if field.name == "model":  # a class per model file: the same by name and parameters
            mine, theirs = (mine.name, mine.parameters), (theirs.name, theirs.parameters)
        assert mine == theirs, field.name
    assert canonical_study(form, tmp_path / "x.yaml") == form  # a fixed point


def test_canonical_form_fills_defaults(root):
    path = root / "configs" / "modelA.yaml"
    raw = read_yaml_file(path)
    explicit = {**raw, "multistart": {**raw.get("multistart", {}), "unscreened": 16, "tunnelling": 64}}
    assert canonical_study(raw, path) == canonical_study(explicit, path)
